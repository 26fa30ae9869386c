"""Neighbour search: compiled cell lists producing CSR neighbour lists.

A pass with radius factor kappa lists the pair (i, j) when

    r_ij < kappa * max(H_i, H_j)

(schemes.md, "Neighbour search": kappa = 1 for density and the MPM and
P-SPH forces, sqrt(2) for GSPH's force). The criterion is symmetric, so
the list is too: every entry (i, j, shift) has a partner (j, i, -shift).

Periodic axes are handled by images, not by copied particles: an entry
carries the integer shift s (one per periodic axis) of the image of j that
it refers to, and

    dx_ij = (x_i - x_j) + s * L

so that the partner entry, computed with -s, holds exactly -dx_ij (IEEE
rounding is symmetric under negation). A support wider than half the box
gives several images of one neighbour (and images of i itself); each is its
own entry. Only the zero-shift self pair is left out: the density sum adds
its self term itself.

Rows are ordered by j, then by the shift vector (lexicographic), so the
list does not depend on the cell layout and ``build`` equals
``brute_force`` entry for entry.

The grid has cells no smaller than kappa * max(H) / 2 and each query
visits the cells within kappa * max(H) of its own (with wrap-around, and
more than one image of a cell, on periodic axes). Two compiled passes make
the CSR arrays: the first counts each row, the second fills, sorts and
completes each row independently, both in parallel over particles.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numba import njit, prange

# Cells per kernel support radius along an axis: 2 visits 5^d cells of size
# R/2 (6.25 R^2 in 2D) instead of 3^d cells of size R (9 R^2), i.e. fewer
# distance tests for a few more cell loops; faster in 2D and 3D.
_CELLS_PER_SUPPORT = 2
# Relative margin on the support when sizing cells, so that a position
# rounded into a neighbouring cell can never be missed.
_MARGIN = 1e-6


class NeighbourList(NamedTuple):
    """CSR neighbour list; row i is ``slice(start[i], start[i + 1])``.

    Attributes
    ----------
    start : (n_query + 1,) int64
    nbr : (npairs,) int64, neighbour index j (into all N particles)
    dx : (npairs, dim) float64, x_i - x_j with the periodic image applied
    r : (npairs,) float64, |dx|
    """

    start: np.ndarray
    nbr: np.ndarray
    dx: np.ndarray
    r: np.ndarray


# --------------------------------------------------------------------------
# Compiled parts. Positions are padded to three axes (zeros beyond dim, with
# one cell and no images there) so one compiled variant serves 1D, 2D, 3D.


@njit(cache=True)
def _bin(xp, lo, Lgrid, nc, per):
    """Cell coordinates, periodic wrap counts and flat cell of every particle."""
    N = xp.shape[0]
    cix = np.zeros((N, 3), np.int64)
    wrap = np.zeros((N, 3), np.int64)
    cell = np.empty(N, np.int64)
    for i in range(N):
        for a in range(3):
            u = (xp[i, a] - lo[a]) / Lgrid[a]
            if per[a]:
                w = math.floor(u)
                u -= w
                wrap[i, a] = np.int64(w)
            t = u * nc[a]
            # Clamping is safe: it is monotone and 1-Lipschitz in cell units,
            # so it never separates two particles by more cells than before.
            if t <= 0.0:
                c = 0
            elif t >= nc[a] - 1:
                c = nc[a] - 1
            else:
                c = np.int64(t)
            cix[i, a] = c
        cell[i] = (cix[i, 0] * nc[1] + cix[i, 1]) * nc[2] + cix[i, 2]
    return cix, wrap, cell


@njit(cache=True)
def _cell_sort(cell, ncell):
    """Stable counting sort by cell: cstart (ncell+1,), order (N,)."""
    N = cell.shape[0]
    cstart = np.zeros(ncell + 1, np.int64)
    for i in range(N):
        cstart[cell[i] + 1] += 1
    for c in range(ncell):
        cstart[c + 1] += cstart[c]
    pos = cstart[:-1].copy()
    order = np.empty(N, np.int64)
    for i in range(N):
        c = cell[i]
        order[pos[c]] = i
        pos[c] += 1
    return cstart, order


@njit(cache=True, inline="always")
def _wrap_cell(t, n, periodic):
    """(cell, image count) of unwrapped cell coordinate t; cell -1 if off an open grid."""
    if periodic:
        c = t % n
        return c, (t - c) // n
    if t < 0 or t >= n:
        return -1, 0
    return t, 0


@njit(cache=True)
def _scan(p, xs, Hs, ws, cix, js, cstart, nc, m, per, Lsh, kappa, B, keys, off, fill):
    """Visit the candidates of the particle at sorted position p.

    Returns the number of accepted entries; with ``fill`` also writes their
    sort keys j * P + image to ``keys[off:]`` (P = (2B+1)^3).
    """
    i = js[p]
    xi0, xi1, xi2 = xs[p, 0], xs[p, 1], xs[p, 2]
    Hi = Hs[p]
    wi0, wi1, wi2 = ws[p, 0], ws[p, 1], ws[p, 2]
    W1 = 2 * B + 1
    P = W1 * W1 * W1
    n = 0
    for o0 in range(-m[0], m[0] + 1):
        cw0, k0 = _wrap_cell(cix[p, 0] + o0, nc[0], per[0])
        if cw0 < 0:
            continue
        for o1 in range(-m[1], m[1] + 1):
            cw1, k1 = _wrap_cell(cix[p, 1] + o1, nc[1], per[1])
            if cw1 < 0:
                continue
            for o2 in range(-m[2], m[2] + 1):
                cw2, k2 = _wrap_cell(cix[p, 2] + o2, nc[2], per[2])
                if cw2 < 0:
                    continue
                c = (cw0 * nc[1] + cw1) * nc[2] + cw2
                for q in range(cstart[c], cstart[c + 1]):
                    # Integer shift of this image of j relative to i.
                    s0 = ws[q, 0] - wi0 - k0
                    s1 = ws[q, 1] - wi1 - k1
                    s2 = ws[q, 2] - wi2 - k2
                    d0 = (xi0 - xs[q, 0]) + s0 * Lsh[0]
                    d1 = (xi1 - xs[q, 1]) + s1 * Lsh[1]
                    d2 = (xi2 - xs[q, 2]) + s2 * Lsh[2]
                    r2 = d0 * d0 + d1 * d1 + d2 * d2
                    Hq = Hs[q]
                    Rij = kappa * (Hq if Hq > Hi else Hi)
                    # Cheap reject first; the exact test is on r, as in brute_force.
                    if r2 > Rij * Rij * (1.0 + 1e-12):
                        continue
                    if math.sqrt(r2) >= Rij:
                        continue
                    j = js[q]
                    if j == i and s0 == 0 and s1 == 0 and s2 == 0:
                        continue
                    if fill:
                        keys[off + n] = j * P + ((s0 + B) * W1 + (s1 + B)) * W1 + (s2 + B)
                    n += 1
    return n


@njit(cache=True, parallel=True)
def _count(n_query, xs, Hs, ws, cix, js, cstart, nc, m, per, Lsh, kappa, B):
    N = xs.shape[0]
    counts = np.zeros(n_query, np.int64)
    dummy = np.empty(0, np.int64)
    for p in prange(N):
        i = js[p]
        if i < n_query:
            counts[i] = _scan(
                p, xs, Hs, ws, cix, js, cstart, nc, m, per, Lsh, kappa, B, dummy, 0, False
            )
    return counts


@njit(cache=True, inline="always")
def _sort_row(a, lo, hi):
    """In-place insertion sort of a[lo:hi] (rows are short and partly sorted)."""
    for k in range(lo + 1, hi):
        v = a[k]
        e = k - 1
        while e >= lo and a[e] > v:
            a[e + 1] = a[e]
            e -= 1
        a[e + 1] = v


@njit(cache=True, inline="always")
def _complete_row(i, xp, Lsh, B, dim, nbr, dx, r, lo, hi):
    """Turn sorted keys in nbr[lo:hi] into j, dx and r (the same arithmetic as _scan)."""
    W1 = 2 * B + 1
    P = W1 * W1 * W1
    for e in range(lo, hi):
        key = nbr[e]
        j = key // P
        img = key - j * P
        s2 = img % W1 - B
        img //= W1
        s1 = img % W1 - B
        s0 = img // W1 - B
        d0 = (xp[i, 0] - xp[j, 0]) + s0 * Lsh[0]
        d1 = (xp[i, 1] - xp[j, 1]) + s1 * Lsh[1]
        d2 = (xp[i, 2] - xp[j, 2]) + s2 * Lsh[2]
        nbr[e] = j
        dx[e, 0] = d0
        if dim > 1:
            dx[e, 1] = d1
        if dim > 2:
            dx[e, 2] = d2
        r[e] = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)


@njit(cache=True, parallel=True)
def _fill(n_query, xp, xs, Hs, ws, cix, js, cstart, nc, m, per, Lsh, kappa, B, start, nbr, dx, r):
    N = xs.shape[0]
    dim = dx.shape[1]
    for p in prange(N):
        i = js[p]
        if i < n_query:
            lo = start[i]
            n = _scan(p, xs, Hs, ws, cix, js, cstart, nc, m, per, Lsh, kappa, B, nbr, lo, True)
            _sort_row(nbr, lo, lo + n)
            _complete_row(i, xp, Lsh, B, dim, nbr, dx, r, lo, lo + n)


@njit(cache=True)
def _brute_row(i, xp, H, kappa, Lsh, per, fill, off, nbr, dx, r):
    """All images of all j within kappa*max(H_i, H_j) of i, in (j, shift) order."""
    N = xp.shape[0]
    dim = dx.shape[1]
    n = 0
    lo = np.zeros(3, np.int64)
    hi = np.zeros(3, np.int64)
    for j in range(N):
        Rij = kappa * max(H[i], H[j])
        for a in range(3):
            if per[a]:
                # Shifts s with |x_i - x_j + s L| < R, widened by one for rounding.
                d = xp[i, a] - xp[j, a]
                lo[a] = math.floor((-Rij - d) / Lsh[a]) - 1
                hi[a] = math.ceil((Rij - d) / Lsh[a]) + 1
            else:
                lo[a] = 0
                hi[a] = 0
        for s0 in range(lo[0], hi[0] + 1):
            for s1 in range(lo[1], hi[1] + 1):
                for s2 in range(lo[2], hi[2] + 1):
                    if j == i and s0 == 0 and s1 == 0 and s2 == 0:
                        continue
                    d0 = (xp[i, 0] - xp[j, 0]) + s0 * Lsh[0]
                    d1 = (xp[i, 1] - xp[j, 1]) + s1 * Lsh[1]
                    d2 = (xp[i, 2] - xp[j, 2]) + s2 * Lsh[2]
                    rr = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
                    if rr < Rij:
                        if fill:
                            e = off + n
                            nbr[e] = j
                            dx[e, 0] = d0
                            if dim > 1:
                                dx[e, 1] = d1
                            if dim > 2:
                                dx[e, 2] = d2
                            r[e] = rr
                        n += 1
    return n


@njit(cache=True)
def _brute(n_query, xp, H, kappa, Lsh, per, dim):
    start = np.zeros(n_query + 1, np.int64)
    nbr = np.empty(0, np.int64)
    dx = np.empty((0, dim))
    r = np.empty(0)
    for i in range(n_query):
        start[i + 1] = start[i] + _brute_row(i, xp, H, kappa, Lsh, per, False, 0, nbr, dx, r)
    nbr = np.empty(start[-1], np.int64)
    dx = np.empty((start[-1], dim))
    r = np.empty(start[-1])
    for i in range(n_query):
        _brute_row(i, xp, H, kappa, Lsh, per, True, start[i], nbr, dx, r)
    return start, nbr, dx, r


# --------------------------------------------------------------------------
# Python-level API.


def _prepare(x, H, kappa, box_lo, box_hi, periodic, n_query):
    x = np.asarray(x, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or not 1 <= x.shape[1] <= 3:
        raise ValueError(f"x must have shape (N, dim) with dim 1-3, got {x.shape}")
    N, dim = x.shape
    H = np.ascontiguousarray(H, dtype=np.float64).reshape(-1)
    if H.shape != (N,):
        raise ValueError(f"H must have shape ({N},), got {H.shape}")
    lo = np.broadcast_to(np.asarray(box_lo, dtype=np.float64), (dim,))
    hi = np.broadcast_to(np.asarray(box_hi, dtype=np.float64), (dim,))
    per = np.broadcast_to(np.asarray(periodic, dtype=np.bool_), (dim,))
    if not np.all(hi > lo):
        raise ValueError(f"need box_hi > box_lo, got {lo} and {hi}")
    if not (kappa > 0.0 and math.isfinite(kappa)):
        raise ValueError(f"kappa must be positive and finite, got {kappa}")
    if N and not (np.all(np.isfinite(x)) and np.all(H > 0.0) and np.all(np.isfinite(H))):
        raise ValueError("positions must be finite and H positive and finite")
    n_query = N if n_query is None else int(n_query)
    if not 0 <= n_query <= N:
        raise ValueError(f"n_query must lie in [0, {N}], got {n_query}")
    xp = np.zeros((N, 3))
    xp[:, :dim] = x
    lo3 = np.zeros(3)
    Lgrid = np.ones(3)
    Lsh = np.zeros(3)  # 0 on open axes: their shift is always 0
    per3 = np.zeros(3, np.bool_)
    lo3[:dim] = lo
    Lgrid[:dim] = hi - lo
    per3[:dim] = per
    Lsh[:dim] = np.where(per, hi - lo, 0.0)
    return xp, H, float(kappa), lo3, Lgrid, Lsh, per3, dim, n_query


def _grid(N, R, dim, Lgrid, per):
    """Cells per axis and cell-offset reach for support radius R."""
    nc = np.ones(3, np.int64)
    if N == 0:
        return nc, np.zeros(3, np.int64)
    target = R * (1.0 + 2.0 * _MARGIN) / _CELLS_PER_SUPPORT
    for a in range(dim):
        nc[a] = max(1, int(min(Lgrid[a] / target, 2**40)))
    # Bound the cell count (tiny H in a big box) so memory stays O(N).
    cap = max(64, 2 * N)
    while np.prod(nc) > cap:
        nc[:dim] = np.maximum(1, nc[:dim] // 2)
    cs = Lgrid / nc
    m = np.zeros(3, np.int64)
    for a in range(dim):
        # Reach: every image within R (plus rounding margin) is visited.
        m[a] = max(1, math.ceil((R * (1.0 + _MARGIN) + 1e-12 * Lgrid[a]) / cs[a]))
        if not per[a]:
            m[a] = min(m[a], nc[a] - 1)  # an open axis has only nc cells to reach
    return nc, m


def build(
    x: np.ndarray,
    H: np.ndarray,
    kappa: float,
    box_lo: Sequence[float] | np.ndarray,
    box_hi: Sequence[float] | np.ndarray,
    periodic: Sequence[bool] | np.ndarray,
    n_query: int | None = None,
) -> NeighbourList:
    """Neighbour list by compiled cell lists.

    Parameters
    ----------
    x : (N, dim) float64, positions (dim 1-3)
    H : (N,) float64, support radii
    kappa : float, radius factor: (i, j) is listed when r_ij < kappa max(H_i, H_j)
    box_lo, box_hi : (dim,) float64, the box; on open axes only the grid's extent
        (particles outside it are allowed)
    periodic : (dim,) bool, periodic axes
    n_query : int, rows are built for particles 0..n_query-1 (default N); all N
        particles are candidates (e.g. mirror ghosts at the end)

    Returns
    -------
    NeighbourList
        Rows ordered by j, then by image shift; self pair (zero shift) excluded;
        every periodic image within the support is its own entry.
    """
    xp, H, kappa, lo, Lgrid, Lsh, per, dim, n_query = _prepare(
        x, H, kappa, box_lo, box_hi, periodic, n_query
    )
    N = xp.shape[0]
    if n_query == 0:
        return NeighbourList(
            np.zeros(1, np.int64), np.empty(0, np.int64), np.empty((0, dim)), np.empty(0)
        )
    R = kappa * float(H.max())
    nc, m = _grid(N, R, dim, Lgrid, per)
    cix, wrap, cell = _bin(xp, lo, Lgrid, nc, per)
    cstart, order = _cell_sort(cell, int(np.prod(nc)))
    xs = xp[order]
    Hs = H[order]
    ws = wrap[order]
    cs = cix[order]
    # Shift bound for the image key: |s| <= |w_j| + |w_i| + |k|, |k| <= m/nc + 1.
    B = int(2 * np.abs(wrap).max() + (m // nc).max() + 2)
    if (N + 1) * (2 * B + 1) ** 3 >= 2**62:
        raise ValueError("positions too far outside the periodic box for the image key")
    args = (xs, Hs, ws, cs, order, cstart, nc, m, per, Lsh, kappa, B)
    counts = _count(n_query, *args)
    start = np.zeros(n_query + 1, np.int64)
    np.cumsum(counts, out=start[1:])
    npairs = int(start[-1])
    nbr = np.empty(npairs, np.int64)
    dx = np.empty((npairs, dim))
    r = np.empty(npairs)
    _fill(n_query, xp, *args, start, nbr, dx, r)
    return NeighbourList(start, nbr, dx, r)


def brute_force(
    x: np.ndarray,
    H: np.ndarray,
    kappa: float,
    box_lo: Sequence[float] | np.ndarray,
    box_hi: Sequence[float] | np.ndarray,
    periodic: Sequence[bool] | np.ndarray,
    n_query: int | None = None,
) -> NeighbourList:
    """O(N^2) reference for ``build`` (same arguments, same output and order).

    Every pair and every image shift s with |x_i - x_j + s L| < kappa
    max(H_i, H_j) on each periodic axis is tested explicitly.
    """
    xp, H, kappa, lo, Lgrid, Lsh, per, dim, n_query = _prepare(
        x, H, kappa, box_lo, box_hi, periodic, n_query
    )
    return NeighbourList(*_brute(n_query, xp, H, kappa, Lsh, per, dim))


def count_inside(nl: NeighbourList, H: np.ndarray, n_query: int) -> tuple[float, float]:
    """Measured discrete neighbour count: entries with r < H_i per queried particle.

    Returns
    -------
    (mean, std) over particles 0..n_query-1 (metrics.md, "Neighbour count").
    """
    H = np.asarray(H, dtype=np.float64)
    n_query = int(n_query)
    if n_query == 0:
        return 0.0, 0.0
    rows = np.repeat(np.arange(n_query), np.diff(nl.start[: n_query + 1]))
    inside = nl.r[: rows.size] < H[rows]
    counts = np.bincount(rows[inside], minlength=n_query)
    return float(counts.mean()), float(counts.std())
