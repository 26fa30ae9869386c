"""Neighbour lists: against cKDTree and brute force, periodic images, exactness."""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest
from scipy.spatial import cKDTree

from psph_bench import neighbours as nbs


def _random_set(rng, n, dim, L=1.0):
    return rng.random((n, dim)) * L


def _rows(nl):
    return np.repeat(np.arange(nl.start.size - 1), np.diff(nl.start))


def _assert_same(a, b):
    for name, u, v in zip(nbs.NeighbourList._fields, a, b, strict=True):
        if u is None or v is None:  # shift: only when asked for
            assert u is v, name
            continue
        assert u.shape == v.shape, name
        assert u.dtype == v.dtype, name
        np.testing.assert_array_equal(u, v, err_msg=name)


def _assert_well_formed(nl, x, L, periodic):
    """Sorted rows, r = |dx|, and dx - (x_i - x_j) an integer number of box lengths."""
    rows = _rows(nl)
    assert nl.start[0] == 0 and np.all(np.diff(nl.start) >= 0)
    np.testing.assert_allclose(nl.r, np.sqrt((nl.dx**2).sum(axis=1)), rtol=1e-15, atol=0)
    shift = (nl.dx - (x[rows] - x[nl.nbr])) / L
    s = np.rint(shift)
    np.testing.assert_allclose(shift, s, atol=1e-9)
    assert np.all(s[:, ~np.asarray(periodic)] == 0)
    # Row order: j ascending, then the shift vector lexicographically.
    keys = np.column_stack([rows, nl.nbr, s])
    order = np.lexsort(keys.T[::-1])
    np.testing.assert_array_equal(order, np.arange(rows.size))


def _kdtree_pairs(x, H, kappa, L, periodic):
    """Set of (i, j) with r_ij < kappa max(H_i, H_j), minimum image; supports < L/2."""
    box = L if all(periodic) else None
    tree = cKDTree(x, boxsize=box)
    ball = tree.query_ball_point(x, kappa * H)  # r <= kappa H_i
    pairs = set()
    for i, js in enumerate(ball):
        for j in js:
            if j != i:
                pairs.add((i, j))
                pairs.add((j, i))  # r_ij < kappa H_i also lists (j, i)
    return pairs


@pytest.mark.parametrize("dim", (1, 2, 3))
@pytest.mark.parametrize("periodic", (False, True))
def test_against_kdtree(dim, periodic):
    rng = np.random.default_rng(10 * dim + periodic)
    n = {1: 400, 2: 1500, 3: 2000}[dim]
    x = _random_set(rng, n, dim)
    n_ngb = {1: 6, 2: 40, 3: 60}[dim]
    vd = {1: 2.0, 2: np.pi, 3: 4 * np.pi / 3}[dim]
    H0 = (n_ngb / (vd * n)) ** (1.0 / dim)
    H = H0 * rng.uniform(0.7, 1.3, n)
    per = [periodic] * dim
    nl = nbs.build(x, H, 1.0, [0.0] * dim, [1.0] * dim, per)
    _assert_well_formed(nl, x, 1.0, per)
    got = set(zip(_rows(nl).tolist(), nl.nbr.tolist(), strict=True))
    assert len(got) == nl.nbr.size  # one image per pair when supports < L/2
    assert got == _kdtree_pairs(x, H, 1.0, 1.0, per)
    # Distances are the minimum-image ones.
    rows = _rows(nl)
    diff = x[rows] - x[nl.nbr]
    if periodic:
        diff -= np.rint(diff)
    np.testing.assert_allclose(nl.r, np.linalg.norm(diff, axis=1), rtol=1e-12)


