"""The Taylor--Green scene (issue #15): exact field, physical viscosity, metrics, case, runs.

The viscosity term is tested on its own (no scheme, no time loop except
where said): pair forces equal and opposite, kinetic energy lost equal to
the heat gained, and the decay rate of a shear wave against nu k^2. The
smoke runs go through the CLI with a few particles and steps.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from psph_bench import config, neighbours, viscosity
from psph_bench.analysis import scenes
from psph_bench.cases import CASES
from psph_bench.cases import taylor_green as tg_case
from psph_bench.config import ConfigError
from psph_bench.density import eta_for_neighbours
from psph_bench.errors import Infeasible
from psph_bench.exact import taylor_green
from psph_bench.kernels import KERNEL_IDS
from psph_bench.lattice import square_lattice
from psph_bench.runner import run_one
from psph_bench.schemes import SCHEMES
from psph_bench.solver import Simulation
from tests.conftest import CONFIGS

RE, NU = 100.0, 0.01


def _cfg(*sets: str) -> dict:
    return config.load(CONFIGS / "taylor_green.yaml", list(sets))


# --------------------------------------------------------------- exact field


def test_exact_field_is_the_decaying_mode_on_a_lattice():
    x = square_lattice(20, 20)
    b = taylor_green.decay_rate(RE)
    assert b == pytest.approx(-8 * math.pi**2 / RE, rel=1e-15)
    v0 = taylor_green.velocity(x, 0.0, Re=RE)
    for t in (0.0, 0.5, 2.0):
        v = taylor_green.velocity(x, t, Re=RE)
        np.testing.assert_allclose(v, math.exp(b * t) * v0, rtol=1e-14, atol=1e-16)
        # the lattice sum is the box integral (the mode's harmonics alias to 0)
        ek = 0.5 * np.mean(np.sum(v * v, axis=1))
        assert ek == pytest.approx(taylor_green.kinetic_energy(t, Re=RE), rel=1e-12)
    # the pressure's gradient balances the nonlinear term at t = 0: grad p = -rho (v.grad) v
    xi = np.array([[0.13, 0.71], [0.42, 0.05], [0.9, 0.33]])
    h = 1e-6
    for k in range(2):
        e = np.zeros(2)
        e[k] = h
        dp = (taylor_green.pressure(xi + e, 0.0, Re=RE)
              - taylor_green.pressure(xi - e, 0.0, Re=RE)) / (2 * h)
        vi = taylor_green.velocity(xi, 0.0, Re=RE)
        adv = np.zeros(len(xi))
        for a in range(2):
            ea = np.zeros(2)
            ea[a] = h
            dv = (taylor_green.velocity(xi + ea, 0.0, Re=RE)[:, k]
                  - taylor_green.velocity(xi - ea, 0.0, Re=RE)[:, k]) / (2 * h)
            adv += vi[:, a] * dv
        np.testing.assert_allclose(dp, -adv, rtol=1e-6, atol=1e-8)


# ----------------------------------------------------------- viscosity term


def _lattice(n: int, n_ngb: float, jitter: float = 0.0, seed: int = 0):
    """A periodic n x n lattice (optionally jittered, with varied H and rho) and its list."""
    rng = np.random.default_rng(seed)
    x = square_lattice(n, n) + jitter / n * rng.uniform(-1, 1, (n * n, 2))
    x = np.mod(x, 1.0)
    N = n * n
    H = np.full(N, eta_for_neighbours(n_ngb, 2) / n) * (1.0 + 0.3 * jitter * rng.uniform(-1, 1, N))
    rho = 1.0 + 0.1 * jitter * rng.uniform(-1, 1, N)
    nl = neighbours.build(x, H, 1.0, np.zeros(2), np.ones(2), (True, True))
    return x, np.full(N, 1.0 / N), H, rho, nl


def _term(x, m, H, rho, nl, v, nu=NU, energy=True):
    N = x.shape[0]
    a = np.zeros((N, 2))
    dedt = np.zeros(N)
    viscosity.pair_loop(v, m, H, rho, nl.start, nl.nbr, nl.dx, nl.r, N, 2,
                        KERNEL_IDS["wendland_c4"], nu, energy, a, dedt)
    return a, dedt


def test_viscosity_conserves_momentum_and_turns_kinetic_energy_into_heat():
    x, m, H, rho, nl = _lattice(12, 30, jitter=0.4)
    rng = np.random.default_rng(3)
    v = rng.normal(size=x.shape)
    a, dedt = _term(x, m, H, rho, nl, v)
    # equal and opposite pair forces: total momentum change is round-off
    scale = np.sum(m[:, None] * np.abs(a))
    assert np.all(np.abs(np.sum(m[:, None] * a, axis=0)) < 1e-14 * scale)
    # kinetic energy lost = heat gained, and it is lost
    dke = float(np.sum(m[:, None] * v * a))
    heat = float(np.sum(m * dedt))
    assert dke < 0.0 and np.all(dedt >= 0.0)
    assert heat == pytest.approx(-dke, rel=1e-12)
    # energy off: the heat is not written
    _, d0 = _term(x, m, H, rho, nl, v, energy=False)
    assert np.all(d0 == 0.0)
    # a uniform motion feels nothing (Galilean invariance)
    a_u, d_u = _term(x, m, H, rho, nl, np.tile([0.3, -1.2], (len(x), 1)))
    assert np.all(a_u == 0.0) and np.all(d_u == 0.0)


@pytest.mark.parametrize("n,n_ngb,tol", [(32, 20, 0.05), (48, 40, 0.03)])
def test_shear_wave_decays_at_nu_k_squared(n, n_ngb, tol):
    """v_x = sin(k y): a = -nu k^2 v in the continuum; on a lattice within a few %."""
    x, m, H, rho, nl = _lattice(n, n_ngb)
    k = 2 * math.pi
    v = np.column_stack([np.sin(k * x[:, 1]), np.zeros(len(x))])
    a, _ = _term(x, m, H, np.ones(len(x)), nl, v)
    lam = -np.sum(a[:, 0] * v[:, 0]) / np.sum(v[:, 0] ** 2)
    assert lam == pytest.approx(NU * k * k, rel=tol)
    # the shape is kept: the acceleration is the mode itself, no other component
    np.testing.assert_allclose(a[:, 0], -lam * v[:, 0], atol=1e-10 * lam)
    assert np.max(np.abs(a[:, 1])) < 1e-12 * lam
    # integrated in time on the fixed lattice (RK2), the amplitude decays as e^{-lam t}
    # and lam is within tol of nu k^2; the time-step limit is respected
    t_end, steps = 1.0, 200
    dt = t_end / steps
    assert dt < viscosity.time_step(H, NU)
    w = v.copy()
    for _ in range(steps):
        a1, _ = _term(x, m, H, np.ones(len(x)), nl, w)
        a2, _ = _term(x, m, H, np.ones(len(x)), nl, w + 0.5 * dt * a1)
        w = w + dt * a2
    amp = np.sum(w[:, 0] * v[:, 0]) / np.sum(v[:, 0] ** 2)
    assert amp == pytest.approx(math.exp(-lam * t_end), rel=1e-5)
    assert -math.log(amp) / t_end == pytest.approx(NU * k * k, rel=tol)


def test_viscous_time_step_is_morris():
    H = np.array([0.1, 0.05, 0.2])
    assert viscosity.time_step(H, 0.01) == pytest.approx(0.125 * 0.025**2 / 0.01)


# ------------------------------------------------------------------ metrics


def test_amplitude_is_the_mode_projection():
    x = square_lattice(24, 24)
    m = np.full(len(x), 1 / len(x))
    b = taylor_green.decay_rate(RE)
    v = taylor_green.velocity(x, 1.3, Re=RE)
    assert scenes.taylor_green_amplitude(x, v, m) == pytest.approx(math.exp(1.3 * b), rel=1e-13)
    # noise in another mode (a shear wave) does not enter; E_kin would see it
    noise = np.column_stack([0.2 * np.sin(4 * math.pi * x[:, 1]), np.zeros(len(x))])
    assert scenes.taylor_green_amplitude(x, v + noise, m) == pytest.approx(math.exp(1.3 * b),
                                                                          rel=1e-12)


def test_decay_rate_from_the_amplitude_series():
    b = taylor_green.decay_rate(RE)
    t = np.linspace(0, 2, 51)
    A = np.exp(1.1 * b * t)
    ek = 0.25 * np.exp(2 * b * t)
    x = square_lattice(16, 16)
    v = taylor_green.velocity(x, 2.0, Re=RE)
    m = scenes.taylor_green_metrics(x, v, np.ones(len(x)), 2.0, t, ek, Re=RE,
                                    history_amplitude=A)
    assert m["decay_rate"] == pytest.approx(1.1 * b, rel=1e-12)
    assert m["decay_rate_error"] == pytest.approx(0.1, rel=1e-10)
    assert m["decay_rate_ke_error"] < 1e-12 and m["l1_u"] < 1e-14
    assert scenes.fit_amplitude_rate(t, A, t_min=1.0) == pytest.approx(1.1 * b, rel=1e-12)
    assert math.isnan(scenes.fit_amplitude_rate(t[:1], A[:1]))
    # without an amplitude series, the kinetic-energy fit is the decay rate
    m = scenes.taylor_green_metrics(x, v, np.ones(len(x)), 2.0, t, ek, Re=RE)
    assert m["decay_rate_error"] < 1e-12


def test_decay_fit_stops_where_the_amplitude_is_noise():
    """A vortex lost early: A decays at 30 b until it is 0.5 % of its start,
    then noise around zero. The fit stops at the first sample below 1 %
    (AMPLITUDE_FLOOR), so it reports the collapse, 30 b, and the time of the
    cut, not a slope through the noise's positive samples."""
    b = taylor_green.decay_rate(RE)
    t = np.linspace(0, 2, 401)
    A = np.exp(30 * b * t)
    lost = A < 0.005
    A[lost] = 0.004 * np.sin(37.0 * t[lost])  # noise: both signs, |A| < 0.4 %
    x = square_lattice(16, 16)
    v = taylor_green.velocity(x, 2.0, Re=RE)
    m = scenes.taylor_green_metrics(x, v, np.ones(len(x)), 2.0, t, 0.25 * A**2, Re=RE,
                                    history_amplitude=A)
    t_cut = t[np.argmax(A < 0.01)]
    assert m["decay_rate"] == pytest.approx(30 * b, rel=1e-9)
    assert m["decay_fit_cut_t"] == t_cut and t_cut < 0.2
    assert m["decay_rate_ke"] == pytest.approx(30 * b, rel=1e-9)
    # the whole-run fit of the positive samples (the guard's absence) is far off
    pos = A > 0
    assert abs(np.polyfit(t[pos], np.log(A[pos]), 1)[0] - 30 * b) > 0.5 * abs(30 * b)
    # a vortex that never falls to the floor is fitted to the end, uncut
    A = np.exp(b * t)
    assert math.isnan(scenes.taylor_green_metrics(
        x, v, np.ones(len(x)), 2.0, t, 0.25 * A**2, Re=RE, history_amplitude=A)["decay_fit_cut_t"])


