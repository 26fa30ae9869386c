"""MPM's optional Morris-Monaghan viscosity switch (``mpm.switch``).

alpha_i decays to alpha_min at rest with the e-folding time tau = h/(C c),
rises at a shock, keeps the pair force symmetric (momentum to round-off,
energy to the integrator's error), and the default ``none`` leaves the
fixed-alpha force loop's numbers exactly as they were.
"""

from __future__ import annotations

import numpy as np
import pytest

from psph_bench import config, io
from psph_bench.cases import shock_tube as riemann
from psph_bench.config import ConfigError
from psph_bench.errors import Infeasible
from psph_bench.runner import run_one
from psph_bench.schemes import SCHEMES, mpm
from psph_bench.solver import Particles, Simulation
from tests.conftest import CONFIGS
from tests.test_schemes import NGB, _lattice

MM = "mpm.switch=morris_monaghan"


def _cfg(dim: int, *sets: str) -> dict:
    base = CONFIGS / ("sod.yaml" if dim == 1 else "settling.yaml")
    return config.load(base, [f"neighbours.mpm={NGB[dim]['mpm']}", *sets])


def _sod_cfg(*sets: str) -> dict:
    return config.load(CONFIGS / "sod.yaml", ["gamma=1.4", "t_end=0.15", *sets])


def _uniform_at_rest(n: int) -> Particles:
    x = ((np.arange(n) + 0.5) / n)[:, None]
    return Particles(x=x, v=np.zeros((n, 1)), m=np.full(n, 1.0 / n), e=np.ones(n),
                     spacing=np.full(n, 1.0 / n), dim=1, box_lo=np.zeros(1),
                     box_hi=np.ones(1), periodic=(True,), walls=False, energy=True,
                     ids=np.arange(n))


# --- decay at rest ------------------------------------------------------------------
def test_alpha_decays_at_rest_with_tau():
    cfg = _cfg(1, MM, "gamma=1.4", "mpm.alpha_min=0.1", "mpm.switch_decay=0.1")
    sim = Simulation(cfg, SCHEMES["mpm"], _uniform_at_rest(64))
    p = sim.params
    assert np.all(p.alpha_i == 1.0)  # starts at alpha_max
    tau = 0.5 * sim.H / (0.1 * sim.c)  # h = H/2, C = 0.1
    assert np.ptp(tau) < 1e-12 * tau.max()
    seen = []
    sim.run(2.0 * float(tau[0]), [], lambda s: None,
            on_step=lambda s: seen.append((s.t, s.params.alpha_i.copy())))
    assert len(seen) > 50
    assert np.max(np.abs(p.div)) < 1e-10  # at rest: no source
    for t, al in seen:
        expect = 0.1 + 0.9 * np.exp(-t / tau)
        assert np.max(np.abs(al - expect)) < 1e-9, (t, al[0], expect[0])
    assert seen[-1][1][0] == pytest.approx(0.1 + 0.9 * np.exp(-2.0), rel=1e-9)


def test_exact_update_is_unconditionally_stable():
    al = np.array([1.0, 0.1, 0.5, 0.3])
    D = np.array([0.0, 50.0, 3.0, 0.0])
    inv_tau = np.array([10.0, 10.0, 10.0, 0.0])  # the last: no decay, no source
    big = mpm.advance_alpha(al, D, inv_tau, 0.1, 1.0, 1e6)
    eq = (0.1 * inv_tau[:3] + D[:3]) / (inv_tau[:3] + D[:3])
    np.testing.assert_allclose(big[:3], eq, rtol=1e-14)
    assert big[3] == 0.3
    # Frozen coefficients: two half steps are one full step.
    one = mpm.advance_alpha(al, D, inv_tau, 0.1, 1.0, 0.07)
    two = mpm.advance_alpha(mpm.advance_alpha(al, D, inv_tau, 0.1, 1.0, 0.035),
                            D, inv_tau, 0.1, 1.0, 0.035)
    np.testing.assert_allclose(one, two, rtol=1e-13)
    assert np.all((one >= 0.1) & (one <= 1.0))