@pytest.mark.parametrize("kappa", (1.0, np.sqrt(2.0)))
def test_kappa_and_tenfold_H(kappa):
    rng = np.random.default_rng(3)
    n = 1200
    x = _random_set(rng, n, 2)
    # H varies tenfold across the box (a smooth gradient plus noise).
    H = 0.012 * (1.0 + 9.0 * x[:, 0]) * rng.uniform(0.9, 1.1, n)
    for per in ([True, True], [False, True], [False, False]):
        nl = nbs.build(x, H, kappa, [0, 0], [1, 1], per)
        _assert_same(nl, nbs.brute_force(x, H, kappa, [0, 0], [1, 1], per))
        if all(per) or not any(per):
            got = set(zip(_rows(nl).tolist(), nl.nbr.tolist(), strict=True))
            assert got == _kdtree_pairs(x, H, kappa, 1.0, per)


@pytest.mark.parametrize(
    "dim, n, hmin, hmax",
    [(1, 12, 0.3, 1.6), (2, 60, 0.2, 0.8), (2, 25, 1.0, 1.5), (3, 30, 0.3, 0.8)],
)
def test_large_supports_several_images(dim, n, hmin, hmax):
    """Supports up to and beyond the box: every image is its own entry."""
    rng = np.random.default_rng(dim * 100 + n)
    L = np.array([1.0, 0.7, 1.3][:dim])
    x = rng.random((n, dim)) * L
    H = rng.uniform(hmin, hmax, n) * L.min()
    per = [True] * dim
    nl = nbs.build(x, H, 1.0, np.zeros(dim), L, per)
    bf = nbs.brute_force(x, H, 1.0, np.zeros(dim), L, per)
    _assert_same(nl, bf)
    _assert_well_formed(nl, x, L, per)
    rows = _rows(nl)
    pairs, mult = np.unique(np.column_stack([rows, nl.nbr]), axis=0, return_counts=True)
    assert mult.max() >= 2  # several images of one neighbour
    if hmax > 1.0:
        assert np.any(rows == nl.nbr)  # periodic images of i itself
    assert not np.any((rows == nl.nbr) & (nl.r == 0.0))  # but never the self pair
    # Mixed: periodic along one axis only.
    if dim > 1:
        per = [True] + [False] * (dim - 1)
        _assert_same(
            nbs.build(x, H, 1.0, np.zeros(dim), L, per),
            nbs.brute_force(x, H, 1.0, np.zeros(dim), L, per),
        )


def test_single_particle_self_images():
    x = np.array([[0.25]])
    nl = nbs.build(x, np.array([1.5]), 1.0, [0.0], [1.0], [True])
    np.testing.assert_array_equal(nl.start, [0, 2])
    np.testing.assert_array_equal(nl.nbr, [0, 0])
    np.testing.assert_array_equal(nl.dx[:, 0], [-1.0, 1.0])  # shifts s = -1, +1 in order
    nl = nbs.build(x, np.array([0.9]), 1.0, [0.0], [1.0], [True])
    assert nl.nbr.size == 0


def _partner_check(nl, exact_bits):
    """Entry (i, j, dx) has a partner (j, i, -dx): same multiset of images."""
    rows = _rows(nl)
    by_pair = defaultdict(list)
    for e in range(rows.size):
        by_pair[(rows[e], nl.nbr[e])].append(e)
    for (i, j), es in by_pair.items():
        mine = nl.dx[es]
        theirs = nl.dx[by_pair[(j, i)]]
        assert len(theirs) == len(mine)
        # Images of the partner come in reversed shift order.
        a = mine[np.lexsort(mine.T[::-1])]
        b = (-theirs)[np.lexsort((-theirs).T[::-1])]
        if exact_bits:
            np.testing.assert_array_equal(a.view(np.int64), b.view(np.int64))
        else:
            np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(nl.r[es], nl.r[by_pair[(j, i)]][::-1])


@pytest.mark.parametrize("dim", (1, 2, 3))
def test_dx_antisymmetry_exact(dim):
    rng = np.random.default_rng(7 + dim)
    n = {1: 50, 2: 300, 3: 300}[dim]
    L = np.array([1.0, 3.0, 0.5][:dim])
    x = rng.random((n, dim)) * L
    H = rng.uniform(0.1, 0.6, n) * L.min()  # some supports beyond L/2: several images
    _partner_check(nbs.build(x, H, 1.0, np.zeros(dim), L, [True] * dim), exact_bits=True)
    _partner_check(nbs.build(x, H, 1.0, np.zeros(dim), L, [False] * dim), exact_bits=True)