# --------------------------------------------------------------------- case


def test_preset_and_setup_are_the_exact_start():
    """The preset's linear EOS: the exact pressure in the masses, no energy equation."""
    cfg = _cfg()
    assert cfg["case"] == "taylor_green" and CASES["taylor_green"] is tg_case
    assert cfg["viscosity"] == NU and cfg["t_end"] == 2.0 and cfg["lattice"] == "square"
    assert cfg["eos"] == "linear"
    p = tg_case.setup(cfg, "mpm")
    n = p.x.shape[0]
    assert n == 1024 and not p.energy and p.eos.barotropic
    assert p.eos.c0 == 10.0 and p.eos.rho0 == 1.0
    # m_i n = rho0 + p(x_i, 0)/c0^2: the lattice's summed density carries the pressure
    np.testing.assert_allclose(p.m * n - 1.0, taylor_green.pressure(p.x, 0.0, Re=RE) / 100.0,
                               atol=1e-15)
    assert p.m.sum() == pytest.approx(1.0, rel=1e-12)  # the pressure averages to zero
    np.testing.assert_array_equal(p.v, taylor_green.velocity(p.x, 0.0, Re=RE))
    assert p.info["P0"] == 0.0 and p.info["eos"] == "linear"


def test_ideal_gas_setup_carries_the_background_pressure():
    cfg = _cfg("eos=ideal_gas")
    p = tg_case.setup(cfg, "mpm")
    n = p.x.shape[0]
    assert n == 1024 and p.m.sum() == pytest.approx(1.0, rel=1e-14) and np.ptp(p.m) == 0.0
    assert p.viscosity == NU and p.energy and p.rho0 == 1.0 and p.periodic == (True, True)
    assert p.damping_time == 0.0 and not p.walls
    np.testing.assert_array_equal(p.v, taylor_green.velocity(p.x, 0.0, Re=RE))
    gamma = cfg["gamma"]
    P = (gamma - 1.0) * p.e  # rho = rho0 = 1 on the lattice
    P0 = tg_case.background_pressure(gamma)
    np.testing.assert_allclose(P - P0, taylor_green.pressure(p.x, 0.0, Re=RE), atol=1e-12)
    assert math.sqrt(gamma * P0 / 1.0) == pytest.approx(10.0, rel=1e-14)  # c0 = 10 U
    assert np.all(P > 0.9 * P0)
    assert sorted(p.ids) == list(range(n))
    assert tg_case.reynolds(_cfg("viscosity=0.02")) == pytest.approx(50.0)


