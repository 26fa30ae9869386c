"""Exact and reference solutions the simulations are scored against."""
