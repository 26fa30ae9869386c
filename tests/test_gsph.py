"""GSPH (Inutsuka 2002): V^2 integrals, pair antisymmetry, conservation, Sod accuracy."""

import math

import numpy as np
import pytest

from psph_bench import config
from psph_bench.cases import shock_tube as riemann_case
from psph_bench.eos import IdealGas
from psph_bench.schemes import SCHEMES, gsph
from psph_bench.solver import Particles, Simulation


def _gauss_mean(f, sigma):
    """<f(s)> over a normal distribution of standard deviation sigma (quadrature)."""
    s = np.linspace(-10.0 * sigma, 10.0 * sigma, 20001)
    w = np.exp(-0.5 * (s / sigma) ** 2)
    return float(np.sum(f(s) * w) / np.sum(w))  # uniform grid: the spacing cancels


@pytest.mark.parametrize("v2", [1, 2])
def test_v2_is_the_gaussian_integral_of_the_interpolated_volume(v2):
    # Left at s = -r/2, right at +r/2; the kernel product is a Gaussian of variance h_G^2/4.
    VL, VR, VpL, VpR, r, hG = 1.3, 0.4, -2.0, 0.7, 0.3, 0.25
    if v2 == 1:
        C, D = (VR - VL) / r, 0.5 * (VR + VL)

        def V(s):
            return C * s + D
    else:
        # Hermite cubic through the values and slopes at the two ends.
        A = np.array(
            [
                [(-r / 2) ** 3, (r / 2) ** 2, -r / 2, 1.0],
                [(r / 2) ** 3, (r / 2) ** 2, r / 2, 1.0],
                [3 * (r / 2) ** 2, -r, 1.0, 0.0],
                [3 * (r / 2) ** 2, r, 1.0, 0.0],
            ]
        )
        a, b, c, d = np.linalg.solve(A, [VL, VR, VpL, VpR])

        def V(s):
            return ((a * s + b) * s + c) * s + d

    expect = _gauss_mean(lambda s: V(s) ** 2, hG / 2.0)
    got = gsph.v2_integral.py_func(v2, hG, VL, VR, VpL, VpR, r)
    assert got == pytest.approx(expect, rel=1e-9)


def test_gaussian_length_matches_the_kernel_variance():
    cfg = config.load("configs/sod.yaml", ["schemes=[gsph]"])

    class _Sim:
        kid, dim = 0, 1
        eos = IdealGas()

    p = gsph.setup(cfg, _Sim())
    assert p.hg_factor == pytest.approx(0.365, abs=1e-3)  # docs/schemes.md: h_G = 0.365 H in 1D
    assert p.kk == pytest.approx(math.sqrt(2.0))
    cfg["gsph"]["sqrt2_kernel"] = False
    cfg["gsph"]["v2_length"] = "pysph"
    p = gsph.setup(cfg, _Sim())
    assert (p.kk, p.hg_factor) == (1.0, 0.5)
    assert gsph.force_kappa(p) == 1.0


def _lattice(dim, n_side, seed):
    rng = np.random.default_rng(seed)
    d = 1.0 / n_side
    g = (np.arange(n_side) + 0.5) * d
    x = np.stack(np.meshgrid(*([g] * dim), indexing="ij"), axis=-1).reshape(-1, dim)
    x = np.mod(x + 0.15 * d * rng.standard_normal(x.shape), 1.0)
    n = x.shape[0]
    return Particles(
        x=x,
        v=0.1 * rng.standard_normal((n, dim)),
        m=np.full(n, d**dim),
        e=1.0 + 0.2 * rng.random(n),
        spacing=np.full(n, d),
        dim=dim,
        box_lo=np.zeros(dim),
        box_hi=np.ones(dim),
        periodic=(True,) * dim,
        walls=False,
        energy=True,
    )