def test_eos_key_is_checked_and_owned_by_the_scene():
    with pytest.raises(ConfigError, match="eos"):
        _cfg("eos=tait")
    with pytest.raises(ConfigError, match="eos"):
        config.load(CONFIGS / "gresho.yaml", ["eos=linear"])
    # the ideal gas is the key's neutral value: such a run keeps the hash it had before
    ideal = config.for_scheme(_cfg("eos=ideal_gas"), "mpm")
    assert "eos" not in config._hash_payload(ideal)
    assert config._hash_payload(config.for_scheme(_cfg(), "mpm"))["eos"] == "linear"


def test_viscosity_key_is_checked_and_owned_by_the_scene():
    with pytest.raises(ConfigError, match="viscosity"):
        _cfg("viscosity=0")
    with pytest.raises(ConfigError, match="viscosity"):
        _cfg("viscosity=-0.01")
    with pytest.raises(ConfigError, match="viscosity"):
        config.load(CONFIGS / "gresho.yaml", ["viscosity=0.01"])
    assert "viscosity" not in config.for_scheme(config.load(CONFIGS / "gresho.yaml"), "mpm")


def test_no_other_case_declares_a_viscosity():
    for name in ("gresho", "square", "kelvin_helmholtz"):
        p = CASES[name].setup(config.load(CONFIGS / f"{name}.yaml", ["particles.n=64"]), "mpm")
        assert p.viscosity == 0.0, name


