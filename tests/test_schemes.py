"""Identities every scheme must satisfy, parametrised over the registry.

A scheme added to SCHEMES is tested here automatically: bit-exact pair
antisymmetry, total momentum conserved to round-off on a perturbed periodic
lattice (1D and 2D), the power balance of the forces to round-off, total
energy conserved to the integrator's error on the paper's tubes, and both
tubes against their exact solutions with calibrated bounds.
"""

from __future__ import annotations

import numpy as np
import pytest

from psph_bench import config
from psph_bench.cases import shock_tube as riemann
from psph_bench.integrators import INTEGRATORS
from psph_bench.schemes import SCHEMES
from psph_bench.solver import Particles, Simulation
from tests.conftest import CONFIGS

# A feasible neighbour count per scheme and dimension (P-SPH's hard core
# bounds it to about 3.7-4.9 in 1D and 13-22 on a 2D lattice).
NGB = {1: {"mpm": 6, "gsph": 6, "psph": 4}, 2: {"mpm": 18, "gsph": 18, "psph": 18}}


def _lattice(dim: int, n_side: int, seed: int, periodic: bool) -> Particles:
    rng = np.random.default_rng(seed)
    if dim == 1:
        x = ((np.arange(n_side) + 0.5) / n_side)[:, None]
        box = np.array([1.0])
    else:
        ny = n_side
        nx = n_side
        a = 1.0 / nx
        box = np.array([1.0, ny * a * np.sqrt(3) / 2])
        jj, ii = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
        x = np.stack([(ii + 0.5 * (jj % 2) + 0.25) * a, (jj + 0.5) * a * np.sqrt(3) / 2],
                     axis=-1).reshape(-1, 2)
    n = x.shape[0]
    spacing = (np.prod(box) / n) ** (1 / dim)
    x = x + 0.08 * spacing * rng.standard_normal(x.shape)
    x = np.mod(x, box)
    v = 0.1 * rng.standard_normal((n, dim))
    e = 1.0 + 0.2 * rng.random(n)
    m = np.full(n, np.prod(box) / n)
    return Particles(x=x, v=v, m=m, e=e, spacing=np.full(n, spacing), dim=dim,
                     box_lo=np.zeros(dim), box_hi=box, periodic=(periodic,) * dim,
                     walls=False, energy=True, rho0=None, ids=np.arange(n))


def _cfg(dim: int, scheme: str) -> dict:
    base = CONFIGS / ("sod.yaml" if dim == 1 else "settling.yaml")
    cfg = config.load(base, [f"neighbours.{scheme}={NGB[dim][scheme]}"])
    return cfg


@pytest.mark.parametrize("scheme", list(SCHEMES))
@pytest.mark.parametrize("dim,n_side", [(1, 64), (2, 16)])
def test_momentum_conserved_to_round_off(scheme, dim, n_side):
    cfg = _cfg(dim, scheme)
    sim = Simulation(cfg, SCHEMES[scheme], _lattice(dim, n_side, seed=3, periodic=True))
    F = sim.m[:, None] * sim.a
    total = np.abs(F.sum(axis=0))
    scale = np.abs(F).sum(axis=0)
    assert np.all(total <= 1e-13 * scale), (total, scale)


@pytest.mark.parametrize("scheme", list(SCHEMES))
def test_pair_force_bitwise_antisymmetric(scheme):
    """Two particles alone: the force of i on j is exactly minus that of j on i."""
    cfg = _cfg(1, scheme)
    cfg["stability"]["h_bound_fraction"] = 1.0  # an isolated pair sits at its H bound
    x = np.array([[0.40], [0.46]])
    p = Particles(x=x, v=np.array([[0.3], [-0.2]]), m=np.array([0.01, 0.01]),
                  e=np.array([1.0, 1.5]), spacing=np.array([0.03, 0.03]), dim=1,
                  box_lo=np.array([0.0]), box_hi=np.array([1.0]), periodic=(False,),
                  walls=False, energy=True, ids=np.arange(2))
    sim = Simulation(cfg, SCHEMES[scheme], p)
    F = sim.m[:, None] * sim.a
    assert F[0, 0] == -F[1, 0]


@pytest.mark.parametrize("scheme,integrator", [(s, i) for s in SCHEMES for i in INTEGRATORS
                                                if s != "psph" or i == "kdk"])
def test_momentum_conserved_over_steps(scheme, integrator):
    """Over ten steps of each integrator (P-SPH runs the leapfrog only)."""
    cfg = _cfg(2, scheme)
    cfg["time"]["integrator"] = integrator
    sim = Simulation(cfg, SCHEMES[scheme], _lattice(2, 12, seed=5, periodic=True))
    p0 = sim.momentum()
    scale = float(np.sum(sim.m * np.linalg.norm(sim.v, axis=1)))
    for _ in range(10):
        sim.step(1.0)
    assert np.all(np.abs(sim.momentum() - p0) <= 1e-12 * scale)