@pytest.mark.parametrize(
    "dim,n_side,ngb,opts",
    [
        (1, 64, 6, []),
        (1, 4, 6, []),  # support wider than half the box: periodic self-images
        (1, 64, 6, ["gsph.riemann=hllc", "gsph.v2=cubic", "gsph.adke=true"]),
        (2, 16, 20, []),
        (2, 16, 20, ["gsph.order=1", "gsph.v2=delta", "gsph.sqrt2_kernel=false"]),
    ],
)
def test_pair_terms_reach_both_particles_and_conserve(dim, n_side, ngb, opts):
    """The pair pass gives each pair's terms to both particles as it makes
    them: its sums equal a gather written out here from the pass's own fluxes
    (each entry reads its pair's flux at the owner entry, found by a search of
    the partner's row: every pair has both entries, periodic self-images
    included), and the force conserves momentum and energy to round-off."""
    cfg = config.load("configs/sod.yaml", ["schemes=[gsph]", f"neighbours.gsph={ngb}", *opts])
    sim = Simulation(cfg, SCHEMES["gsph"], _lattice(dim, n_side, seed=dim + n_side))
    nl, st = sim.nl, sim.params.state
    inputs = st["last_inputs"]
    flux = np.zeros((nl.nbr.size, 3))
    _blocks, acc, sig = inputs[-3:]
    gsph.pair_pass(*inputs[:-2], acc.copy(), sig.copy(), flux, np.empty((0, 6)),
                    np.zeros((sim.n, 5), dtype=np.int64))
    m, v, e, H = sim.me, sim.ve, sim.ee, sim.He
    kk = sim.params.kk
    a_ref = np.zeros((sim.n, dim))
    du_ref = np.zeros(sim.n)
    n_checked = 0
    for i in range(sim.n):
        for k in range(nl.start[i], nl.start[i + 1]):
            j = int(nl.nbr[k])
            rij = nl.r[k]
            if rij <= 0.0 or rij >= kk * max(H[i], H[j]):
                continue
            if gsph.owner(i, j, k, nl.dx, dim):
                kp, s = k, -1.0
            else:
                row = range(nl.start[j], nl.start[j + 1])
                (kp,) = [q for q in row if nl.nbr[q] == i and np.array_equal(nl.dx[q], -nl.dx[k])]
                s = 1.0
                n_checked += 1
            pf, pfv, kc = flux[kp]
            ek = nl.dx[k] / rij
            a_ref[i] -= m[j] * pf * ek
            du_ref[i] -= m[j] * (s * pfv - pf * (v[i] @ ek))
            du_ref[i] += m[j] * kc * (e[i] - e[j])
    assert n_checked > 0
    scale = np.abs(a_ref).max()
    np.testing.assert_allclose(sim.a, a_ref, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(sim.dedt, du_ref, rtol=0, atol=1e-12 * np.abs(du_ref).max())
    # Total momentum and total energy are conserved by the force to round-off.
    m = sim.m
    ma = m[:, None] * sim.a
    assert np.all(np.isfinite(ma)) and np.abs(ma).sum() > 0
    assert np.abs(ma.sum(axis=0)).max() <= 1e-13 * np.abs(ma).sum()
    power = m * (np.sum(sim.v * sim.a, axis=1) + sim.dedt)
    scale = np.abs(m * np.sum(sim.v * sim.a, axis=1)).sum() + np.abs(m * sim.dedt).sum()
    assert abs(power.sum()) <= 1e-13 * scale


def test_results_do_not_depend_on_the_thread_count():
    """The pair pass's row blocks are a fixed number, whatever the threads: a
    one-thread and a two-thread evaluation give the same bits."""
    from numba import get_num_threads, set_num_threads

    cfg = config.load("configs/sod.yaml", ["schemes=[gsph]", "neighbours.gsph=20"])
    was = get_num_threads()
    out = []
    try:
        for t in (1, min(2, was)):
            set_num_threads(t)
            sim = Simulation(cfg, SCHEMES["gsph"], _lattice(2, 16, seed=5))
            out.append((sim.a.copy(), sim.dedt.copy()))
    finally:
        set_num_threads(was)
    assert np.array_equal(out[0][0], out[1][0]) and np.array_equal(out[0][1], out[1][1])
    assert gsph.N_BLOCKS >= 2


def _sod(opts):
    cfg = config.load("configs/sod.yaml", ["schemes=[gsph]", *opts])
    sim = Simulation(cfg, SCHEMES["gsph"], riemann_case.setup(cfg, "gsph"))
    sim.run(cfg["t_end"], [0, cfg["t_end"]], lambda s: None)
    x = sim.x[:, 0]
    rho_ex, _, _, _ = riemann_case.exact(cfg).sample(x, cfg["t_end"], cfg["x0"])
    w = (x > -0.4) & (x < 0.4)
    l1 = float(np.mean(np.abs(sim.rho[w] - rho_ex[w])))
    drift = abs(sim.energies()["E_tot"] - sim.E0) / sim.E0
    return sim, l1, drift


# Calibrated on the paper's Sod (gamma 1.46, 720 particles, t = 0.15, 6 neighbours):
# measured L1(rho) = 2.43e-3 (exact), 2.39e-3 (HLLC), 5.90e-3 (first order).
@pytest.mark.parametrize(
    "opts,l1_max",
    [([], 2.8e-3), (["gsph.riemann=hllc"], 2.8e-3), (["gsph.order=1"], 6.8e-3)],
    ids=["exact", "hllc", "first-order"],
)
def test_sod_against_exact_solution(opts, l1_max):
    sim, l1, drift = _sod(opts)
    assert l1 <= l1_max
    assert drift <= 1e-5  # total energy conserved to the integrator's error (measured ~1e-6)
    d = gsph.diagnostics(sim, sim.params)
    assert all(isinstance(v, (int, float)) for v in d.values())
    assert 0.0 <= d["first_order_fraction"] <= 1.0
    if "gsph.order=1" in opts:
        assert d["limited_fraction"] == 0.0 and d["first_order_fraction"] == 0.0
    if not opts:
        assert 1.0 <= d["riemann_iters_mean_last"] <= gsph.MAX_ITER
        fields = gsph.snapshot_fields(sim, sim.params)
        assert fields["DensityGradients"][0].shape == (sim.n, 1)


@pytest.mark.parametrize("kernel", ["wendland_c4", "gaussian"])
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_renormalised_gradients_are_exact_for_linear_fields(dim, kernel):
    """The first pass's gradients (``gsph.gradients``) reproduce a linear
    field's gradient to round-off at every particle of a jittered set, edges
    included: S = M grad f exactly when f_j - f_i = grad f . (x_j - x_i).
    Nothing else tested this pass in 2D or 3D: a sign flipped in its 2D dP/dy
    moved Gresho's max v_r threefold and passed every test."""
    from psph_bench import neighbours
    from psph_bench.kernels import KERNEL_IDS
    from psph_bench.schemes.gsph.gradients import gradients

    rng = np.random.default_rng(11 + dim)
    side = {1: 40, 2: 14, 3: 7}[dim]
    g = (np.arange(side) + 0.5) / side
    x = np.stack(np.meshgrid(*([g] * dim), indexing="ij"), axis=-1).reshape(-1, dim)
    x = x + 0.15 / side * rng.standard_normal(x.shape)
    n = x.shape[0]
    H = np.full(n, 2.6 / side) * (1.0 + 0.05 * rng.random(n))
    nl = neighbours.build(x, H, 1.0, np.zeros(dim) - 0.5, np.ones(dim) + 0.5, [False] * dim)
    a_rho, a_P = rng.normal(size=dim), rng.normal(size=dim)
    B = rng.normal(size=(dim, dim))  # v = x B: dv_b/dx_a = B[a, b]
    rho = 3.0 + x @ a_rho
    P = 2.0 + x @ a_P
    v = x @ B
    m = np.full(n, 1.0 / n)
    g_rho, g_P = np.zeros((n, dim)), np.zeros((n, dim))
    g_v, div_v = np.zeros((n, dim, dim)), np.zeros(n)
    work = np.zeros((n, dim, 3 * dim + 2))
    gradients(v, m, H, rho, P, nl.start, nl.nbr, nl.dx, nl.r, n, dim, KERNEL_IDS[kernel],
              g_rho, g_P, g_v, div_v, work)
    np.testing.assert_allclose(g_rho, np.broadcast_to(a_rho, (n, dim)), rtol=0, atol=1e-11)
    np.testing.assert_allclose(g_P, np.broadcast_to(a_P, (n, dim)), rtol=0, atol=1e-11)
    np.testing.assert_allclose(g_v, np.broadcast_to(B, (n, dim, dim)), rtol=0, atol=1e-11)
    np.testing.assert_allclose(div_v, np.trace(B), rtol=0, atol=1e-11)