def test_dx_antisymmetry_lattice():
    # On a lattice some components are exactly 0 for both (i, j) and (j, i):
    # equal as numbers (+0.0 == -0.0), not as bit patterns.
    g = (np.arange(12) + 0.5) / 12
    x = np.stack(np.meshgrid(g, g[:10] * 10 / 12), axis=-1).reshape(-1, 2)
    H = np.full(len(x), 0.3)
    nl = nbs.build(x, H, 1.0, [0, 0], [1, 10 / 12], [True, True])
    _partner_check(nl, exact_bits=False)
    _assert_same(nl, nbs.brute_force(x, H, 1.0, [0, 0], [1, 10 / 12], [True, True]))


def test_ghost_candidates_n_query():
    """Particles n_query.. are candidates but get no rows (mirror ghosts)."""
    rng = np.random.default_rng(5)
    n_real = 300
    x = np.sort(rng.random(n_real))[:, None]
    H = np.full(n_real, 0.02) * rng.uniform(0.8, 1.2, n_real)
    depth = 2 * H.max()
    lo_src = np.flatnonzero(x[:, 0] < depth)
    hi_src = np.flatnonzero(x[:, 0] > 1 - depth)
    xg = np.concatenate([-x[lo_src], 2.0 - x[hi_src]])  # reflected in the walls at 0 and 1
    xe = np.concatenate([x, xg])
    He = np.concatenate([H, H[lo_src], H[hi_src]])
    nl = nbs.build(xe, He, 1.0, [0.0], [1.0], [False], n_query=n_real)
    assert nl.start.size == n_real + 1
    assert nl.nbr.max() >= n_real  # ghosts appear as neighbours
    _assert_same(nl, nbs.brute_force(xe, He, 1.0, [0.0], [1.0], [False], n_query=n_real))
    full = nbs.build(xe, He, 1.0, [0.0], [1.0], [False])
    k = full.start[n_real]
    _assert_same(
        nl, nbs.NeighbourList(full.start[: n_real + 1], full.nbr[:k], full.dx[:k], full.r[:k])
    )
    # 2D, periodic in y, ghosts outside the open x range.
    x2 = rng.random((400, 2))
    H2 = np.full(400, 0.05)
    xg2 = x2[x2[:, 0] < 0.1] * [-1, 1]
    xe2 = np.concatenate([x2, xg2])
    He2 = np.concatenate([H2, H2[: len(xg2)]])
    _assert_same(
        nbs.build(xe2, He2, 1.0, [0, 0], [1, 1], [False, True], n_query=400),
        nbs.brute_force(xe2, He2, 1.0, [0, 0], [1, 1], [False, True], n_query=400),
    )


def test_positions_outside_the_box():
    rng = np.random.default_rng(11)
    x = rng.random((500, 2)) * 1.2 - 0.1  # up to 0.1 outside on every side
    H = np.full(500, 0.07)
    for per in ([False, False], [True, False], [True, True]):
        _assert_same(
            nbs.build(x, H, 1.0, [0, 0], [1, 1], per),
            nbs.brute_force(x, H, 1.0, [0, 0], [1, 1], per),
        )
    # A periodic particle inside the box keeps its position bit for bit.
    xin = rng.random((50, 1))
    nl = nbs.build(xin, np.full(50, 0.2), 1.0, [0.0], [1.0], [True])
    rows = _rows(nl)
    d = nl.dx[:, 0] - (xin[rows, 0] - xin[nl.nbr, 0])
    assert set(np.unique(d)) <= {-1.0, 0.0, 1.0}


