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
# Compiled parts. Coordinates live in three slots with the dim real axes
# last (slot 3 - dim + a holds axis a; the leading slots are zero with one
# cell and no images), so one compiled variant serves 1D, 2D and 3D, and
# neighbouring cells along the last slot are adjacent in the cell-sorted
# arrays: each query scans runs of cells, not single cells.


@njit(cache=True)
def _wrap_positions(xp, lo, Lbox, per):
    """Positions with periodic slots wrapped into [lo, lo + L); others as given.

    Particles already inside the box are copied bit for bit, so for them
    dx = (x_i - x_j) + s L holds with the caller's positions.
    """
    N = xp.shape[0]
    xw = np.empty((N, 3))
    for i in range(N):
        for a in range(3):
            xa = xp[i, a]
            if per[a]:
                u = (xa - lo[a]) / Lbox[a]
                if u < 0.0 or u >= 1.0:
                    xa = xa - math.floor(u) * Lbox[a]
            xw[i, a] = xa
    return xw


@njit(cache=True)
def _bin_sort(xw, H, lo, Lbox, nc):
    """Cell-sort the particles (stable counting sort).

    Returns xs, Hs, cix (cell coordinates), all in cell order, the cell
    offsets cstart (ncell+1,) and order (sorted position -> particle).
    """
    N = xw.shape[0]
    cixu = np.empty((N, 3), np.int64)
    cell = np.empty(N, np.int64)
    for i in range(N):
        for a in range(3):
            t = (xw[i, a] - lo[a]) / Lbox[a] * nc[a]
            # Clamping is monotone and 1-Lipschitz in cell units, so it never
            # separates two particles by more cells than their distance does.
            if t <= 0.0:
                c = 0
            elif t >= nc[a] - 1:
                c = nc[a] - 1
            else:
                c = np.int64(t)
            cixu[i, a] = c
        cell[i] = (cixu[i, 0] * nc[1] + cixu[i, 1]) * nc[2] + cixu[i, 2]
    ncell = nc[0] * nc[1] * nc[2]
    cstart = np.zeros(ncell + 1, np.int64)
    for i in range(N):
        cstart[cell[i] + 1] += 1
    for c in range(ncell):
        cstart[c + 1] += cstart[c]
    pos = cstart[:-1].copy()
    order = np.empty(N, np.int64)
    xs = np.empty((N, 3))
    Hs = np.empty(N)
    cix = np.empty((N, 3), np.int64)
    for i in range(N):
        p = pos[cell[i]]
        pos[cell[i]] += 1
        order[p] = i
        for a in range(3):
            xs[p, a] = xw[i, a]
            cix[p, a] = cixu[i, a]
        Hs[p] = H[i]
    return xs, Hs, cix, cstart, order


@njit(cache=True)
def _scan(p, xs, Hs, cix, js, cstart, nc, m, tc, tk, tsh, kappa, bits, keys, off, cnt):
    """Visit the candidates of the particle at sorted position p.

    Returns the number of accepted entries. With cnt > 0 it also writes
    their keys (j << 3 bits | image) to keys[off:off + cnt]; the writes are
    unconditional (then kept or overwritten), which avoids a mispredicted
    branch per candidate.
    """
    xi0, xi1, xi2 = xs[p, 0], xs[p, 1], xs[p, 2]
    Hi = Hs[p]
    B = (1 << (bits - 1)) - 1  # image field = s + B, s = -k in [-B, B]
    n = 0
    u2lo = cix[p, 2]
    u2hi = cix[p, 2] + 2 * m[2] + 1
    for u0 in range(cix[p, 0], cix[p, 0] + 2 * m[0] + 1):
        cw0 = tc[0, u0]
        if cw0 < 0:
            continue
        sh0 = tsh[0, u0]
        for u1 in range(cix[p, 1], cix[p, 1] + 2 * m[1] + 1):
            cw1 = tc[1, u1]
            if cw1 < 0:
                continue
            sh1 = tsh[1, u1]
            base = (cw0 * nc[1] + cw1) * nc[2]
            u2 = u2lo
            while u2 < u2hi:
                cfirst = tc[2, u2]
                if cfirst < 0:
                    u2 += 1
                    continue
                k2 = tk[2, u2]
                sh2 = tsh[2, u2]
                clast = cfirst
                u2 += 1
                # Extend the run over cells adjacent in memory with the same image.
                while u2 < u2hi and tc[2, u2] == clast + 1 and tk[2, u2] == k2:
                    clast += 1
                    u2 += 1
                zero = (tk[0, u0] == 0) and (tk[1, u1] == 0) and (k2 == 0)
                img = (
                    ((B - tk[0, u0]) << (2 * bits)) | ((B - tk[1, u1]) << bits) | (B - k2)
                )
                for q in range(cstart[base + cfirst], cstart[base + clast + 1]):
                    d0 = (xi0 - xs[q, 0]) + sh0
                    d1 = (xi1 - xs[q, 1]) + sh1
                    d2 = (xi2 - xs[q, 2]) + sh2
                    Hq = Hs[q]
                    Rij = kappa * (Hq if Hq > Hi else Hi)
                    # The exact test on r, as in brute_force and _complete_row.
                    ok = (math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) < Rij) & ((q != p) | (not zero))
                    if n < cnt:
                        keys[off + n] = (js[q] << (3 * bits)) | img
                    n += ok
    return n


