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
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numba
import numpy as np
from numba import njit, prange

# Cells per support radius R along an axis. 1 (3^d cells of size R) beats
# 2 (5^d cells of size R/2, fewer distance tests) in 1D, 2D and 3D: more
# queries share each cell's candidate buffer and its sort.
_CELLS_PER_SUPPORT = 1
# Relative margin on the support when sizing cells, so that a position
# rounded into a neighbouring cell can never be missed.
_MARGIN = 1e-6


#: The neighbour index's type: 4 bytes, not 8, because every pair loop
#: streams this array (each step's list refresh, density, force and gather
#: passes read it whole) and a list is millions of entries; 2^31 particles is
#: far beyond what the suite runs (``build`` refuses more).
NBR = np.int32


class NeighbourList(NamedTuple):
    """CSR neighbour list; row i is ``slice(start[i], start[i + 1])``.

    Attributes
    ----------
    start : (n_query + 1,) int64
    nbr : (npairs,) int32 (``NBR``), neighbour index j (into all N particles)
    dx : (npairs, dim) float64, x_i - x_j with the periodic image applied
    r : (npairs,) float64, |dx|
    shift : (npairs, dim) int8 or None, each entry's image shift s (box
        lengths per axis, 0 on open axes) relative to the positions as given,
        so that dx = (x_i - x_j) + s L; only from ``build(shifts=True)``
    """

    start: np.ndarray
    nbr: np.ndarray
    dx: np.ndarray
    r: np.ndarray
    shift: np.ndarray | None = None


# --------------------------------------------------------------------------
# Compiled parts. Coordinates live in three slots with the dim real axes
# last (slot 3 - dim + a holds axis a; the leading slots are zero, with one
# cell and no images), so one compiled variant serves 1D, 2D and 3D: the
# zero slots cost a few flops per candidate and save two more compilations.


@njit(cache=True)
def _wrap_positions(xp, lo, Lbox, per):
    """Positions with periodic slots wrapped into [lo, lo + L); others as given.

    Particles already inside the box are copied bit for bit, so for them
    dx = (x_i - x_j) + s L holds with the caller's positions. Also returns
    the whole box lengths taken off (kw, per slot), which turn a shift
    relative to the wrapped positions into one relative to the given ones.
    """
    N = xp.shape[0]
    xw = np.empty((N, 3))
    kw = np.zeros((N, 3), np.int64)
    for i in range(N):
        for a in range(3):
            xa = xp[i, a]
            if per[a]:
                u = (xa - lo[a]) / Lbox[a]
                if u < 0.0 or u >= 1.0:
                    k = math.floor(u)
                    xa = xa - k * Lbox[a]
                    kw[i, a] = np.int64(k)
            xw[i, a] = xa
    return xw, kw


@njit(cache=True)
def _bin_sort(xw, H, lo, Lbox, nc):
    """Cell-sort the particles (stable counting sort, so j ascends within a cell).

    Returns xs (N, 3) and Hs (N,) in cell order, the cell offsets cstart
    (ncell+1,) and order (sorted position -> particle index).
    """
    N = xw.shape[0]
    cell = np.empty(N, np.int64)
    for i in range(N):
        c = 0
        for a in range(3):
            t = (xw[i, a] - lo[a]) / Lbox[a] * nc[a]
            # Clamping is monotone and 1-Lipschitz in cell units, so it never
            # separates two particles by more cells than their distance does.
            if t <= 0.0:
                ca = 0
            elif t >= nc[a] - 1:
                ca = nc[a] - 1
            else:
                ca = np.int64(t)
            c = c * nc[a] + ca
        cell[i] = c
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
    for i in range(N):
        p = pos[cell[i]]
        pos[cell[i]] += 1
        order[p] = i
        for a in range(3):
            xs[p, a] = xw[i, a]
        Hs[p] = H[i]
    return xs, Hs, cstart, order