def test_count_inside_lattice():
    # 1D lattice, N_ngb = 4 (H = 2 spacings): two others strictly inside H (docs/metrics.md).
    x = (np.arange(40) + 0.5)[:, None]
    H = np.full(40, 2.0)
    nl = nbs.build(x, H, 1.0, [0.0], [40.0], [True])
    assert nbs.count_inside(nl, H, 40) == (2.0, 0.0)
    nl = nbs.build(x, H, 1.5, [0.0], [40.0], [True])  # wider pass, same count inside H
    assert nbs.count_inside(nl, H, 40) == (2.0, 0.0)
    nl = nbs.build(x, H, 1.0, [0.0], [40.0], [False])  # open ends: the end particles have 1
    mean, std = nbs.count_inside(nl, H, 40)
    assert mean == pytest.approx((38 * 2 + 2 * 1) / 40) and std > 0


def test_empty_and_validation():
    x = np.random.default_rng(0).random((10, 2))
    H = np.full(10, 0.3)
    nl = nbs.build(x, H, 1.0, [0, 0], [1, 1], [True, True], n_query=0)
    assert nl.start.tolist() == [0] and nl.nbr.size == 0 and nl.dx.shape == (0, 2)
    with pytest.raises(ValueError):
        nbs.build(x, H[:5], 1.0, [0, 0], [1, 1], [True, True])
    with pytest.raises(ValueError):
        nbs.build(x, H, 1.0, [0, 0], [1, 1], [True, True], n_query=11)
    with pytest.raises(ValueError):
        nbs.build(x, -H, 1.0, [0, 0], [1, 1], [True, True])
    with pytest.raises(ValueError):
        nbs.build(x, H, 1.0, [0, 0], [1, 0], [True, True])


def test_kept_list_covers_moved_particles_or_is_refused():
    """reuse_open refreshes a kept list only while it holds every pair in reach."""
    rng = np.random.default_rng(5)
    n = 300
    x0 = np.sort(rng.random(n))[:, None]
    H = np.full(n, 0.02) * (1.0 + rng.random(n))
    skin = 0.3
    Hb = H * (1.0 + skin)
    lo, hi = np.zeros(1), np.ones(1)
    nl = nbs.build(x0, Hb, 1.0, lo, hi, (False,))
    src = np.empty(0, np.int64)
    wall = np.empty(0)
    refused = accepted = 0
    for scale in (1e-4, 1e-3, 3e-3, 1e-2, 3e-2):
        x = x0 + scale * rng.standard_normal(x0.shape)
        H_need = H * (1.0 + 0.05 * rng.random(n))
        x_ext = np.empty_like(x)
        kept = nbs.NeighbourList(nl.start.copy(), nl.nbr.copy(), nl.dx.copy(), nl.r.copy())
        if not nbs.reuse_open(x, x0, H_need, Hb, 1.0, src, wall, x_ext, *kept[:4]):
            refused += 1
            continue
        accepted += 1
        ref = nbs.brute_force(x, H_need, 1.0, lo, hi, (False,))
        assert np.array_equal(kept.dx[:, 0], x[np.repeat(np.arange(n), np.diff(kept.start)), 0]
                              - x[kept.nbr, 0])
        assert np.array_equal(kept.r, np.abs(kept.dx[:, 0]))
        for i in range(n):  # every needed pair is kept, with the same r bit for bit
            have = dict(zip(kept.nbr[kept.start[i]:kept.start[i + 1]],
                            kept.r[kept.start[i]:kept.start[i + 1]], strict=True))
            for j, r in zip(ref.nbr[ref.start[i]:ref.start[i + 1]],
                            ref.r[ref.start[i]:ref.start[i + 1]], strict=True):
                assert have[j] == r
    assert accepted >= 2 and refused >= 1


def _shifts_from_dx(x, nl, L):
    """Each entry's image shift, read back from its dx: s = rint((dx - (x_i -
    x_j)) / L) on the periodic axes (exact: |s| is a small integer and dx's
    rounding error is far below L/2)."""
    i = _rows(nl)
    d = nl.dx - (x[i] - x[nl.nbr])
    return np.where(L > 0, np.rint(d / np.where(L > 0, L, 1.0)), 0).astype(np.int8)