# --- Sod ----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def sod_switch():
    cfg = _sod_cfg(MM)
    sim = Simulation(cfg, SCHEMES["mpm"], riemann.setup(cfg, "mpm"))
    sim.run(cfg["t_end"], [0.0, cfg["t_end"]], lambda s: None)
    return cfg, sim


def test_sod_alpha_high_at_shock_low_elsewhere(sod_switch):
    cfg, sim = sod_switch
    t = cfg["t_end"]
    x, al = sim.x[:, 0], sim.params.alpha_i
    shock = riemann.exact(cfg).waves[2]
    assert shock.kind == "shock"
    x_sh = cfg["x0"] + shock.speed_head * t  # 0.263
    Hs = float(np.median(sim.H[np.abs(x - x_sh) < 0.03]))
    near = np.abs(x - x_sh) < 3 * Hs
    assert al[near].max() > 0.5, al[near].max()  # measured 0.555
    # ... and the largest alpha anywhere sits there (the maximum compression).
    assert abs(x[np.argmax(al)] - x_sh) < 3 * Hs
    # Undisturbed left state (expanded or at rest all along): alpha_min.
    left = x < -0.3
    assert np.all(np.abs(al[left] - 0.1) < 1e-3), al[left].max()
    # Undisturbed right state: never compressed, so alpha follows the free
    # decay alpha_min + (alpha_max - alpha_min) exp(-t/tau) (tau ~ 0.09 there:
    # 0.15 is 1.7 tau, alpha ~ 0.27; the dense left state has tau ~ 0.01).
    right = x > 0.35
    tau = 0.5 * sim.H[right] / (0.1 * sim.c[right])
    np.testing.assert_allclose(al[right], 0.1 + 0.9 * np.exp(-t / tau), rtol=1e-3)
    assert al[near].max() > 1.8 * al[right].max()
    assert 0.1 <= al.min() and al.max() <= 1.0


def test_sod_energy_and_accuracy_with_switch(sod_switch):
    cfg, sim = sod_switch
    assert sim.t == cfg["t_end"]
    E = sim.energies()["E_tot"]
    assert abs(E - sim.E0) / sim.E0 < 1e-5  # KDK error, measured 1.3-1.7e-6
    x = sim.x[:, 0]
    rho = riemann.exact(cfg).sample(x, cfg["t_end"], cfg["x0"])[0]
    w = (x > -0.4) & (x < 0.4)
    assert float(np.mean(np.abs(sim.rho[w] - rho[w]))) < 3.5e-3


# --- symmetry and momentum ------------------------------------------------------------------------
def _random_alpha(sim, seed: int) -> None:
    rng = np.random.default_rng(seed)
    sim.params.alpha_i[:] = rng.uniform(0.1, 1.0, sim.n)
    sim.evaluate_forces()


@pytest.mark.parametrize("dim,n_side", [(1, 64), (2, 16)])
def test_momentum_round_off_with_switch(dim, n_side):
    sim = Simulation(_cfg(dim, MM), SCHEMES["mpm"], _lattice(dim, n_side, seed=3, periodic=True))
    _random_alpha(sim, 7)
    F = sim.m[:, None] * sim.a
    total = np.abs(F.sum(axis=0))
    scale = np.abs(F).sum(axis=0)
    assert np.all(total <= 1e-13 * scale), (total, scale)


def test_momentum_over_steps_with_switch():
    sim = Simulation(_cfg(2, MM), SCHEMES["mpm"], _lattice(2, 12, seed=5, periodic=True))
    p0 = sim.momentum()
    scale = float(np.sum(sim.m * np.linalg.norm(sim.v, axis=1)))
    for _ in range(10):
        sim.step(1.0)
    al = sim.params.alpha_i
    assert al.min() < al.max() < 1.0  # alpha really varies between particles
    assert np.all(np.abs(sim.momentum() - p0) <= 1e-12 * scale)