@njit(cache=True, parallel=True)
def _count(n_query, xs, Hs, cix, js, cstart, nc, m, tc, tk, tsh, kappa, bits):
    N = xs.shape[0]
    counts = np.zeros(n_query, np.int64)
    dummy = np.empty(0, np.int64)
    for p in prange(N):
        i = js[p]
        if i < n_query:
            counts[i] = _scan(
                p, xs, Hs, cix, js, cstart, nc, m, tc, tk, tsh, kappa, bits, dummy, 0, 0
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
def _complete_row(i, xw, Lsh, bits, dim, nbr, dx, r, lo, hi):
    """Turn the sorted keys in nbr[lo:hi] into j, dx and r (the arithmetic of _scan)."""
    B = (1 << (bits - 1)) - 1
    mask = (1 << bits) - 1
    first = 3 - dim
    for e in range(lo, hi):
        key = nbr[e]
        j = key >> (3 * bits)
        s0 = ((key >> (2 * bits)) & mask) - B
        s1 = ((key >> bits) & mask) - B
        s2 = (key & mask) - B
        d0 = (xw[i, 0] - xw[j, 0]) + s0 * Lsh[0]
        d1 = (xw[i, 1] - xw[j, 1]) + s1 * Lsh[1]
        d2 = (xw[i, 2] - xw[j, 2]) + s2 * Lsh[2]
        nbr[e] = j
        if first == 0:
            dx[e, 0] = d0
        if first <= 1:
            dx[e, 1 - first] = d1
        dx[e, 2 - first] = d2
        r[e] = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)


@njit(cache=True, parallel=True)
def _fill(n_query, xw, xs, Hs, cix, js, cstart, nc, m, tc, tk, tsh, kappa, bits, Lsh, start, nbr,
          dx, r):
    N = xs.shape[0]
    dim = dx.shape[1]
    for p in prange(N):
        i = js[p]
        if i < n_query:
            lo = start[i]
            hi = start[i + 1]
            _scan(p, xs, Hs, cix, js, cstart, nc, m, tc, tk, tsh, kappa, bits, nbr, lo, hi - lo)
            _sort_row(nbr, lo, hi)
            _complete_row(i, xw, Lsh, bits, dim, nbr, dx, r, lo, hi)


@njit(cache=True)
def _brute_row(i, xw, H, kappa, Lsh, per, off, nbr, dx, r, fill):
    """All images of all j within kappa*max(H_i, H_j) of i, in (j, shift) order."""
    N = xw.shape[0]
    dim = dx.shape[1]
    first = 3 - dim
    n = 0
    slo = np.zeros(3, np.int64)
    shi = np.zeros(3, np.int64)
    for j in range(N):
        Rij = kappa * max(H[i], H[j])
        for a in range(3):
            if per[a]:
                # Shifts s with |x_i - x_j + s L| < R, widened by one for rounding.
                d = xw[i, a] - xw[j, a]
                slo[a] = math.floor((-Rij - d) / Lsh[a]) - 1
                shi[a] = math.ceil((Rij - d) / Lsh[a]) + 1
            else:
                slo[a] = 0
                shi[a] = 0
        for s0 in range(slo[0], shi[0] + 1):
            for s1 in range(slo[1], shi[1] + 1):
                for s2 in range(slo[2], shi[2] + 1):
                    if j == i and s0 == 0 and s1 == 0 and s2 == 0:
                        continue
                    d0 = (xw[i, 0] - xw[j, 0]) + s0 * Lsh[0]
                    d1 = (xw[i, 1] - xw[j, 1]) + s1 * Lsh[1]
                    d2 = (xw[i, 2] - xw[j, 2]) + s2 * Lsh[2]
                    rr = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
                    if rr < Rij:
                        if fill:
                            e = off + n
                            nbr[e] = j
                            if first == 0:
                                dx[e, 0] = d0
                            if first <= 1:
                                dx[e, 1 - first] = d1
                            dx[e, 2 - first] = d2
                            r[e] = rr
                        n += 1
    return n


@njit(cache=True)
def _brute(n_query, xw, H, kappa, Lsh, per, dim):
    start = np.zeros(n_query + 1, np.int64)
    nbr = np.empty(0, np.int64)
    dx = np.empty((0, dim))
    r = np.empty(0)
    for i in range(n_query):
        start[i + 1] = start[i] + _brute_row(i, xw, H, kappa, Lsh, per, 0, nbr, dx, r, False)
    nbr = np.empty(start[-1], np.int64)
    dx = np.empty((start[-1], dim))
    r = np.empty(start[-1])
    for i in range(n_query):
        _brute_row(i, xw, H, kappa, Lsh, per, start[i], nbr, dx, r, True)
    return start, nbr, dx, r


# --------------------------------------------------------------------------
# Python-level API.


