"""The 1D open tube's search: a sorted sweep instead of cells."""

from __future__ import annotations

import numpy as np
from numba import njit

from psph_bench.neighbours.csr import NBR, NeighbourList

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


def build_sorted(x: np.ndarray, H: np.ndarray, kappa: float, n_query: int) -> NeighbourList:
    cap = max(_SORTED_CAP[0], 16 * n_query + 64)
    while True:
        start, nbr, dx, r, npairs = _sorted_build(x, H, kappa, n_query, cap)
        if npairs >= 0:
            _SORTED_CAP[0] = max(_SORTED_CAP[0], int(1.3 * npairs) + 64)
            return NeighbourList(start, nbr[:npairs], dx[:npairs], r[:npairs])
        cap *= 4
