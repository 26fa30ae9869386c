"""Sedov--Taylor blast in 2D (issue #15): energy in the central particles of a cold gas.

A cold uniform gas, rho0 = 1 and P0 = 1e-6, fills the periodic box
[-1/2, 1/2]^2 on a lattice or a glass (``lattice``, the unit box's shifted by
-1/2; equal masses); the energy
``energy`` (default 1) is deposited in the central particles, weighted by a
Wendland C2 kernel of support two lattice spacings about the origin (as
ndspmhd and PySPH weight it; every scheme gets the same start), ideal gas
(gamma 5/3 in the preset), energy integrated, no damping, t = 0.1.

No wave may reach the box by t_end (the periodic images would meet): a run
whose exact shock radius at t_end plus two spacings reaches the box edge is
infeasible, and so is one whose shock is still within two deposit supports
(four spacings) of the centre. Exact: the self-similar solution of
:mod:`psph_bench.exact.sedov` (r_s = 1.1538 (E t^2/rho0)^(1/4), 0.365 at
t = 0.1 for E = 1).

Metrics (:func:`psph_bench.analysis.scenes.sedov_metrics`, bins one lattice
spacing wide): ``shock_radius`` (peak of the binned density),
``shock_radius_exact``, ``peak_rho_ratio`` (to the exact post-shock 4),
``l1_rho`` (binned, r < 1.2 r_s), ``shock_radius_front`` (the half-height
of the binned jump's outer flank); beside them ``shock_radius_error``
= |r - r_exact| / r_exact of the peak and ``shock_radius_front_error`` of
the front.

Quality gate: ``shock_radius_front_error`` <= 3 % (issue #15's acceptance).
The front, not the peak: the kernel smooths the jump over a support radius,
which moves the binned peak of even the exact profile 4.4 % inside r_s at
64^2 (the front: 1.8 % outside; analysis.scenes.sedov_metrics), so a 3 %
gate on the peak fails an exact solution at the preset's resolution and
passes a shock that runs ahead by about as much.
"""

from __future__ import annotations

import math

import numpy as np

from psph_bench.analysis.scenes import sedov_metrics
from psph_bench.cases.scene_box import (
    SCENE_KEYS,
    SCENE_RANGES,
    check_start,
    start_info,
    unit_box_start,
)
from psph_bench.errors import Infeasible
from psph_bench.exact.sedov import solve
from psph_bench.neighbours import spatial_order
from psph_bench.solver import Particles

NAME = "sedov"
DESCRIPTION = "Sedov-Taylor blast in 2D, periodic box [-1/2, 1/2]^2 (shock radius, density peak)"
KEYS = (*SCENE_KEYS, "energy")
REQUIRED: dict[str, tuple[str, ...]] = {}
RANGES = {**SCENE_RANGES, "energy": "> 0; the blast energy E"}
#: Fewest particles: a 16 x 16 lattice (the deposit spans a few spacings).
MIN_PARTICLES = 256
RHO0 = 1.0
P_COLD = 1.0e-6
HALF = 0.5
#: Support of the deposit's weight, in lattice spacings.
DEPOSIT_SUPPORT = 2.0
#: The exact shock must lie beyond this many deposit supports at t_end (4
#: spacings; the preset's r_s is 23, the coarsest report run's 5.8): closer
#: in, the binned peak and front (bins one spacing wide) measure the deposit,
#: not a blast (E = 1e-300 put r_s at 1e-76 and scored "no shock front").
MIN_RADIUS_SUPPORTS = 2.0
GATE_RADIUS = 0.03


def validate(cfg: dict, err) -> None:
    check_start(cfg, err, NAME, MIN_PARTICLES)


def positions(cfg: dict) -> tuple[np.ndarray, np.ndarray, float]:
    """Positions in cell order, their lattice (or glass) indices and the spacing."""
    # The unit box's start shifted by -1/2 (bit for bit the lattices' own
    # [-1/2, 1/2)^2 sites: the box side is 1 either way).
    x = unit_box_start(cfg) - HALF
    lo, hi = (-HALF, -HALF), (HALF, HALF)
    dx = 2.0 * HALF / math.sqrt(x.shape[0])
    ids = spatial_order(x, np.asarray(lo), np.asarray(hi), 2.0 * dx)
    return x[ids], ids, dx


