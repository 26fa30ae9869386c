"""The time integrators (``time.integrator``): the leapfrog and PySPH's predictor-corrector.

KDK is second order in dt and PEC (PySPH 1.0b2's gas-dynamics step, whose
x takes the new v alone) first order: measured on a smooth 2D flow against a
run at a sixteenth of the step. Both conserve momentum to round-off (one
pairwise-antisymmetric force a step, applied whole to v):
``test_schemes.test_momentum_conserved_over_steps`` runs each.
"""

from __future__ import annotations

import numpy as np
import pytest

from psph_bench import config, integrators
from psph_bench.errors import Infeasible
from psph_bench.schemes import SCHEMES
from psph_bench.solver import Simulation
from tests.test_schemes import _cfg, _lattice

T_END = 0.02


def test_integrator_choices_are_the_solvers():
    assert tuple(config.CHOICES["time.integrator"]) == tuple(integrators.INTEGRATORS)


def _run(scheme: str, integrator: str, dt: float) -> np.ndarray:
    cfg = _cfg(2, scheme)
    cfg["time"]["integrator"] = integrator
    cfg["time"]["dt"] = dt
    cfg["density"]["tol"] = 1e-12  # the H solve's tolerance floors the error at ~1e-7 otherwise
    sim = Simulation(cfg, SCHEMES[scheme], _lattice(2, 12, seed=5, periodic=True))
    while sim.t < T_END * (1 - 1e-14):
        sim.step(T_END)
    assert sim.t == T_END
    return sim.x - sim.box_hi * np.floor(sim.x / sim.box_hi)  # wrapped alike


#: Each integrator's order in dt (a new one declares its own here).
ORDER = {"kdk": 2, "pec": 1}


def test_every_integrator_has_an_order():
    assert set(ORDER) == set(integrators.INTEGRATORS)


@pytest.mark.parametrize("integrator,order", ORDER.items())
def test_integrator_order_in_dt(integrator, order):
    """Position error at t = 0.02 against KDK at dt/16: halving dt divides it
    by about 2^order (the start's steps are well inside the CFL limit)."""
    dt = T_END / 10
    ref = _run("mpm", "kdk", dt / 16)
    err = [float(np.max(np.abs(_run("mpm", integrator, h) - ref))) for h in (dt, dt / 2)]
    ratio = err[0] / err[1]
    assert 2 ** order * 0.75 < ratio < 2 ** order * 1.3, (err, ratio)


def test_psph_runs_with_the_leapfrog_only():
    cfg = _cfg(2, "psph")
    cfg["time"]["integrator"] = "pec"
    with pytest.raises(Infeasible, match="time.integrator = pec"):
        Simulation(cfg, SCHEMES["psph"], _lattice(2, 12, seed=5, periodic=True))