def test_pair_force_bitwise_antisymmetric_with_switch():
    cfg = _cfg(1, MM)
    cfg["stability"]["h_bound_fraction"] = 1.0  # an isolated pair sits at its H bound
    p = Particles(x=np.array([[0.40], [0.46]]), v=np.array([[0.3], [-0.2]]),
                  m=np.array([0.01, 0.01]), e=np.array([1.0, 1.5]),
                  spacing=np.array([0.03, 0.03]), dim=1, box_lo=np.array([0.0]),
                  box_hi=np.array([1.0]), periodic=(False,), walls=False, energy=True,
                  ids=np.arange(2))
    sim = Simulation(cfg, SCHEMES["mpm"], p)
    sim.params.alpha_i[:] = [0.2, 0.9]
    sim.evaluate_forces()
    F = sim.m[:, None] * sim.a
    assert F[0, 0] != 0.0 and F[0, 0] == -F[1, 0]


# --- the default path ---------------------------------------------------------------------------
def test_switch_off_is_the_fixed_alpha_path():
    cfg_default = _sod_cfg()
    assert cfg_default["mpm"]["switch"] == "none"
    cfg_none = _sod_cfg("mpm.switch=none")
    sims = [Simulation(c, SCHEMES["mpm"], riemann.setup(c, "mpm"))
            for c in (cfg_default, cfg_none)]
    for s in sims:
        for _ in range(20):
            s.step(1.0)
    a, b = sims
    assert np.array_equal(a.a, b.a) and np.array_equal(a.dedt, b.dedt)
    assert a.params.div.size == 0 and a.params.alpha_i.size == 0  # divergence not evaluated
    assert mpm.diagnostics(a, a.params) == {}
    assert "ViscosityParameters" not in mpm.snapshot_fields(a, a.params)
    # The scene_cost entry point (old signature) gives the same numbers.
    acc, de = np.zeros_like(a.a), np.zeros_like(a.dedt)
    p = a.params
    mpm._forces(a.xe, a.ve, a.me, a.ee, a.He, a.rhoe, a.omegae, a.Pe, a.ce, a.nl.start,
                a.nl.nbr, a.nl.dx, a.nl.r, a.n, a.dim, a.kid, p.alpha, p.beta, p.alpha_u,
                a.energy, acc, de)
    assert np.array_equal(acc, a.a) and np.array_equal(de, a.dedt)


def test_switch_at_uniform_alpha_equals_fixed_alpha():
    """(alpha + alpha)/2 == alpha exactly: with every alpha_i = alpha_max (as
    at the start) the switched loop gives the fixed-alpha forces bit for bit."""
    off = _sod_cfg()
    sim = Simulation(off, SCHEMES["mpm"], riemann.setup(off, "mpm"))
    for _ in range(20):  # a state with a shock
        sim.step(1.0)
    on = mpm.setup(_sod_cfg(MM), sim)
    assert np.all(on.alpha_i == off["mpm"]["alpha"])
    acc, de = np.zeros_like(sim.a), np.zeros_like(sim.dedt)
    mpm.forces(sim, sim.nl, on, acc, de, np.empty(sim.n))
    assert np.array_equal(acc, sim.a) and np.array_equal(de, sim.dedt)
    assert on.compress.max() > 10.0  # the divergence is evaluated: compression at the jump


@pytest.mark.parametrize("switch", ["morris_monaghan", "cullen_dehnen"])
def test_switch_start_min_starts_alpha_at_the_floor_and_stays_there_at_rest(switch):
    # A smooth start has no jump to ring: switch_start: min begins at alpha_min,
    # and at rest (no compression) alpha_i then stays there.
    cfg = _cfg(1, f"mpm.switch={switch}", "gamma=1.4", "mpm.alpha_min=0.1",
               "mpm.switch_start=min")
    sim = Simulation(cfg, SCHEMES["mpm"], _uniform_at_rest(64))
    assert np.all(sim.params.alpha_i == 0.1)
    sim.run(0.05, [], lambda s: None)
    np.testing.assert_allclose(sim.params.alpha_i, 0.1, rtol=0, atol=1e-12)
    default = Simulation(_cfg(1, f"mpm.switch={switch}", "gamma=1.4"), SCHEMES["mpm"],
                         _uniform_at_rest(64))
    assert np.all(default.params.alpha_i == 1.0)  # the default: alpha_max
    with pytest.raises(ConfigError) as err:
        config.load(CONFIGS / "sod.yaml", ["mpm.switch_start=half"])
    assert err.value.key == "mpm.switch_start"


