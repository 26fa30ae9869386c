"""Keeping a list across steps (a Verlet skin): the skin test and the
refresh of dx and r at new positions, for open boxes with mirror ghosts and
for periodic boxes with per-entry image shifts."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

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
