"""Neighbour search: compiled cell lists producing CSR neighbour lists.

A pass with radius factor kappa lists the pair (i, j) when

    r_ij < kappa * max(H_i, H_j)

(docs/schemes.md, neighbour search: kappa = 1 for density and the MPM and
P-SPH forces, sqrt(2) for GSPH's force). The criterion is symmetric, so
the list is too: every entry (i, j, shift) has a partner (j, i, -shift).

Periodic axes are handled by images, not by copied particles: an entry
refers to one image of j, shifted by s box lengths (an integer per axis),
and

    dx_ij = (x_i - x_j) + s * L

so that the partner entry, computed with -s, holds exactly -dx_ij (IEEE
rounding is symmetric under negation; a component that is exactly zero is
+0.0 in both entries, equal to -0.0 as a number but not as a bit pattern). A support wider than half the box
gives several images of one neighbour (and images of i itself); each is its
own entry. Only the zero-shift self pair is left out: the density sum adds
its self term itself. Positions outside a periodic box are first wrapped
into it (x - floor((x - lo)/L) L); positions inside are used bit for bit.

Rows are ordered by j, then by the shift vector (lexicographic), so the
list does not depend on the cell layout and ``build`` equals
``brute_force`` entry for entry.

Algorithm: a grid of cells no smaller than R = kappa * max(H), particles
counting-sorted by cell. Each occupied cell gathers its candidates (every
particle of every cell image within R; wrap-around and several images of
one cell on periodic axes) into contiguous buffers, and all queries of the
cell test the same buffer. The count pass gives the CSR offsets; the fill
pass sorts the cell's candidates by (j, image) once, so every row of the
cell comes out in order without a per-row sort. Both passes run in
parallel over blocks of cells; rows are disjoint, so there are no races.
Rows are written in cell order: particles numbered in spatial order (as a
lattice set-up is) build faster than randomly numbered ones (about 1.8x at
1e5 particles in 2D), because row writes then stay sequential.

Layout: this module is the API (``build``, ``brute_force``, ``count_inside``,
``spatial_order``); ``csr.py`` holds the list type and its reusable storage,
``cells.py`` the cell search, ``sweep1d.py`` the 1D open tube's sorted
sweep, ``brute.py`` the O(N^2) reference, ``reuse.py`` the Verlet-skin
refresh.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numba
import numpy as np
from numba import njit

from psph_bench.neighbours.brute import brute
from psph_bench.neighbours.cells import (
    bin_sort,
    count_rows,
    fill_rows,
    grid,
    max_candidates,
    wrap_positions,
)
from psph_bench.neighbours.csr import NBR, ListBuffers, NeighbourList
from psph_bench.neighbours.reuse import reuse_open, reuse_periodic  # noqa: F401  (the solver's names)
from psph_bench.neighbours.sweep1d import build_sorted


def _prepare(x, H, kappa, box_lo, box_hi, periodic, n_query):
    """Validate; return wrapped 3-slot positions, their wrap counts and
    per-slot box data."""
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
    xw, kw = wrap_positions(xp, lo3, Lbox, per3)
    return xw, kw, H, float(kappa), lo3, Lbox, Lsh, per3, dim, n_query


def build(
    x: np.ndarray,
    H: np.ndarray,
    kappa: float,
    box_lo: Sequence[float] | np.ndarray,
    box_hi: Sequence[float] | np.ndarray,
    periodic: Sequence[bool] | np.ndarray,
    n_query: int | None = None,
    out: ListBuffers | None = None,
    shifts: bool = False,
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
    out : ListBuffers, storage to write the entries into (the list returned
        is then a view of it, valid until ``out`` serves another build);
        default fresh arrays. Not used by the 1D sorted sweep.
    shifts : bool, also give each entry's image shift (``NeighbourList.shift``),
        which a caller that keeps the list across steps in a periodic box
        needs to refresh it (``reuse_periodic``); written in the fill pass,
        where it costs a few per cent of a build instead of a pass of its own.
        Not with the 1D sorted sweep (an open tube has no images).

    Returns
    -------
    NeighbourList
        Rows ordered by j, then by image shift; self pair (zero shift) excluded;
        every periodic image within the support is its own entry, with
        dx = (x_i - x_j) + s L (positions outside a periodic box wrapped first).
    """
    if (
        isinstance(x, np.ndarray) and x.ndim == 2 and x.shape[1] == 1 and x.shape[0] > 0
        and not bool(np.asarray(periodic).reshape(-1)[0]) and not shifts
    ):
        # 1D open tube (every shock-tube step): the sorted sweep, with only
        # the cheap checks, since this runs once per step.
        nq = x.shape[0] if n_query is None else int(n_query)
        if not 0 <= nq <= x.shape[0] or not kappa > 0.0:
            raise ValueError("n_query out of range or kappa <= 0")
        xc = np.ascontiguousarray(x[:, 0], dtype=np.float64)
        Hc = np.ascontiguousarray(H, dtype=np.float64)
        return build_sorted(xc, Hc, float(kappa), nq)
    xw, kw, H, kappa, lo, Lbox, Lsh, per, dim, n_query = _prepare(
        x, H, kappa, box_lo, box_hi, periodic, n_query
    )
    N = xw.shape[0]
    if n_query == 0:
        return NeighbourList(
            np.zeros(1, np.int64), np.empty(0, NBR), np.empty((0, dim)), np.empty(0),
            np.empty((0, dim), np.int8) if shifts else None
        )
    nc, m, tc, tk, shimg, bits = grid(N, kappa * float(H.max()), dim, Lbox, Lsh, per)
    if (N << (3 * bits)) >= 2**62 or N >= 2**31:
        raise ValueError("too many particles or periodic images for the neighbour key "
                         "and index (NBR)")
    xs, Hs, cstart, order = bin_sort(xw, H, lo, Lbox, nc)
    maxc = max_candidates(cstart, nc, m, tc)
    nchunk = min(cstart.size - 1, 16 * numba.get_num_threads())
    args = (nchunk, maxc, xs, Hs, order, cstart, nc, m, tc, tk, shimg, kappa, bits)
    counts = count_rows(n_query, *args)
    start = np.zeros(n_query + 1, np.int64)
    np.cumsum(counts, out=start[1:])
    npairs = int(start[-1])
    if out is None:
        nbr, dx, r = np.empty(npairs, NBR), np.empty((npairs, dim)), np.empty(npairs)
        shift = np.empty((npairs if shifts else 0, dim), np.int8)
    else:
        nbr, dx, r = out.take(npairs, dim)
        shift = out.take_shift(npairs, dim) if shifts else np.empty((0, dim), np.int8)
    fill_rows(n_query, *args, start, nbr, dx, r, kw, shift)
    return NeighbourList(start, nbr, dx, r, shift if shifts else None)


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
    xw, kw, H, kappa, lo, Lbox, Lsh, per, dim, n_query = _prepare(
        x, H, kappa, box_lo, box_hi, periodic, n_query
    )
    return NeighbourList(*brute(n_query, xw, H, kappa, Lsh, per, dim))