# The paper's two tubes (gamma = 1.46, 720 particles; Sod to t = 0.15, the
# blast wave to 0.0075), scored by the case's own analysis (the report's
# metrics, in its window). L1(rho) bounds sit about 15 % above what the suite
# measured (2026-12-25, source 55feb3290e), and the shock's fitted width
# w_sw_rho, which follows the dissipation (MPM's Sod: 0.0157 at alpha = 0.5,
# 0.0203 at 1, 0.0310 at 2), within 10 % of it: with 25-65 % headroom, as
# before, a factor two in the artificial viscosity passed. Energy: KDK's
# error, measured 1-2e-6 for MPM and GSPH and 2-6e-5 for P-SPH (its stiff
# pair potential), bounded at about 5x; the bound was 2e-3, which a 2 %
# error in MPM's pressure work (drift 9.6e-4) passed.
TUBES = {  # (case, scheme): (L1(rho) measured, w_sw_rho measured)
    ("sod", "mpm"): (2.495e-3, 0.02027),
    ("sod", "gsph"): (2.431e-3, 0.02221),
    ("sod", "psph"): (9.508e-3, 0.02820),
    ("blast", "mpm"): (4.725e-2, 0.002464),
    ("blast", "gsph"): (6.714e-2, 0.004489),
    ("blast", "psph"): (1.141e-1, 0.004569),
}
ENERGY_TOL = {"mpm": 1e-5, "gsph": 1e-5, "psph": 2.5e-4}


def run_tube(case: str, scheme: str, over=()):
    """A tube run to t_end and the case's metrics on its final state."""
    cfg = config.load(CONFIGS / f"{case}.yaml", list(over))
    sim = Simulation(cfg, SCHEMES[scheme], riemann.setup(cfg, scheme))
    sim.run(cfg["t_end"], [0.0, cfg["t_end"]], lambda s: None)
    assert sim.t == cfg["t_end"]
    final = {"x": sim.x, "rho": sim.rho, "v": sim.v, "P": sim.P, "e": sim.e, "H": sim.H,
             "m": sim.m}
    return cfg, sim, riemann.analyse(final, None, cfg, {})


@pytest.mark.parametrize("case,scheme", list(TUBES))
def test_tube_against_exact(case, scheme):
    cfg, sim, m = run_tube(case, scheme)
    l1, width = TUBES[case, scheme]
    # the metric is the mean |rho - exact| over the window's particles
    x = sim.x[:, 0]
    lo, hi = riemann.window(cfg)
    w = (x > lo) & (x < hi)
    exact = dict(zip(("rho", "u", "p", "e"),
                     riemann.exact(cfg).sample(x, cfg["t_end"], cfg["x0"]), strict=True))
    got = {"rho": sim.rho, "u": sim.v[:, 0], "p": sim.P, "e": sim.e}
    for f in got:  # each table's L1 is the mean |f - exact| over the window's particles
        assert m[f"l1_{f}"] == pytest.approx(float(np.mean(np.abs(got[f][w] - exact[f][w]))),
                                             rel=1e-12), f
    assert m["l1_rho"] < 1.15 * l1, m["l1_rho"]
    assert m["w_sw_rho"] == pytest.approx(width, rel=0.10), m["w_sw_rho"]
    E = sim.energies()["E_tot"]
    assert abs(E - sim.E0) / abs(sim.E0) < ENERGY_TOL[scheme], abs(E - sim.E0) / abs(sim.E0)


@pytest.mark.parametrize("scheme", list(SCHEMES))
@pytest.mark.parametrize("dim,n_side", [(1, 64), (2, 16)])
def test_power_balance_to_round_off(scheme, dim, n_side):
    """sum_i m_i (v_i . a_i + de_i/dt) = 0: the pair forces' work goes into
    internal energy and nowhere else (dissipation included), so the total
    energy changes only by the integrator's error. Measured <= 8e-17 of
    the terms' scale; a 2 % error in MPM's pressure work gives 2-4e-4."""
    sim = Simulation(_cfg(dim, scheme), SCHEMES[scheme], _lattice(dim, n_side, seed=3,
                                                                  periodic=True))
    kin = sim.m * np.sum(sim.v * sim.a, axis=1)
    heat = sim.m * sim.dedt
    scale = np.abs(kin).sum() + np.abs(heat).sum()
    assert scale > 0
    assert abs(np.sum(kin + heat)) <= 1e-13 * scale, np.sum(kin + heat) / scale


