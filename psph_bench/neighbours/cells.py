"""The cell-list search (the package docstring gives the algorithm): the
grid and its image tables, the counting sort by cell, and the compiled
count and fill passes."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

# Cells per support radius R along an axis. 1 (3^d cells of size R) beats
# 2 (5^d cells of size R/2, fewer distance tests) in 1D, 2D and 3D: more
# queries share each cell's candidate buffer and its sort.
_CELLS_PER_SUPPORT = 1
# Relative margin on the support when sizing cells, so that a position
# rounded into a neighbouring cell can never be missed.
_MARGIN = 1e-6


# --------------------------------------------------------------------------
# Compiled parts. Coordinates live in three slots with the dim real axes
# last (slot 3 - dim + a holds axis a; the leading slots are zero, with one
# cell and no images), so one compiled variant serves 1D, 2D and 3D: the
# zero slots cost a few flops per candidate and save two more compilations.


@njit(cache=True)
def wrap_positions(xp, lo, Lbox, per):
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
def bin_sort(xw, H, lo, Lbox, nc):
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
def max_candidates(cstart, nc, m, tc):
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
def count_rows(n_query, nchunk, maxc, xs, Hs, js, cstart, nc, m, tc, tk, shimg, kappa, bits):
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
def fill_rows(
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


def grid(N, R, dim, Lbox, Lsh, per):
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