def _synthetic_metrics(err, drho):
    return {"decay_rate_error": err, "max_density_error": drho, "decay_rate": -1.0,
            "decay_rate_exact": -0.79, "l1_u": 0.1}


def test_quality_gate():
    cfg = _cfg()
    assert tg_case.quality(_synthetic_metrics(0.1, 0.01), cfg, {})[0]
    ok, why = tg_case.quality(_synthetic_metrics(0.3, 0.01), cfg, {})
    assert not ok and "decay rate" in why
    ok, why = tg_case.quality(_synthetic_metrics(0.1, 0.06), cfg, {})
    assert not ok and "incompressible" in why
    assert not tg_case.quality(_synthetic_metrics(float("nan"), 0.0), cfg, {})[0]


# ------------------------------------------------------ a tiny run per scheme


@pytest.mark.parametrize("scheme", list(SCHEMES))
def test_tiny_run(cli, tmp_path, scheme):
    res = cli("run", CONFIGS / "taylor_green.yaml", "--scheme", scheme, "--results", tmp_path,
              "--json", "--quiet", "--set", "particles.n=144", "--set", "t_end=0.02",
              "--set", "output.snapshots=2", "--set", "output.statistics_every=2")
    assert res.exit_code == 0, res.output
    s = json.loads(res.output.strip().splitlines()[-1])
    assert s["status"] in ("stable", "inaccurate"), s["status_reason"]
    assert s["steps"] > 2 and "viscous" in s["dt_binding"]
    for k in ("decay_rate_error", "l1_u", "max_density_error", "decay_rate_ke_error"):
        assert math.isfinite(s["metrics"][k]), k
    d = tmp_path / "runs" / "taylor_green" / scheme / s["hash"]
    rec = np.genfromtxt(d / "decay.csv", delimiter=",", names=True)
    assert rec["step"][0] == 0 and rec["step"][-1] == s["steps"]
    assert np.all(rec["step"][:-1] % 2 == 0)
    assert rec["amplitude"][0] == pytest.approx(1.0, rel=1e-12)
    assert np.all(rec["amplitude"][1:] < 1.0)  # it decays