@njit(cache=True)
def _count_inside(start, r, H, n_query):
    """Per-row count of entries with r < H_i (no temporaries: called every step)."""
    s = 0.0
    s2 = 0.0
    for i in range(n_query):
        c = 0
        for k in range(start[i], start[i + 1]):
            if r[k] < H[i]:
                c += 1
        s += c
        s2 += c * c
    mean = s / n_query
    return mean, np.sqrt(max(s2 / n_query - mean * mean, 0.0))


def count_inside(nl: NeighbourList, H: np.ndarray, n_query: int) -> tuple[float, float]:
    """Measured discrete neighbour count: entries with r < H_i per queried particle.

    Returns
    -------
    (mean, std) over particles 0..n_query-1 (docs/metrics.md, "Neighbour counts").
    """
    n_query = int(n_query)
    if n_query == 0:
        return 0.0, 0.0
    mean, std = _count_inside(nl.start, nl.r, np.ascontiguousarray(H, dtype=np.float64), n_query)
    return float(mean), float(std)


def spatial_order(x: np.ndarray, box_lo, box_hi, width: float) -> np.ndarray:
    """A numbering of particles by cell, row-major (last axis slowest): a permutation.

    Set-ups that draw particles at random number them in this order so that
    neighbours sit near each other in memory. Every pair loop then reads its
    j's from a few nearby cache lines instead of all over the arrays: at
    1e5 particles in 2D a GSPH step is 2.2x and an MPM step 1.3x faster than
    with random numbering (the neighbour search's rows are written in cell
    order too, see the package docstring). Cells of ``width`` (about the
    support radius) along each axis; within a cell the draw order is kept
    (stable sort), so the order is reproducible.
    """
    x = np.asarray(x, dtype=np.float64)
    lo, hi = np.asarray(box_lo, dtype=np.float64), np.asarray(box_hi, dtype=np.float64)
    nc = np.maximum(1, np.floor((hi - lo) / width)).astype(np.int64)
    c = np.clip(np.floor((x - lo) / (hi - lo) * nc).astype(np.int64), 0, nc - 1)
    key = np.zeros(x.shape[0], dtype=np.int64)
    for k in range(x.shape[1] - 1, -1, -1):  # last axis slowest
        key = key * nc[k] + c[:, k]
    return np.argsort(key, kind="stable")