@pytest.mark.parametrize("H0", [0.05, 0.3])  # 0.3: reach > L/2, rows hold images of one j
@pytest.mark.parametrize("periodic", [(True, True), (True, False)])
def test_build_gives_image_shifts_of_the_given_positions(H0, periodic):
    """build(shifts=True): each entry's shift, relative to the positions as
    given (some outside the box, which the build wraps first), is the one its
    dx holds; the list itself is the list without shifts, bit for bit."""
    rng = np.random.default_rng(4)
    n, box = 400, np.array([1.0, 0.7])
    x = rng.random((n, 2)) * box
    x[:20, 0] += 1.0     # a box length beyond the upper x face
    x[20:40, 0] -= 2.0   # two below the lower one
    x[40:50, 0] = box[0]  # on the upper face: wrapped to the lower one
    H = np.full(n, H0) * (1.0 + 0.5 * rng.random(n))
    L = np.where(periodic, box, 0.0)
    buf = nbs.ListBuffers()
    for out in (None, buf, buf):  # fresh arrays, then a buffer (grown, then reused)
        nl = nbs.build(x, H, 1.0, np.zeros(2), box, periodic, out=out, shifts=True)
        plain = nbs.build(x, H, 1.0, np.zeros(2), box, periodic)
        assert plain.shift is None
        for a, b in zip(nl[:4], plain[:4], strict=True):
            assert np.array_equal(a, b)
        assert nl.shift.dtype == np.int8 and nl.shift.shape == nl.dx.shape
        assert np.array_equal(nl.shift, _shifts_from_dx(x, nl, L))
        assert np.any(nl.shift[:, 0] != 0)  # the wrapped particles at least
        assert np.any(nl.shift[:, 1] != 0) == periodic[1]


@pytest.mark.parametrize("H0", [0.05, 0.3])  # 0.3: reach > L/2, rows hold images of one j
def test_kept_periodic_list_follows_wraps_bit_for_bit(H0):
    """reuse_periodic: after moves that wrap particles, each kept row, less the
    entries out of reach, is the fresh cell search's row: same j's in the same
    order, dx and r bit for bit."""
    rng = np.random.default_rng(9)
    n, box = 300, np.array([1.0, 0.7])
    lo = np.zeros(2)
    L = box.copy()
    x0 = rng.random((n, 2)) * box
    x0[:10, 0] = box[0] - 1e-5  # next to the upper x face
    x0[10:20, 1] = 1e-5         # next to the lower y face
    H = np.full(n, H0) * (1.0 + 0.5 * rng.random(n))
    Hb = H * 1.4
    nl = nbs.build(x0, Hb, 1.0, lo, box, (True, True), shifts=True)
    shift = nl.shift
    assert shift.dtype == np.int8 and shift.shape == nl.dx.shape
    assert np.array_equal(shift, _shifts_from_dx(x0, nl, L))
    refused = accepted = wrapped = 0
    dup = any(np.any(np.diff(nl.nbr[nl.start[i]:nl.start[i + 1]]) == 0) for i in range(n))
    assert dup == (H0 > 0.2)
    for scale in (2e-4, 5e-4, 1e-3, 0.1):
        u = x0 + scale * rng.standard_normal(x0.shape)
        u[:10, 0] = x0[:10, 0] + scale  # across the faces: these wrap
        u[10:20, 1] = x0[10:20, 1] - scale
        x = lo + np.mod(u - lo, box)
        dwrap = np.rint((u - x) / box).astype(np.int64)
        wrapped += int(np.any(dwrap != 0))
        H_need = H * (1.0 + 0.05 * rng.random(n))
        kept = nbs.NeighbourList(nl.start.copy(), nl.nbr.copy(), nl.dx.copy(), nl.r.copy())
        sh = shift.copy()
        if not nbs.reuse_periodic(x, x0, dwrap, H_need, Hb, 1.0, L, box, kept.start, kept.nbr,
                                  sh, kept.dx, kept.r):
            refused += 1
            continue
        assert np.array_equal(sh, shift)  # read, never written
        accepted += 1
        ref = nbs.build(x, H_need, 1.0, lo, box, (True, True))
        for i in range(n):
            ks = [k for k in range(kept.start[i], kept.start[i + 1])
                  if kept.r[k] < max(H_need[i], H_need[kept.nbr[k]])]
            rs = range(ref.start[i], ref.start[i + 1])
            assert [kept.nbr[k] for k in ks] == [ref.nbr[k] for k in rs]
            assert [kept.dx[k].tobytes() for k in ks] == [ref.dx[k].tobytes() for k in rs]
            assert [kept.r[k] for k in ks] == [ref.r[k] for k in rs]
    assert accepted >= 2 and refused >= 1 and wrapped >= 2