@pytest.mark.parametrize("switch", ["morris_monaghan", "cullen_dehnen"])
def test_switch_start_zero_rises_to_the_floor_with_tau_at_rest(switch):
    # PySPH's start: alpha_i = 0, below the floor, then d alpha/dt = -(alpha -
    # alpha_min)/tau lifts it to the floor, alpha_min (1 - e^{-t/tau}) at rest.
    # The round-off clip must not snap it up to the floor in one step.
    cfg = _cfg(1, f"mpm.switch={switch}", "gamma=1.4", "mpm.alpha_min=0.1",
               "mpm.switch_decay=0.1", "mpm.switch_start=zero")
    sim = Simulation(cfg, SCHEMES["mpm"], _uniform_at_rest(64))
    assert np.all(sim.params.alpha_i == 0.0)
    # Cullen-Dehnen's tau uses h = H (its support radius), Morris-Monaghan's H/2.
    tau = (1.0 if switch == "cullen_dehnen" else 0.5) * sim.H / (0.1 * sim.c)
    seen = []
    sim.run(2.0 * float(tau[0]), [], lambda s: None,
            on_step=lambda s: seen.append((s.t, s.params.alpha_i.copy())))
    assert len(seen) > 20
    for t, al in seen:
        np.testing.assert_allclose(al, 0.1 * (1.0 - np.exp(-t / tau)), rtol=1e-9, atol=1e-12)
    assert seen[0][1].max() < 0.05 and seen[-1][1].min() > 0.08


def test_clip_is_the_plain_clip_at_or_above_the_floor():
    # Every start but zero keeps alpha_i within [alpha_min, alpha_max]: there the
    # update's clip is np.clip(out, alpha_min, alpha_max), so their runs are
    # unchanged bit for bit; below the floor it never lowers alpha_i.
    out = np.array([0.05, 0.3, 1.2, 0.099999999999])
    before = np.array([0.1, 0.3, 1.0, 0.1])
    assert np.array_equal(mpm._clip(out, before, 0.1, 1.0), np.clip(out, 0.1, 1.0))
    rising = mpm.advance_alpha(np.array([0.0, 0.02]), np.zeros(2), np.full(2, 10.0),
                               0.1, 1.0, 1e-3)
    assert np.all((rising > np.array([0.0, 0.02])) & (rising < 0.1))


# --- configuration and output -------------------------------------------------------------------
def test_bad_switch_value_is_refused():
    with pytest.raises(ConfigError) as err:
        config.load(CONFIGS / "sod.yaml", ["mpm.switch=balsara"])
    assert err.value.key == "mpm.switch"
    assert "must be one of none, morris_monaghan" in str(err.value)


def test_bad_switch_bounds_are_infeasible():
    cfg = _sod_cfg(MM, "mpm.alpha_min=1.5")
    with pytest.raises(Infeasible, match="alpha_min"):
        Simulation(cfg, SCHEMES["mpm"], riemann.setup(cfg, "mpm"))
    # A decay time scale of 0 is an impossible value: refused as bad input
    # (exit 2) by the range schema before anything runs (issue 13, item 4).
    with pytest.raises(ConfigError, match="switch_decay") as err:
        _sod_cfg(MM, "mpm.switch_decay=0")
    assert err.value.source == "--set"


def test_snapshot_and_diagnostics_carry_alpha(tmp_path):
    cfg = config.load(CONFIGS / "sod.yaml", ["particles.n=120", "t_end=0.03", MM])
    s = run_one(cfg, "mpm", tmp_path)
    assert s["status"] == "stable", s["status_reason"]
    d = s["diagnostics"]
    assert 0.1 <= d["alpha_i_min"] <= d["alpha_i_mean"] <= d["alpha_i_max"] <= 1.0
    snap = io.read_snapshot(tmp_path / "runs" / "sod" / "mpm" / s["hash"] / s["snapshots"][-1])
    al = snap["extra"]["ViscosityParameters"]
    assert al.shape == (120,)
    assert al.min() == pytest.approx(d["alpha_i_min"]) and al.max() == pytest.approx(
        d["alpha_i_max"])