@pytest.mark.parametrize("scheme", list(SCHEMES))
def test_kept_neighbour_list_is_bit_identical(scheme):
    """A Verlet-skin list kept across steps gives exactly a per-step rebuild's state."""
    out = {}
    for skin in (0.0, 0.3):
        cfg = config.load(CONFIGS / "sod.yaml", ["particles.n=240", "t_end=0.04",
                                                 f"run.neighbour_skin={skin}"])
        sim = Simulation(cfg, SCHEMES[scheme], riemann.setup(cfg, scheme))
        while sim.t < cfg["t_end"] * (1 - 1e-14):
            sim.step(cfg["t_end"])
        out[skin] = (sim, (sim.x, sim.v, sim.e, sim.H, sim.a, sim.dedt))
    kept, fresh = out[0.3][0], out[0.0][0]
    assert fresh.list_reuses == 0 and kept.list_reuses > kept.list_builds > 1
    assert kept.step_count == fresh.step_count
    for a, b in zip(out[0.3][1], out[0.0][1], strict=True):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("case,over", [
    ("sod.yaml", ["particles.n=240", "t_end=0.04"]),
    ("gresho.yaml", ["particles.n=256", "t_end=0.03"]),
])
def test_short_list_cover_is_bit_identical(monkeypatch, case, over):
    """A list reaching only solver.LIST_COVER H: every step whose density
    iterates pass it is solved again on a list at the full search radius, so
    a run with the smallest cover (nearly every step repeated) equals one
    whose list always reaches SEARCH_SLACK H, bit for bit."""
    from psph_bench import solver
    from psph_bench.cases import CASES

    out = {}
    for cover in (1.0 + 1e-9, solver.SEARCH_SLACK):
        monkeypatch.setattr(solver, "LIST_COVER", cover)
        cfg = config.load(CONFIGS / case, [*over, "schemes=[gsph]"])
        sim = Simulation(cfg, SCHEMES["gsph"], CASES[cfg["case"]].setup(cfg, "gsph"))
        while sim.t < cfg["t_end"] * (1 - 1e-14):
            sim.step(cfg["t_end"])
        out[cover] = (sim, (sim.x, sim.v, sim.e, sim.H, sim.rho, sim.a, sim.dedt))
    short, full = out[1.0 + 1e-9][0], out[solver.SEARCH_SLACK][0]
    assert short.list_short > 0 and full.list_short == 0
    assert short.step_count == full.step_count and short.newton_iters == full.newton_iters
    for a, b in zip(out[1.0 + 1e-9][1], out[solver.SEARCH_SLACK][1], strict=True):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("scheme", list(SCHEMES))
def test_fused_signal_speed_equals_reference(scheme):
    """Each force loop's vsig is solver.signal_speed over the same pairs, bit for bit."""
    from psph_bench.solver import signal_speed

    cfg = config.load(CONFIGS / "sod.yaml", ["particles.n=240"])
    sim = Simulation(cfg, SCHEMES[scheme], riemann.setup(cfg, scheme))
    for _ in range(30):  # moving, compressed gas
        sim.step(cfg["t_end"])
    ref = np.empty(sim.n)
    nl = sim.nl
    signal_speed(sim.ve, sim.ce, nl.start, nl.nbr, nl.dx, nl.r, sim.He, sim.n, sim.kappa,
                 float(cfg["mpm"]["beta"]), ref)
    assert np.array_equal(sim.vsig, ref)
    assert np.any(ref > 2.0 * sim.c)  # approaching pairs raise it above c_i + c_j's floor


def test_three_vector_path_is_identical_on_a_tube():
    """scene_cost's all-dimensions path: 1D tube carried in 3-vectors gives the same numbers."""
    from psph_bench import neighbours
    from psph_bench.schemes import mpm
    from psph_bench.solver import SEARCH_SLACK

    cfg = config.load(CONFIGS / "sod.yaml", ["particles.n=240"])
    sim = Simulation(cfg, SCHEMES["mpm"], riemann.setup(cfg, "mpm"))
    for _ in range(20):
        sim.step(cfg["t_end"])
    H = sim.He * SEARCH_SLACK
    pad = np.zeros((sim.xe.shape[0], 2))
    res = []
    for x, v, lo, hi in ((sim.xe, sim.ve, sim.box_lo, sim.box_hi),
                         (np.hstack([sim.xe, pad]), np.hstack([sim.ve, pad]),
                          np.array([sim.box_lo[0], -1.0, -1.0]),
                          np.array([sim.box_hi[0], 1.0, 1.0]))):
        nl = neighbours.build(x, H, 1.0, lo, hi, (False,) * x.shape[1], n_query=sim.n)
        a = np.zeros((sim.n, x.shape[1]))
        de = np.zeros(sim.n)
        p = sim.params
        mpm._forces(x, v, sim.me, sim.ee, sim.He, sim.rhoe, sim.omegae, sim.Pe, sim.ce,
                    nl.start, nl.nbr, nl.dx, nl.r, sim.n, sim.dim, sim.kid, p.alpha, p.beta,
                    p.alpha_u, sim.energy, a, de)
        res.append((nl, a, de))
    (n1, a1, d1), (n3, a3, d3) = res
    assert np.array_equal(n1.nbr, n3.nbr) and np.array_equal(n1.r, n3.r)
    assert np.array_equal(a1[:, 0], a3[:, 0]) and np.array_equal(d1, d3)
    assert not np.any(a3[:, 1:])