@pytest.mark.parametrize("runs", [0, 1, 2, 3, 9, 27])
@pytest.mark.parametrize("nk", [0, 1, 2, 7, 33, 200])
def test_candidate_sort_orders_by_key(nk, runs):
    """The per-cell candidate sort (a natural merge sort) gives the argsort
    order, with each position carried along, whether the keys arrive as a
    few ascending runs (one per cell image, as the gather makes them, with
    an odd run count left over) or shuffled; nothing is written past nk."""
    rng = np.random.default_rng(nk + 100 * runs)
    key0 = rng.permutation(10 * nk + 1)[:nk].astype(np.int64)  # unique keys
    if runs:  # split into `runs` pieces, each sorted
        cuts = np.sort(rng.integers(0, nk + 1, runs - 1))
        key0 = np.concatenate([np.sort(p) for p in np.split(key0, cuts)])
    qv0 = rng.integers(0, 1000, nk).astype(np.int64)
    o = np.argsort(key0)
    want_k, want_q = key0[o], qv0[o]
    key = np.full(nk + 3, -1, np.int64)
    qv = np.full(nk + 3, -1, np.int64)
    nbs.cells._sort_candidates(nk, key0.copy(), qv0.copy(), key, qv, np.empty(nk + 1, np.int64))
    assert np.array_equal(key[:nk], want_k) and np.array_equal(qv[:nk], want_q)
    assert np.all(key[nk:] == -1)  # nothing written past nk


def test_list_buffers_give_a_fresh_build_bit_for_bit():
    """build(out=ListBuffers) writes the same list as fresh arrays, as the
    buffers grow (a larger support) and when they are reused at a smaller one;
    the list is a view of the buffers, so a second buffer keeps it intact."""
    rng = np.random.default_rng(3)
    x = rng.random((400, 2))
    lo, hi, per = np.zeros(2), np.ones(2), (True, True)
    bufs = (nbs.ListBuffers(), nbs.ListBuffers())
    kept = []
    for k, H0 in enumerate((0.05, 0.12, 0.04)):
        H = H0 * (1.0 + 0.3 * rng.random(400))
        got = nbs.build(x, H, 1.0, lo, hi, per, out=bufs[k % 2], shifts=True)
        ref = nbs.build(x, H, 1.0, lo, hi, per, shifts=True)
        for a, b in zip(got, ref, strict=True):
            assert a.tobytes() == b.tobytes() and a.shape == b.shape
        assert got.dx.flags.c_contiguous
        kept.append((got, ref))
    first = kept[0][0]  # buffer 0 served build 2 since
    assert np.shares_memory(first.nbr, kept[2][0].nbr)
    assert np.shares_memory(first.shift, kept[2][0].shift)
    prev, ref1 = kept[1]  # buffer 1: untouched by build 2
    assert prev.nbr.tobytes() == ref1.nbr.tobytes() and prev.r.tobytes() == ref1.r.tobytes()
