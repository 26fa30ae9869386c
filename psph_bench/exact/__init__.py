"""Exact solutions the cases are measured against (the Riemann problem's solver first)."""