@pytest.mark.parametrize("scheme", list(SCHEMES))
def test_kept_periodic_list_is_bit_identical(scheme):
    """In a periodic box, with particles crossing its faces, a kept list gives
    exactly a per-step rebuild's state."""
    out = {}
    for skin in (0.0, 0.5):
        cfg = config.load(CONFIGS / "settling.yaml",
                          [f"neighbours.{scheme}={NGB[2][scheme]}", f"run.neighbour_skin={skin}"])
        p = _lattice(2, 16, seed=7, periodic=True)  # reach (1 + skin) sqrt(2) H < L/2
        # Translate the lattice so one particle sits just inside the upper x
        # face, and drift everything towards it: particles wrap from step 1.
        p.x[:, 0] += p.box_hi[0] - p.x[:, 0].max() - 1e-7
        p.v[:, 0] += 0.5
        sim = Simulation(cfg, SCHEMES[scheme], p)
        for _ in range(25):
            sim.step(1.0)
        out[skin] = (sim, (sim.x, sim.v, sim.e, sim.H, sim.a, sim.dedt))
    kept, fresh = out[0.5][0], out[0.0][0]
    assert fresh.list_reuses == 0 and kept.list_reuses > kept.list_builds >= 1
    assert np.any(kept.wraps != 0)  # particles crossed faces while a list was kept
    for a, b in zip(out[0.5][1], out[0.0][1], strict=True):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("dim,n_side,periodic", [(1, 64, False), (2, 16, True), (2, 16, False)])
def test_neighbour_count_from_the_density_solve(dim, n_side, periodic):
    """Simulation.neighbour_count (counted inside the density solve's last
    sum) is neighbours.count_inside of the run's list and H, after steps too."""
    from psph_bench import neighbours

    cfg = _cfg(dim, "mpm")
    sim = Simulation(cfg, SCHEMES["mpm"], _lattice(dim, n_side, seed=5, periodic=periodic))
    for _ in range(3):
        assert sim.neighbour_count() == neighbours.count_inside(sim.nl, sim.He, sim.n)
        sim.step(1.0)


@pytest.mark.parametrize("dim,n_side", [(1, 64), (2, 16)])
def test_grad_h_omega_is_the_density_sums_derivative(dim, n_side):
    """Omega_i = 1 + H_i / (d rho_i) d rho_i / dH_i (Price 2012's grad-h term,
    in the support radius): the solve's Omega against a central difference of
    the density sum itself, at the solved H, positions fixed. The forces of
    MPM and the energy equation use it; halving its correction passed every
    scheme test and was caught only by an energy-drift bound."""
    from psph_bench import neighbours
    from psph_bench.density import _sums

    cfg = _cfg(dim, "mpm")
    sim = Simulation(cfg, SCHEMES["mpm"], _lattice(dim, n_side, seed=3, periodic=True))
    n = sim.n
    nl = neighbours.build(sim.x, sim.H * 1.1, 1.0, np.zeros(dim), sim.box_hi, [True] * dim)
    for i in range(0, n, max(1, n // 40)):
        H = float(sim.H[i])
        rho, _, _ = _sums(i, H, sim.m, nl.start, nl.nbr, nl.r, dim, sim.kid)
        assert rho == pytest.approx(sim.rho[i], rel=1e-12)
        dH = 1e-5 * H
        rp = _sums(i, H + dH, sim.m, nl.start, nl.nbr, nl.r, dim, sim.kid)[0]
        rm = _sums(i, H - dH, sim.m, nl.start, nl.nbr, nl.r, dim, sim.kid)[0]
        omega = 1.0 + H / (dim * rho) * (rp - rm) / (2 * dH)
        assert sim.omega[i] == pytest.approx(omega, rel=1e-7, abs=1e-8), i
        # a correction the check resolves (10^-4 on this near-lattice), not 1 by default
        assert abs(sim.omega[i] - 1.0) > 1e-5
