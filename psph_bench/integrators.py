"""The time integrators (``time.integrator``): a step's update of x, v and e
around its one force evaluation.

``kdk`` (the default) is the kick-drift-kick leapfrog: symplectic, second
order in dt, and it damps nothing. ``pec`` is PySPH 1.0b2's gas-dynamics
step (``PECIntegrator`` with ``GasDFluidStep``), there so that a comparison
with PySPH can match it in every setting: its x takes the new v alone, so it
is first order and damps an oscillation, the more the longer the step
(docs/schemes.md; docs/scenes.md, the hydrostatic box).

Each integrator is a function ``(sim, dt, t_new)`` of a
:class:`psph_bench.solver.Simulation`, which it advances by ``dt`` to
``t_new`` through the simulation's own sub-steps (``wrap``, the scheme's
``after_drift``, ``evaluate_forces``); the array kernels below are compiled
and take arrays and scalars only. ``config.CHOICES["time.integrator"]``
names the same keys as :data:`INTEGRATORS` (config does not import numba;
a test holds the two equal).
"""

from __future__ import annotations

import time as _time

import numpy as np
from numba import njit


@njit(cache=True)
def _kick(v, a, e, dedt, half, energy):
    """v += half a (and e += half de/dt): one half kick of KDK."""
    for i in range(v.shape[0]):
        for d in range(v.shape[1]):
            v[i, d] += half * a[i, d]
        if energy:
            e[i] += half * dedt[i]


@njit(cache=True)
def _drift(x, v, dt):
    for i in range(x.shape[0]):
        for d in range(x.shape[1]):
            x[i, d] += dt * v[i, d]


@njit(cache=True)
def _predict(v, a, e, dedt, half, energy, v_hat, e_hat):
    """The predictor v_hat = v + half a, e_hat = e + half de/dt (e_hat = e without energy)."""
    for i in range(v.shape[0]):
        for d in range(v.shape[1]):
            v_hat[i, d] = v[i, d] + half * a[i, d]
        e_hat[i] = e[i] + half * dedt[i] if energy else e[i]


@njit(cache=True)
def _correct(x, v, e, v0, e0, a, dedt, dt, energy):
    """PySPH's corrector from the predicted half step, in place: v holds
    v_half on entry and v = v0 + dt a on return, e = e0 + dt de/dt, and
    x = x0 + dt v with the new v (GasDFluidStep.stage2), taken as
    x_half + dt v - dt/2 v_half so a wrap in between needs no x0."""
    half = 0.5 * dt
    for i in range(v.shape[0]):
        for d in range(v.shape[1]):
            v_half = v[i, d]
            v[i, d] = v0[i, d] + dt * a[i, d]
            x[i, d] += dt * v[i, d] - half * v_half
        if energy:
            e[i] = e0[i] + dt * dedt[i]


def kdk(sim, dt: float, t_new: float) -> None:
    """Kick-drift-kick leapfrog: the force at the drifted positions with
    v and e predicted to the step's end (velocity-dependent terms see
    v_hat = v^(n+1/2) + dt/2 a^n, Phantom's choice, so one force evaluation
    a step suffices)."""
    t0 = _time.perf_counter()
    half = 0.5 * dt
    _kick(sim.v, sim.a, sim.e, sim.dedt, half, sim.energy)
    _drift(sim.x, sim.v, dt)
    sim.wrap()
    sim.scheme.after_drift(sim, sim.params, dt)
    v_hat = np.empty_like(sim.v)
    e_hat = np.empty_like(sim.e)
    _predict(sim.v, sim.a, sim.e, sim.dedt, half, sim.energy, v_hat, e_hat)
    sim.t = t_new
    sim.phase_s["integrate"] += _time.perf_counter() - t0
    sim.evaluate_forces(v_hat, e_hat)
    t0 = _time.perf_counter()
    _kick(sim.v, sim.a, sim.e, sim.dedt, half, sim.energy)
    sim.phase_s["integrate"] += _time.perf_counter() - t0


def pec(sim, dt: float, t_new: float) -> None:
    """PySPH 1.0b2's gas-dynamics step (PECIntegrator with GasDFluidStep):
    predict v, e and then x half a step with the last accelerations, take
    the force there, then v = v0 + dt a, e = e0 + dt de/dt, x = x0 + dt v.
    One force evaluation a step, as KDK."""
    t0 = _time.perf_counter()
    half = 0.5 * dt
    v0, e0 = sim.v.copy(), sim.e.copy()
    _kick(sim.v, sim.a, sim.e, sim.dedt, half, sim.energy)
    _drift(sim.x, sim.v, half)
    sim.wrap()
    sim.scheme.after_drift(sim, sim.params, dt)
    sim.t = t_new
    sim.phase_s["integrate"] += _time.perf_counter() - t0
    sim.evaluate_forces()  # at the half step's x, v and e
    t0 = _time.perf_counter()
    _correct(sim.x, sim.v, sim.e, v0, e0, sim.a, sim.dedt, dt, sim.energy)
    sim.wrap()
    sim.phase_s["integrate"] += _time.perf_counter() - t0


#: The registry ``time.integrator`` chooses from.
INTEGRATORS = {"kdk": kdk, "pec": pec}
