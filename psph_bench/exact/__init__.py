"""Exact and reference solutions the simulations are scored against (the Riemann problem, the 2D scenes)."""
