"""Mirror-ghost walls for shock tubes.

Ghosts are reflected copies of the particles within a depth of a wall, with
the wall-normal velocity negated; they are rebuilt every step and only ever
appear as neighbours (never queried), so the schemes see walls through the
neighbour list alone.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _count_and_fill(x0, lo, hi, depth, src, wall):
    n = 0
    for i in range(x0.shape[0]):
        if x0[i] - lo < depth:
            src[n] = i
            wall[n] = lo
            n += 1
        if hi - x0[i] < depth:
            src[n] = i
            wall[n] = hi
            n += 1
    return n


def mirror_sources(x: np.ndarray, lo: float, hi: float, depth: float):
    """Indices of the particles mirrored at the walls ``lo``/``hi`` (axis 0).

    Returns
    -------
    src : (G,) int64, the real particle each ghost copies
    wall : (G,) float64, the wall position it is reflected in
    """
    n = x.shape[0]
    src = np.empty(2 * n, dtype=np.int64)
    wall = np.empty(2 * n, dtype=np.float64)
    g = _count_and_fill(np.ascontiguousarray(x[:, 0]), lo, hi, depth, src, wall)
    return src[:g], wall[:g]


def mirror_extend(x: np.ndarray, lo: float, hi: float, depth: float):
    """Positions followed by their mirror ghosts at the walls lo/hi (axis 0).

    Returns
    -------
    x_ext : (N + G, d) positions, ghosts last
    src : (G,) int64, the real particle each ghost copies
    """
    src, wall = mirror_sources(x, lo, hi, depth)
    return mirror_positions(x, src, wall), src


def mirror_positions(x: np.ndarray, src: np.ndarray, wall: np.ndarray) -> np.ndarray:
    """Positions followed by the reflections of x[src] in ``wall`` (axis 0).

    A kept ghost set (a neighbour list reused across steps) is moved with
    its sources this way, bit for bit as a fresh ``mirror_extend`` places it.
    """
    xg = x[src].copy()
    xg[:, 0] = 2.0 * wall - xg[:, 0]
    return np.concatenate([x, xg])
