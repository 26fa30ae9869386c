"""The equations of state (psph_bench.eos) and what the linear one brings with it.

The linear EOS P = c0^2 (rho - rho0) is checked on its own (its internal
energy against quadrature of P/rho^2), GSPH's isothermal Riemann solver
against closed forms and the Rankine-Hugoniot conditions, and whole runs
under it: momentum to round-off for every scheme, and for MPM without
artificial viscosity (the one run with no dissipation) the total E_kin +
sum m e(rho) to the integrator's error, falling as dt^2.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from psph_bench import config, eos
from psph_bench.errors import Infeasible
from psph_bench.exact.riemann import star_isothermal
from psph_bench.schemes import SCHEMES
from psph_bench.solver import Particles, Simulation
from tests.conftest import CONFIGS

C0, RHO0 = 1.3, 0.9


def test_linear_eos_pressure_sound_speed_and_stored_work():
    rho = np.array([0.5, 0.9, 1.0, 1.7])
    P, c, e = np.empty(4), np.empty(4), np.zeros(4)
    eos.Linear(c0=C0, rho0=RHO0).fill(rho, e, 5 / 3, P, c)
    np.testing.assert_allclose(P, C0**2 * (rho - RHO0), rtol=1e-15)
    assert np.all(c == C0) and P[0] < 0.0
    for r, ei in zip(rho, e, strict=True):  # e(rho) = int_rho0^rho P/rho'^2 drho'
        ref, _ = quad(lambda s: C0**2 * (s - RHO0) / s**2, RHO0, r, epsabs=1e-14)
        assert ei == pytest.approx(ref, rel=1e-10, abs=1e-15)
    assert e[1] == 0.0 and np.all(e >= 0.0)  # a minimum at rest density
    ideal = eos.IdealGas()
    assert not ideal.barotropic and ideal.p_min == 0.0
    assert eos.Linear(1.0, 1.0).barotropic and eos.Linear(1.0, 1.0).p_min == -math.inf


# ---------------------------------------------------------- isothermal Riemann


def test_isothermal_two_rarefactions_are_closed_form():
    c = 0.7
    r, u = star_isothermal(1.0, -0.4, 2.5, 0.6, c, 1e-13, 30)
    assert r == pytest.approx(math.sqrt(2.5) * math.exp(-1.0 / (2 * c)), rel=1e-14)
    assert u == pytest.approx(-0.4 - c * math.log(r / 1.0), rel=1e-13)


@pytest.mark.parametrize("u0", [0.05, 0.8, 5.0])
def test_isothermal_collision_and_shock_satisfy_rankine_hugoniot(u0):
    c = 1.0
    # symmetric collision: two shocks, u* = 0, 2 c sinh(ln(rho*)/2) = u0 per side
    r, u = star_isothermal(1.0, u0, 1.0, -u0, c, 1e-13, 30)
    assert u == 0.0 and r == pytest.approx(math.exp(2 * math.asinh(u0 / (2 * c))), rel=1e-13)
    # the state behind one right-moving shock into rest is its own star state,
    # and the shock speed balances mass and momentum flux (P = c^2 rho)
    rs = r
    us = c * (rs - 1.0) / math.sqrt(rs)
    S = rs * us / (rs - 1.0)
    assert rs * us * (us - S) + c * c * rs == pytest.approx(c * c, rel=1e-12)
    r2, u2 = star_isothermal(rs, us, 1.0, 0.0, c, 1e-13, 30)
    assert r2 == pytest.approx(rs, rel=1e-12) and u2 == pytest.approx(us, rel=1e-12)


def test_isothermal_solver_never_raises_on_bad_input():
    assert star_isothermal(0.0, 1.0, 1.0, 0.0, 1.0, 1e-10, 20) == (0.0, 0.5)
    assert star_isothermal(1.0, 0.0, 1.0, 0.0, 0.0, 1e-10, 20) == (0.0, 0.0)


# --------------------------------------------------------------- whole runs


def _particles(seed: int = 4, n_side: int = 14) -> Particles:
    """A jittered periodic square lattice with Mach-0.1 random motion and density contrast."""
    rng = np.random.default_rng(seed)
    g = (np.arange(n_side) + 0.5) / n_side
    x = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    n = x.shape[0]
    x = np.mod(x + 0.05 / n_side * rng.standard_normal(x.shape), 1.0)
    v = 0.1 * C0 * rng.standard_normal((n, 2))
    m = np.full(n, RHO0 / n) * (1.0 + 0.02 * rng.standard_normal(n))
    return Particles(x=x, v=v, m=m, e=np.zeros(n), spacing=np.full(n, 1.0 / n_side), dim=2,
                     box_lo=np.zeros(2), box_hi=np.ones(2), periodic=(True, True), walls=False,
                     energy=False, rho0=RHO0, ids=np.arange(n), eos=eos.Linear(C0, RHO0))


#: The preset's counts but MPM's and GSPH's (fewer neighbours: a quicker test).
NGB = {"mpm": 20, "gsph": 20, "psph": 15}


def _cfg(scheme: str, *sets: str) -> dict:
    return config.load(CONFIGS / "taylor_green.yaml",
                       [f"neighbours.{scheme}={NGB[scheme]}", "eos=linear", *sets])


@pytest.mark.parametrize("scheme", list(SCHEMES))
def test_momentum_conserved_under_the_linear_eos(scheme):
    sim = Simulation(_cfg(scheme), SCHEMES[scheme], _particles())
    assert np.min(sim.P) < 0.0 < np.max(sim.P)  # negative pressures are a valid state
    p0 = sim.momentum()
    scale = float(np.sum(sim.m * np.linalg.norm(sim.v, axis=1)))
    for _ in range(10):
        sim.step(1.0)
    assert np.all(np.abs(sim.momentum() - p0) <= 1e-12 * scale)


def test_energy_conserved_to_the_integrators_error_without_dissipation():
    """MPM, alpha = 0: E_kin + sum m e(rho) drifts as dt^2 (KDK)."""
    drift = []
    for dt in (2e-3, 1e-3):
        sim = Simulation(_cfg("mpm", "mpm.alpha=0", f"time.dt={dt}"), SCHEMES["mpm"],
                         _particles())
        e0 = sim.energies()
        assert e0["E_int"] > 0.0 and e0["E_int"] == pytest.approx(float(np.sum(sim.m * sim.e)))
        while sim.t < 0.1 - 1e-12:
            sim.step(0.1)
        drift.append(abs(sim.energies()["E_tot"] - sim.E0) / e0["E_kin"])
    assert drift[0] < 1e-3
    assert drift[0] / drift[1] == pytest.approx(4.0, rel=0.35)


def test_gsph_hllc_is_infeasible_under_the_linear_eos():
    with pytest.raises(Infeasible, match="ideal-gas solver"):
        Simulation(_cfg("gsph", "gsph.riemann=hllc"), SCHEMES["gsph"], _particles())


def test_a_barotropic_eos_with_an_energy_equation_is_refused():
    p = _particles()
    p.energy = True
    with pytest.raises(ValueError, match="no energy equation"):
        Simulation(_cfg("mpm"), SCHEMES["mpm"], p)