@njit(cache=True, inline="always")
def _cell_coords(c, nc):
    c2 = c % nc[2]
    c1 = (c // nc[2]) % nc[1]
    return c // (nc[1] * nc[2]), c1, c2


@njit(cache=True)
def _max_candidates(cstart, nc, m, tc):
    """Largest candidate set of an occupied cell (sizes the per-thread buffers)."""
    best = 0
    for c in range(cstart.size - 1):
        if cstart[c + 1] == cstart[c]:
            continue
        c0, c1, c2 = _cell_coords(c, nc)
        n = 0
        for u0 in range(c0, c0 + 2 * m[0] + 1):
            cw0 = tc[0, u0]
            if cw0 < 0:
                continue
            for u1 in range(c1, c1 + 2 * m[1] + 1):
                cw1 = tc[1, u1]
                if cw1 < 0:
                    continue
                base = (cw0 * nc[1] + cw1) * nc[2]
                for u2 in range(c2, c2 + 2 * m[2] + 1):
                    cw2 = tc[2, u2]
                    if cw2 >= 0:
                        n += cstart[base + cw2 + 1] - cstart[base + cw2]
        best = max(best, n)
    return best


@njit(cache=True)
def _gather(c, cstart, nc, m, tc, tk, js, bits, key, qv):
    """Candidates of cell c: every particle of every cell image within reach.

    key = j << 3 bits | image code (field s + B per slot, s = -k the shift in
    box lengths), qv = sorted position. Returns their number.
    """
    c0, c1, c2 = _cell_coords(c, nc)
    B = (1 << (bits - 1)) - 1
    n = 0
    for u0 in range(c0, c0 + 2 * m[0] + 1):
        cw0 = tc[0, u0]
        if cw0 < 0:
            continue
        for u1 in range(c1, c1 + 2 * m[1] + 1):
            cw1 = tc[1, u1]
            if cw1 < 0:
                continue
            base = (cw0 * nc[1] + cw1) * nc[2]
            for u2 in range(c2, c2 + 2 * m[2] + 1):
                cw2 = tc[2, u2]
                if cw2 < 0:
                    continue
                img = ((B - tk[0, u0]) << (2 * bits)) | ((B - tk[1, u1]) << bits) | (B - tk[2, u2])
                for q in range(cstart[base + cw2], cstart[base + cw2 + 1]):
                    key[n] = (js[q] << (3 * bits)) | img
                    qv[n] = q
                    n += 1
    return n


@njit(cache=True, inline="always")
def _load(n, key, qv, xs, Hs, shimg, mask, sx, sh, sH):
    """Candidate positions, image shifts and H into contiguous buffers."""
    for t in range(n):
        q = qv[t]
        img = key[t] & mask
        for a in range(3):
            sx[a, t] = xs[q, a]
            sh[a, t] = shimg[img, a]
        sH[t] = Hs[q]


@njit(cache=True, parallel=True)
def _count(n_query, nchunk, maxc, xs, Hs, js, cstart, nc, m, tc, tk, shimg, kappa, bits):
    """Pass 1: row lengths. Queries are visited cell by cell and share the
    cell's candidate buffers, which keeps the distance loop contiguous."""
    ncell = cstart.size - 1
    mask = (1 << (3 * bits)) - 1
    B = (1 << (bits - 1)) - 1
    zimg = (B << (2 * bits)) | (B << bits) | B  # the zero shift
    counts = np.zeros(n_query, np.int64)
    for ch in prange(nchunk):
        key = np.empty(maxc, np.int64)
        qv = np.empty(maxc, np.int64)
        sx = np.empty((3, maxc))
        sh = np.empty((3, maxc))
        sH = np.empty(maxc)
        for c in range(ch * ncell // nchunk, (ch + 1) * ncell // nchunk):
            if cstart[c + 1] == cstart[c]:
                continue
            nk = _gather(c, cstart, nc, m, tc, tk, js, bits, key, qv)
            _load(nk, key, qv, xs, Hs, shimg, mask, sx, sh, sH)
            for p in range(cstart[c], cstart[c + 1]):
                i = js[p]
                if i >= n_query:
                    continue
                xi0, xi1, xi2 = xs[p, 0], xs[p, 1], xs[p, 2]
                Hi = Hs[p]
                selfkey = (i << (3 * bits)) | zimg
                n = 0
                for t in range(nk):
                    d0 = (xi0 - sx[0, t]) + sh[0, t]
                    d1 = (xi1 - sx[1, t]) + sh[1, t]
                    d2 = (xi2 - sx[2, t]) + sh[2, t]
                    Hj = sH[t]
                    Rij = kappa * (Hj if Hj > Hi else Hi)
                    n += (math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) < Rij) & (key[t] != selfkey)
                counts[i] = n
    return counts


@njit(cache=True)
def _merge(sk, sq, dk, dq, lo, mid, hi):
    """dk/dq[lo:hi] = the merge of the sorted runs sk[lo:mid] and sk[mid:hi]."""
    a, b = lo, mid
    for t in range(lo, hi):
        if b >= hi or (a < mid and sk[a] < sk[b]):
            dk[t] = sk[a]
            dq[t] = sq[a]
            a += 1
        else:
            dk[t] = sk[b]
            dq[t] = sq[b]
            b += 1


@njit(cache=True)
def _sort_candidates(nk, key0, qv0, key, qv, runs):
    """key[:nk], qv[:nk] = key0, qv0 ordered by key (keys are unique: one
    entry per particle and image); key0 and qv0 are overwritten.

    A natural merge sort: the candidates arrive as one ascending run per
    cell image (a cell's particles are in j order, the image fixed), so
    merging runs pairwise sorts them in log2(3^d) passes, with no
    allocation. np.argsort per cell made the fill pass 6x the count pass.
    ``runs`` is a buffer of at least nk + 1 entries.
    """
    nr = 0
    runs[0] = 0
    for t in range(1, nk):
        if key0[t] < key0[t - 1]:
            nr += 1
            runs[nr] = t
    nr += 1
    runs[nr] = nk
    sk, sq, dk, dq = key0, qv0, key, qv
    while nr > 1:
        w = 0
        for u in range(0, nr, 2):
            lo = runs[u]
            hi = runs[u + 2] if u + 2 <= nr else runs[u + 1]
            mid = runs[u + 1] if u + 2 <= nr else hi
            _merge(sk, sq, dk, dq, lo, mid, hi)
            runs[w] = lo  # w <= u: runs not yet read are untouched
            w += 1
        runs[w] = nk
        nr = w
        sk, sq, dk, dq = dk, dq, sk, sq
    if sk is not key:  # the sorted run ended in key0
        for t in range(nk):
            key[t] = sk[t]
            qv[t] = sq[t]


@njit(cache=True, parallel=True)
def _fill(
    n_query, nchunk, maxc, xs, Hs, js, cstart, nc, m, tc, tk, shimg, kappa, bits, start, nbr, dx, r,
    kw, shift
):
    """Pass 2: rows. The cell's candidates are sorted by key once, so every
    row of the cell comes out in (j, image) order without a per-row sort.

    With ``shift`` of one row per entry (not zero rows), each entry's image
    shift is written too, relative to the caller's positions: the key's
    field s, less i's wrap count kw, plus j's (dx = (xw_i - xw_j) + s L and
    xw = x - kw L)."""
    ncell = cstart.size - 1
    dim = dx.shape[1]
    mask = (1 << (3 * bits)) - 1
    B = (1 << (bits - 1)) - 1
    fmask = (1 << bits) - 1
    zimg = (B << (2 * bits)) | (B << bits) | B
    with_shift = shift.shape[0] > 0
    for ch in prange(nchunk):
        key0 = np.empty(maxc, np.int64)
        qv0 = np.empty(maxc, np.int64)
        key = np.empty(maxc, np.int64)
        qv = np.empty(maxc, np.int64)
        sj = np.empty(maxc, np.int64)
        acc = np.empty(maxc, np.int64)
        ok = np.empty(maxc, np.int64)
        runs = np.empty(maxc + 1, np.int64)
        sx = np.empty((3, maxc))
        sh = np.empty((3, maxc))
        sH = np.empty(maxc)
        cs = np.zeros((3, maxc if with_shift else 0), np.int64)
        for c in range(ch * ncell // nchunk, (ch + 1) * ncell // nchunk):
            if cstart[c + 1] == cstart[c]:
                continue
            nk = _gather(c, cstart, nc, m, tc, tk, js, bits, key0, qv0)
            _sort_candidates(nk, key0, qv0, key, qv, runs)
            for t in range(nk):
                sj[t] = key[t] >> (3 * bits)
            _load(nk, key, qv, xs, Hs, shimg, mask, sx, sh, sH)
            if with_shift:  # each candidate's s plus j's wrap count; a row takes off i's
                for slot in range(3 - dim, 3):
                    for t in range(nk):
                        f = (key[t] >> (bits * (2 - slot))) & fmask
                        cs[slot, t] = f - B + kw[sj[t], slot]
            for p in range(cstart[c], cstart[c + 1]):
                i = js[p]
                if i >= n_query:
                    continue
                xi0, xi1, xi2 = xs[p, 0], xs[p, 1], xs[p, 2]
                Hi = Hs[p]
                selfkey = (i << (3 * bits)) | zimg
                off = start[i]
                # Accepted candidates' slots first (one store per candidate, in
                # a loop the compiler keeps tight), then the row's entries from
                # them: the same expressions, so dx and r are the count pass's
                # numbers bit for bit. Writing every candidate's four values
                # branch-free made this pass 6x the count pass.
                for t in range(nk):
                    d0 = (xi0 - sx[0, t]) + sh[0, t]
                    d1 = (xi1 - sx[1, t]) + sh[1, t]
                    d2 = (xi2 - sx[2, t]) + sh[2, t]
                    Hj = sH[t]
                    Rij = kappa * (Hj if Hj > Hi else Hi)
                    ok[t] = (math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) < Rij) & (key[t] != selfkey)
                n = 0
                for t in range(nk):
                    acc[n] = t
                    n += ok[t]
                n = min(n, start[i + 1] - off)  # equal; the bound guards the row
                for u in range(n):
                    t = acc[u]
                    e = off + u
                    d0 = (xi0 - sx[0, t]) + sh[0, t]
                    d1 = (xi1 - sx[1, t]) + sh[1, t]
                    d2 = (xi2 - sx[2, t]) + sh[2, t]
                    nbr[e] = sj[t]
                    if dim == 2:
                        dx[e, 0] = d1
                        dx[e, 1] = d2
                    elif dim == 3:
                        dx[e, 0] = d0
                        dx[e, 1] = d1
                        dx[e, 2] = d2
                    else:
                        dx[e, 0] = d2
                    r[e] = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
                if with_shift:  # a loop of its own: the one above stays as tight
                    k1, k2 = kw[i, 1], kw[i, 2]
                    if dim == 2:
                        for u in range(n):
                            t = acc[u]
                            shift[off + u, 0] = cs[1, t] - k1
                            shift[off + u, 1] = cs[2, t] - k2
                    else:
                        for u in range(n):
                            t = acc[u]
                            for a in range(dim):
                                shift[off + u, a] = cs[3 - dim + a, t] - kw[i, 3 - dim + a]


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
    nbr = np.empty(0, NBR)
    dx = np.empty((0, dim))
    r = np.empty(0)
    for i in range(n_query):
        start[i + 1] = start[i] + _brute_row(i, xw, H, kappa, Lsh, per, 0, nbr, dx, r, False)
    nbr = np.empty(start[-1], NBR)
    dx = np.empty((start[-1], dim))
    r = np.empty(start[-1])
    for i in range(n_query):
        _brute_row(i, xw, H, kappa, Lsh, per, start[i], nbr, dx, r, True)
    return start, nbr, dx, r


# --------------------------------------------------------------------------
# 1D open axis: a sorted sweep instead of cells. A shock tube's H varies
# eightfold across the contact, so cells sized by max(H) make every dense
# particle test ~8x too many candidates; here blocks of _BLOCK sorted
# particles carry their max H, a block too far for max(H_i, H_block) is
# skipped whole, and the scan stops once no later block can reach i.
_BLOCK_SHIFT = 3
_BLOCK = 1 << _BLOCK_SHIFT


@njit(cache=True)
def _sorted_prep(xs, Hs):
    n = xs.shape[0]
    nb = (n + _BLOCK - 1) // _BLOCK
    bmax = np.zeros(nb)
    for k in range(n):
        b = k // _BLOCK
        if Hs[k] > bmax[b]:
            bmax[b] = Hs[k]
    right = bmax.copy()  # max over blocks b..end
    for b in range(nb - 2, -1, -1):
        right[b] = max(right[b], right[b + 1])
    left = bmax.copy()  # max over blocks 0..b
    for b in range(1, nb):
        left[b] = max(left[b], left[b - 1])
    return bmax, right, left


@njit(cache=True, inline="always")
def _sorted_scan(p, xs, Hs, order, bmax, right, left, kappa, step, tj, tr):
    """Collect the neighbours on one side of sorted position p, nearest first.

    step +1 scans right, -1 left; returns the count written to tj (index) and
    tr (distance). One pass per side (no separate count) and bit operations
    for the block index (_BLOCK is 2**_BLOCK_SHIFT): a build costs ~60 % of
    a count-then-fill double scan.
    """
    n = xs.shape[0]
    xi = xs[p]
    Hi = Hs[p]
    c = 0
    k = p + step
    edge = 0 if step > 0 else _BLOCK - 1  # the block element nearest to p
    while 0 <= k < n:
        b = k >> _BLOCK_SHIFT
        d = (xs[k] - xi) * step
        reach = right[b] if step > 0 else left[b]
        if d >= kappa * max(Hi, reach):
            break  # no later block can reach i
        if (k & (_BLOCK - 1)) == edge and d >= kappa * max(Hi, bmax[b]):
            k += step * _BLOCK  # this whole block is out of reach
            continue
        if d < kappa * max(Hi, Hs[k]):
            tj[c] = order[k]
            tr[c] = d
            c += 1
        k += step
    return c


@njit(cache=True)
def _sorted_build(x, H, kappa, n_query, cap):
    """One pass into buffers of ``cap`` entries; npairs = -1 if they overflow."""
    order = np.argsort(x, kind="mergesort")
    xs = x[order]
    Hs = H[order]
    n = x.shape[0]
    rank = np.empty(n, np.int64)
    for k in range(n):
        rank[order[k]] = k
    bmax, right, left = _sorted_prep(xs, Hs)
    start = np.zeros(n_query + 1, np.int64)
    nbr = np.empty(cap, NBR)
    dx = np.empty((cap, 1))
    r = np.empty(cap)
    tj = np.empty(n, np.int64)
    tr = np.empty(n)
    lo = 0
    for i in range(n_query):
        p = rank[i]
        # Left side nearest first, written backwards: a row then runs in
        # increasing x, which is increasing j when particles are numbered
        # along the tube (the insertion sort below is then linear).
        nl = _sorted_scan(p, xs, Hs, order, bmax, right, left, kappa, -1, tj, tr)
        if lo + nl > cap:
            return start, nbr, dx, r, -1
        for a in range(nl):
            nbr[lo + nl - 1 - a] = tj[a]
            r[lo + nl - 1 - a] = tr[a]
        nr = _sorted_scan(p, xs, Hs, order, bmax, right, left, kappa, 1, tj, tr)
        hi = lo + nl + nr
        if hi > cap:
            return start, nbr, dx, r, -1
        for a in range(nr):
            nbr[lo + nl + a] = tj[a]
            r[lo + nl + a] = tr[a]
        xi = x[i]
        for a in range(lo, hi):
            dx[a, 0] = xi - x[nbr[a]]
        start[i + 1] = hi
        if hi - lo > 48:
            # Long rows of randomly numbered particles: a real sort.
            perm = np.argsort(nbr[lo:hi], kind="mergesort") + lo
            nbr[lo:hi] = nbr[perm]
            dx[lo:hi, 0] = dx[perm, 0]
            r[lo:hi] = r[perm]
        else:
            # Order the row by j (the list's contract): linear for ordered input.
            for a in range(lo + 1, hi):
                jn, dn, rn = nbr[a], dx[a, 0], r[a]
                b = a - 1
                while b >= lo and nbr[b] > jn:
                    nbr[b + 1], dx[b + 1, 0], r[b + 1] = nbr[b], dx[b, 0], r[b]
                    b -= 1
                nbr[b + 1], dx[b + 1, 0], r[b + 1] = jn, dn, rn
        lo = hi
    return start, nbr, dx, r, lo


_SORTED_CAP = [0]


def _build_sorted(x: np.ndarray, H: np.ndarray, kappa: float, n_query: int) -> NeighbourList:
    cap = max(_SORTED_CAP[0], 16 * n_query + 64)
    while True:
        start, nbr, dx, r, npairs = _sorted_build(x, H, kappa, n_query, cap)
        if npairs >= 0:
            _SORTED_CAP[0] = max(_SORTED_CAP[0], int(1.3 * npairs) + 64)
            return NeighbourList(start, nbr[:npairs], dx[:npairs], r[:npairs])
        cap *= 4


# --------------------------------------------------------------------------
# Python-level API.


class ListBuffers:
    """Entry storage a caller reuses from one build to the next.

    A list's arrays are megabytes (2e5 entries: 6 MB), and fresh arrays that
    large come from the OS as untouched pages: the first write to each page
    faults. On Gresho 64^2 those faults were 4 of the 11 ms of a build. Pages
    already written once cost nothing, so a caller that builds every few
    steps keeps two of these and alternates (the list of the previous build
    stays intact while the next is written). Grows by a quarter beyond need.
    """

    def __init__(self) -> None:
        self.nbr = np.empty(0, NBR)
        self.dx = np.empty((0, 1))
        self.r = np.empty(0)
        self.shift = np.empty((0, 1), np.int8)

    def take(self, npairs: int, dim: int):
        """Views of npairs entries (C-contiguous, as fresh arrays would be)."""
        if self.nbr.size < npairs or self.dx.shape[1] != dim:
            cap = npairs + npairs // 4 + 64
            self.nbr = np.empty(cap, NBR)
            self.dx = np.empty((cap, dim))
            self.r = np.empty(cap)
        return self.nbr[:npairs], self.dx[:npairs], self.r[:npairs]

    def take_shift(self, npairs: int, dim: int) -> np.ndarray:
        """A view of npairs image-shift rows (int8), grown as ``take`` grows."""
        if self.shift.shape[0] < npairs or self.shift.shape[1] != dim:
            self.shift = np.empty((npairs + npairs // 4 + 64, dim), np.int8)
        return self.shift[:npairs]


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
    xw, kw = _wrap_positions(xp, lo3, Lbox, per3)
    return xw, kw, H, float(kappa), lo3, Lbox, Lsh, per3, dim, n_query


def _grid(N, R, dim, Lbox, Lsh, per):
    """Cell grid and image tables for support radius R.

    Returns nc (cells per slot), m (reach in cells), the visit tables over
    u = t + m for the unwrapped cell coordinate t in [-m, nc + m): tc (the
    cell, -1 off an open grid) and tk (image count k, t = c + k nc), and
    shimg (the shift s L per slot, s = -k, for every image code) and bits
    (width of one image-code field).
    """
    nc = np.ones(3, np.int64)
    if N:
        # Bound the cell count (tiny H in a big box) so memory stays O(N).
        cap = max(64, 2 * N)
        target = R * (1.0 + 2.0 * _MARGIN) / _CELLS_PER_SUPPORT
        for a in range(3 - dim, 3):
            nc[a] = max(1, int(min(Lbox[a] / target, cap)))
        while math.prod(int(v) for v in nc) > cap:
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
    # Field s + B in [0, 2B] holds every shift s = -k.
    bits = max(2, int(np.abs(tk).max()).bit_length() + 1)
    B = (1 << (bits - 1)) - 1
    f = np.arange(1 << bits) - B
    s0, s1, s2 = np.meshgrid(f, f, f, indexing="ij")
    # The same product s * L as in brute_force, so that dx agrees bit for bit.
    shimg = np.stack([s0.ravel() * Lsh[0], s1.ravel() * Lsh[1], s2.ravel() * Lsh[2]], axis=1)
    return nc, m, tc, tk, np.ascontiguousarray(shimg), bits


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
        return _build_sorted(xc, Hc, float(kappa), nq)
    xw, kw, H, kappa, lo, Lbox, Lsh, per, dim, n_query = _prepare(
        x, H, kappa, box_lo, box_hi, periodic, n_query
    )
    N = xw.shape[0]
    if n_query == 0:
        return NeighbourList(
            np.zeros(1, np.int64), np.empty(0, NBR), np.empty((0, dim)), np.empty(0),
            np.empty((0, dim), np.int8) if shifts else None
        )
    nc, m, tc, tk, shimg, bits = _grid(N, kappa * float(H.max()), dim, Lbox, Lsh, per)
    if (N << (3 * bits)) >= 2**62 or N >= 2**31:
        raise ValueError("too many particles or periodic images for the neighbour key "
                         "and index (NBR)")
    xs, Hs, cstart, order = _bin_sort(xw, H, lo, Lbox, nc)
    maxc = _max_candidates(cstart, nc, m, tc)
    nchunk = min(cstart.size - 1, 16 * numba.get_num_threads())
    args = (nchunk, maxc, xs, Hs, order, cstart, nc, m, tc, tk, shimg, kappa, bits)
    counts = _count(n_query, *args)
    start = np.zeros(n_query + 1, np.int64)
    np.cumsum(counts, out=start[1:])
    npairs = int(start[-1])
    if out is None:
        nbr, dx, r = np.empty(npairs, NBR), np.empty((npairs, dim)), np.empty(npairs)
        shift = np.empty((npairs if shifts else 0, dim), np.int8)
    else:
        nbr, dx, r = out.take(npairs, dim)
        shift = out.take_shift(npairs, dim) if shifts else np.empty((0, dim), np.int8)
    _fill(n_query, *args, start, nbr, dx, r, kw, shift)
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
    return NeighbourList(*_brute(n_query, xw, H, kappa, Lsh, per, dim))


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


# --------------------------------------------------------------------------
# Reuse across steps (Verlet skin): open boxes with mirror ghosts, and
# periodic boxes (no ghosts) with image shifts carried per entry.


@njit(cache=True)
def reuse_open(x, x0, H_need, H_build, kappa, src, wall, x_ext, start, nbr, dx, r):
    """Refresh a kept list at new positions if it still holds every needed pair.

    A pair missing from a list built with radii H_build had
    r0 >= kappa max(Hb_i, Hb_j); after displacements d_i, d_j <= d_max,
    r >= r0 - d_i - d_j, so it stays out of reach of kappa max(H_need) while
    H_need_i + (d_i + d_max)/kappa <= Hb_i for every i. Ghosts (x_ext rows
    n.., mirror images of x[src] in ``wall``, axis 0) share their source's
    radius and displacement. Returns False (nothing written) when the test
    fails; else writes x_ext, dx = x_i - x_j and r (1D: |dx|, bit for bit the
    sorted sweep's), so a kept list gives exactly a fresh list's sums.
    """
    n, dim = x.shape
    if not _skin_holds(x, x0, _NO_WRAP, _NO_BOX, H_need, H_build, kappa, False):
        return False
    for i in range(n):
        for a in range(dim):
            x_ext[i, a] = x[i, a]
    for g in range(src.shape[0]):
        for a in range(dim):
            x_ext[n + g, a] = x[src[g], a]
        x_ext[n + g, 0] = 2.0 * wall[g] - x[src[g], 0]
    for i in range(n):
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            if dim == 1:
                d = x_ext[i, 0] - x_ext[j, 0]
                dx[k, 0] = d
                r[k] = abs(d)
            else:
                s = 0.0
                for a in range(dim):
                    d = x_ext[i, a] - x_ext[j, a]
                    dx[k, a] = d
                    s += d * d
                r[k] = np.sqrt(s)
    return True


# Stand-ins for the wrap counts and box of an open box (never read there).
_NO_WRAP = np.zeros((0, 0), np.int64)
_NO_BOX = np.zeros(0)


@njit(cache=True)
def _skin_holds(x, x0, dwrap, L, H_need, H_build, kappa, periodic):
    """The skin test of ``reuse_open`` / ``reuse_periodic``: True while a list
    built at x0 with radii H_build still holds every pair within kappa H_need.

    Displacements d_i = x_i - x0_i (+ dwrap_i L in a periodic box, undoing
    the whole-box jumps of wrapped particles); the test is
    H_need_i + (d_i + d_max)/kappa <= H_build_i for every i.
    """
    n, dim = x.shape
    d = np.empty(n)
    dmax = 0.0
    for i in range(n):
        s = 0.0
        for a in range(dim):
            e = x[i, a] - x0[i, a]
            if periodic:
                e = e + dwrap[i, a] * L[a]
            s += e * e
        d[i] = np.sqrt(s)
        dmax = max(dmax, d[i])
    for i in range(n):
        if H_need[i] + (d[i] + dmax) / kappa > H_build[i]:
            return False
    return True


@njit(cache=True, parallel=True)
def reuse_periodic(x, x0, dwrap, H_need, H_build, kappa, L, hi, start, nbr, shift, dx, r):
    """``reuse_open`` for a periodic box without ghosts.

    Particles wrapped since the build (``dwrap``: box lengths subtracted per
    axis since then) have jumped by whole box lengths, so the displacement
    test uses d_i = x_i - x0_i + dwrap_i L, and an entry's image shift becomes
    s + dwrap_i - dwrap_j: the same image of j, the same physical pair. dx =
    (x_i - x_j) + s L and r = sqrt(sum dx^2) are then formed as the cell
    search forms them (s L as float(s) * L), so a kept list gives a fresh
    list's numbers bit for bit. Rows stay in a fresh list's order (j, then
    shift, lexicographic): every image of one j in row i has its shift moved
    by the same integer vector, which keeps their order.
    ``shift`` is the build's (``build(shifts=True)``), relative to x0.
    Returns False (nothing written) when the test fails or a position sits
    on the upper face (a fresh build would wrap it to the lower one).
    """
    n, dim = x.shape
    for i in range(n):
        for a in range(dim):
            if L[a] > 0.0 and x[i, a] >= hi[a]:
                return False
    if not _skin_holds(x, x0, dwrap, L, H_need, H_build, kappa, True):
        return False
    # The axes spelt out (dim is 1 to 3): a loop over them cost this pass,
    # which runs every step, a third more on Gresho 64^2.
    L0 = L[0]
    L1 = L[1] if dim > 1 else 0.0
    L2 = L[2] if dim > 2 else 0.0
    for i in prange(n):  # rows are disjoint: no races
        w0 = dwrap[i, 0]
        w1 = dwrap[i, 1] if dim > 1 else 0
        w2 = dwrap[i, 2] if dim > 2 else 0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            d = _image_d(x[i, 0] - x[j, 0], shift[k, 0] + w0 - dwrap[j, 0], L0)
            dx[k, 0] = d
            s = d * d
            if dim > 1:
                d = _image_d(x[i, 1] - x[j, 1], shift[k, 1] + w1 - dwrap[j, 1], L1)
                dx[k, 1] = d
                s += d * d
            if dim > 2:
                d = _image_d(x[i, 2] - x[j, 2], shift[k, 2] + w2 - dwrap[j, 2], L2)
                dx[k, 2] = d
                s += d * d
            r[k] = np.sqrt(s)
    return True


@njit(cache=True, inline="always")
def _image_d(d, s, La):
    """d + s L on a periodic axis (L > 0), d + 0.0 on another: the cell
    search's sum, bit for bit (s L as float(s) * L)."""
    if La > 0.0:
        return d + np.float64(s) * La
    return d + 0.0


def spatial_order(x: np.ndarray, box_lo, box_hi, width: float) -> np.ndarray:
    """A numbering of particles by cell, row-major (last axis slowest): a permutation.

    Set-ups that draw particles at random number them in this order so that
    neighbours sit near each other in memory. Every pair loop then reads its
    j's from a few nearby cache lines instead of all over the arrays: at
    1e5 particles in 2D a GSPH step is 2.2x and an MPM step 1.3x faster than
    with random numbering (the neighbour search's rows are written in cell
    order too, see the module docstring). Cells of ``width`` (about the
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
