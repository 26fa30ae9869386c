"""Lattice initial conditions for the 2D scenes (issue #15).

Square lattices in a box, and the two-lattice layout of the
pressure-equilibrium square (equal masses, spacings in the ratio
sqrt(rho_in / rho_out)). The hexagonal lattice lives in
:func:`psph_bench.analysis.order.hexagonal_lattice`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["square_lattice", "two_density_square"]


def square_lattice(nx: int, ny: int, lo=(0.0, 0.0), hi=(1.0, 1.0)) -> np.ndarray:
    """Cell-centred square lattice of nx * ny sites filling [lo, hi), shape (nx * ny, 2)."""
    if nx < 1 or ny < 1:
        raise ValueError(f"need nx, ny >= 1, got {nx}, {ny}")
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    dx = (hi - lo) / (nx, ny)
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    return np.column_stack([lo[0] + (i.ravel() + 0.5) * dx[0], lo[1] + (j.ravel() + 0.5) * dx[1]])


def two_density_square(n_out: int, ratio: int = 2, side: float = 0.5, centre=(0.5, 0.5)):
    """Equal-mass lattices of the pressure-equilibrium square in the periodic unit box.

    The light medium is an ``n_out`` x ``n_out`` lattice with the sites that
    fall inside the square removed; the square holds a lattice ``ratio``
    times finer (density ratio ratio^2). ``n_out * side`` must be an integer
    so both lattices align with the square's faces.

    Returns
    -------
    x : ndarray, shape (n, 2)
    dense : ndarray of bool, shape (n,)
        True for the particles of the square.
    """
    m = n_out * side
    if abs(m - round(m)) > 1e-9:
        raise ValueError(f"n_out * side must be an integer, got {m}")
    c = np.asarray(centre, dtype=float)
    outer = square_lattice(n_out, n_out)
    keep = np.any(np.abs(outer - c) > 0.5 * side, axis=1)
    n_in = int(round(m)) * ratio
    inner = square_lattice(n_in, n_in, c - 0.5 * side, c + 0.5 * side)
    x = np.vstack([outer[keep], inner])
    dense = np.concatenate([np.zeros(int(keep.sum()), bool), np.ones(len(inner), bool)])
    return x, dense