def deposit_weights(x: np.ndarray, dx: float) -> np.ndarray:
    """Wendland C2 weights (1 - q)^4 (1 + 4q), q = r / (2 dx), normalised to sum 1."""
    q = np.hypot(x[:, 0], x[:, 1]) / (DEPOSIT_SUPPORT * dx)
    w = np.where(q < 1.0, (1.0 - q) ** 4 * (1.0 + 4.0 * q), 0.0)
    return w / w.sum()


def setup(cfg: dict, scheme: str) -> Particles:
    x, ids, dx = positions(cfg)
    n = x.shape[0]
    sol = exact(cfg)
    rs = sol.shock_radius(cfg["t_end"])
    if rs + 2.0 * dx >= HALF:
        raise Infeasible(f"the exact shock reaches r = {rs:.3g} by t_end = {cfg['t_end']:g}: "
                         f"within two spacings of the box edge {HALF} (its images would meet)",
                         t=0.0)
    if rs < MIN_RADIUS_SUPPORTS * DEPOSIT_SUPPORT * dx:
        raise Infeasible(f"the exact shock is at r = {rs:.3g} at t_end = {cfg['t_end']:g}: "
                         f"inside {MIN_RADIUS_SUPPORTS:g} deposit supports "
                         f"({MIN_RADIUS_SUPPORTS * DEPOSIT_SUPPORT:g} spacings, "
                         f"{MIN_RADIUS_SUPPORTS * DEPOSIT_SUPPORT * dx:.3g}): the blast has not "
                         "left the particles that hold its energy (energy, t_end, particles.n)",
                         t=0.0)
    m = np.full(n, RHO0 * (2.0 * HALF) ** 2 / n)
    e = np.full(n, P_COLD / ((cfg["gamma"] - 1.0) * RHO0))
    w = deposit_weights(x, dx)
    e += cfg["energy"] * w / m  # sum_i m_i e_i gains exactly E
    return Particles(
        x=x, v=np.zeros((n, 2)), m=m, e=e, spacing=np.full(n, dx), dim=2,
        box_lo=np.full(2, -HALF), box_hi=np.full(2, HALF), periodic=(True, True),
        walls=False, energy=True, rho0=None, damping_time=0.0, ids=ids.astype(np.int64),
        info={"lattice": cfg["lattice"], "deposit_particles": int(np.count_nonzero(w))})


def exact(cfg: dict):
    return solve(2, cfg["gamma"], cfg["energy"], RHO0)


def analyse(final: dict, initial: dict, cfg: dict, history: dict) -> dict:
    n = final["x"].shape[0]
    dx = 2.0 * HALF / math.sqrt(n)
    out = sedov_metrics(final["x"], final["rho"], final["t"], exact(cfg), dr=dx,
                        centre=(0.0, 0.0))
    exact_r = out["shock_radius_exact"]
    out["shock_radius_error"] = abs(out["shock_radius"] - exact_r) / exact_r
    out["shock_radius_front_error"] = abs(out["shock_radius_front"] - exact_r) / exact_r
    out.update(start_info(cfg))
    return out


def quality(metrics: dict, cfg: dict, history: dict) -> tuple[bool, str]:
    err = metrics.get("shock_radius_front_error")
    if err is None or not np.isfinite(err):
        return False, "no shock front (the binned density never falls to half its jump)"
    if err > GATE_RADIUS:
        return False, (f"shock front {metrics['shock_radius_front']:.4g} off the exact "
                       f"{metrics['shock_radius_exact']:.4g} by {100 * err:.1f} % (> 3 %)")
    return True, (f"shock front {metrics['shock_radius_front']:.4g} (exact "
                  f"{metrics['shock_radius_exact']:.4g}; density peak at "
                  f"{metrics['shock_radius']:.4g}), peak rho / 4 = "
                  f"{metrics['peak_rho_ratio']:.3g}")


# The runner's hooks: cases/__init__.py's defaults (no per-step criterion, the
# last state of a broken run still scored, no per-step series).