def _prepare(x, H, kappa, box_lo, box_hi, periodic, n_query):
    """Validate; return wrapped 3-slot positions and per-slot box data."""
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
    if not np.all(hi > lo) or not np.all(np.isfinite(hi - lo)):
        raise ValueError(f"need finite box_hi > box_lo, got {lo} and {hi}")
    if not (kappa > 0.0 and math.isfinite(kappa)):
        raise ValueError(f"kappa must be positive and finite, got {kappa}")
    if N and not (np.all(np.isfinite(x)) and np.all(H > 0.0) and np.all(np.isfinite(H))):
        raise ValueError("positions must be finite and H positive and finite")
    n_query = N if n_query is None else int(n_query)
    if not 0 <= n_query <= N:
        raise ValueError(f"n_query must lie in [0, {N}], got {n_query}")
    sl = slice(3 - dim, 3)
    xp = np.zeros((N, 3))
    xp[:, sl] = x
    lo3 = np.zeros(3)
    Lbox = np.ones(3)
    Lsh = np.zeros(3)  # shift unit: L on periodic slots, 0 elsewhere
    per3 = np.zeros(3, np.bool_)
    lo3[sl] = lo
    Lbox[sl] = hi - lo
    per3[sl] = per
    Lsh[sl] = np.where(per, hi - lo, 0.0)
    xw = _wrap_positions(xp, lo3, Lbox, per3)
    return xw, H, float(kappa), lo3, Lbox, Lsh, per3, dim, n_query


def _grid(N, R, dim, Lbox, per):
    """Cells per slot nc, reach m (cells), and per-slot visit tables.

    Tables over u = t + m, t in [-m, nc + m) the unwrapped cell coordinate:
    tc the cell (-1 off an open grid), tk the image count k (t = c + k nc),
    tsh the shift -k L added to x_i - x_j.
    """
    nc = np.ones(3, np.int64)
    if N:
        target = R * (1.0 + 2.0 * _MARGIN) / _CELLS_PER_SUPPORT
        for a in range(3 - dim, 3):
            nc[a] = max(1, int(min(Lbox[a] / target, 2**40)))
        # Bound the cell count (tiny H in a big box) so memory stays O(N).
        cap = max(64, 2 * N)
        while np.prod(nc) > cap:
            nc = np.maximum(1, nc // 2)
    m = np.zeros(3, np.int64)
    for a in range(3 - dim, 3):
        cs = Lbox[a] / nc[a]
        # Reach: every image within R, plus a rounding margin, is visited.
        m[a] = max(1, math.ceil((R * (1.0 + _MARGIN) + 1e-12 * Lbox[a]) / cs))
        if not per[a]:
            m[a] = min(m[a], nc[a] - 1)  # an open axis has only nc cells to reach
    width = int((nc + 2 * m).max())
    tc = np.full((3, width), -1, np.int64)
    tk = np.zeros((3, width), np.int64)
    tsh = np.zeros((3, width))
    for a in range(3):
        t = np.arange(-m[a], nc[a] + m[a])
        if per[a]:
            c = t % nc[a]
            k = (t - c) // nc[a]
        else:
            c = np.where((t >= 0) & (t < nc[a]), t, -1)
            k = np.zeros_like(t)
        tc[a, : t.size] = c
        tk[a, : t.size] = k
        tsh[a, : t.size] = (-k) * (Lbox[a] if per[a] else 0.0)
    return nc, m, tc, tk, tsh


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
    xw, H, kappa, lo, Lbox, Lsh, per, dim, n_query = _prepare(
        x, H, kappa, box_lo, box_hi, periodic, n_query
    )
    N = xw.shape[0]
    if n_query == 0:
        return NeighbourList(
            np.zeros(1, np.int64), np.empty(0, np.int64), np.empty((0, dim)), np.empty(0)
        )
    nc, m, tc, tk, tsh = _grid(N, kappa * float(H.max()), dim, Lbox, per)
    xs, Hs, cix, cstart, order = _bin_sort(xw, H, lo, Lbox, nc)
    # Key bits per image field: the field s + B must hold s = -k in [-B, B].
    bits = max(2, int(np.abs(tk).max()).bit_length() + 1)
    if (N << (3 * bits)) >= 2**63:
        raise ValueError("too many particles or periodic images for the neighbour key")
    args = (xs, Hs, cix, order, cstart, nc, m, tc, tk, tsh, kappa, bits)
    counts = _count(n_query, *args)
    start = np.zeros(n_query + 1, np.int64)
    np.cumsum(counts, out=start[1:])
    npairs = int(start[-1])
    nbr = np.empty(npairs, np.int64)
    dx = np.empty((npairs, dim))
    r = np.empty(npairs)
    _fill(n_query, xw, *args, Lsh, start, nbr, dx, r)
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
    xw, H, kappa, lo, Lbox, Lsh, per, dim, n_query = _prepare(
        x, H, kappa, box_lo, box_hi, periodic, n_query
    )
    return NeighbourList(*_brute(n_query, xw, H, kappa, Lsh, per, dim))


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
