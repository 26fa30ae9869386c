"""The O(N^2) reference search (``brute_force``): every pair and image shift
tested explicitly, rows in the cell search's order."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from psph_bench.neighbours.csr import NBR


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
def brute(n_query, xw, H, kappa, Lsh, per, dim):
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