def test_the_viscous_loop_at_nu_zero_changes_nothing_in_an_inviscid_scene():
    """scene_cost's row: the cost of the term is measured where it adds exactly zero."""
    from psph_bench import scene_cost

    row = scene_cost._gresho_viscous_term()
    assert row["identical"] and row["all_terms_us"] > 0.0


def test_a_viscosity_no_step_budget_can_reach_t_end_is_infeasible(tmp_path):
    """viscosity = 1e300 stepped by 0 (an overflowed |a|) until the 900 s
    guard. The diffusion limit at H's upper bound is a bound on every step,
    so the run is refused before its first step; one just inside the budget
    still starts."""
    cfg = config.load(CONFIGS / "taylor_green.yaml", ["viscosity=1e300"])
    s = run_one(cfg, "mpm", tmp_path)
    assert s["status"] == "infeasible" and s["steps"] == 0, s["status_reason"]
    assert "time.max_steps = 1000000" in s["status_reason"]
    # the bound at H_hi: C_NU (h_bound H0 / 2)^2 / nu; with max_steps just at
    # or above t_end over it, the run starts (and its guard ends it)
    sim_cfg = config.load(CONFIGS / "taylor_green.yaml", ["particles.n=144", "viscosity=1e4",
                                                          "t_end=0.01"])
    one = config.for_scheme(sim_cfg, "mpm")
    one["_glass"] = {"root": str(tmp_path), "base": config.defaults()}
    sim = Simulation(one, SCHEMES["mpm"], CASES["taylor_green"].setup(one, "mpm"))
    need = 0.01 / viscosity.time_step(sim.H_hi, 1e4)
    for max_steps, refused in ((math.ceil(need), False), (math.floor(need) - 1, True)):
        one["time"]["max_steps"] = max_steps
        try:
            Simulation(one, SCHEMES["mpm"], CASES["taylor_green"].setup(one, "mpm"))
            assert not refused, max_steps
        except Infeasible as out:
            assert refused and "needs at least" in out.reason, max_steps


def test_decay_fit_of_times_that_do_not_spread_is_nan_without_warnings():
    """Times all equal, or so small their squares underflow (a run of
    1e-304 steps), made np.polyfit warn and LAPACK print to the terminal."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for t in (np.full(5, 0.3), np.arange(5) * 1e-304):
            assert math.isnan(scenes.fit_amplitude_rate(t, np.exp(-t)))
            assert math.isnan(scenes.fit_growth_rate(t, np.exp(t))["rate"])
    t = np.linspace(0, 1, 9)
    assert scenes.fit_amplitude_rate(t, np.exp(-2 * t)) == pytest.approx(-2, rel=1e-12)
