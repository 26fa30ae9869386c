"""Taylor--Green vortex, weakly compressible, in the periodic unit box (issue #15).

U = 1, rho0 = 1, kinematic viscosity nu = ``viscosity`` (0.01 in the
preset: Re = U L / nu = 100), c0 = 10 U, t = 2; the exact field decays as
e^{bt}, b = -8 pi^2 nu (:mod:`psph_bench.exact.taylor_green`). The case
declares the viscosity to the solver (``Particles.viscosity``), which then
adds Morris et al.'s (1997) term after the scheme's forces
(:mod:`psph_bench.viscosity`); no other case has it.

Equation of state (key ``eos``), both with c0 = 10 U (Mach 0.1: density
varies by about Ma^2 = 1 %):

* ``linear`` (the preset's): the weakly compressible P = c0^2 (rho - rho0)
  of :mod:`psph_bench.eos`, no energy equation, negative pressures allowed,
  GSPH on its exact isothermal Riemann problem. No background pressure: the
  pressure is the flow's own, O(rho0 U^2).
* ``ideal_gas``: the suite's ideal gas with a background pressure P0 =
  rho0 c0^2 / gamma, energy integrated (viscous heating raises e by at most
  U^2/4 against e0 = P0/((gamma - 1) rho0) = 90). It needs no new physics,
  but every scheme then carries P0 = 60, 120 times the flow's pressure, and
  the zeroth-order error of SPH's pressure gradient on a disordered set
  grows with it: all three schemes lose the vortex by t = 0.3 on it
  (docs/scenes.md gives the numbers).

Particles: a lattice or a glass of the unit box (``lattice``), the exact velocity at
t = 0 and the exact pressure p(x, 0) at the start: under ``linear`` in the
masses, m_i = (rho0 + p(x_i, 0)/c0^2)/n (the summed density then carries
p); under ``ideal_gas`` in the energies, equal masses rho0/n and e_i = (P0 +
p(x_i, 0)) / ((gamma - 1) rho0). Either way the start is in the exact
pressure balance to the summation's smoothing. The case states rho0 as its rest
density: P-SPH's incompressibility control (eqs. 14--16) is then on (its
default psph.eta = 0.01), which is the paper's incompressibility claim at
work.

The runner calls :func:`record` every ``output.statistics_every`` steps:
the velocity amplitude A(t), the projection of v on the vortex's mode
(:func:`psph_bench.analysis.scenes.taylor_green_amplitude`), goes into
statistics.csv and decay.csv. Metrics
(:func:`psph_bench.analysis.scenes.taylor_green_metrics`):
``decay_rate_error`` (slope of ln A against b, over the run or, where A
fell below 1 % of its start, up to then: ``decay_fit_cut_t``),
``l1_u`` (mean |v_i - v_exact(x_i, t_end)| over the exact amplitude),
``max_density_error`` (max |rho_i/rho0 - 1| at t_end), and beside them
``decay_rate_ke_error`` (from E_kin), ``l1_speed`` (the speed alone),
``max_density_error_run`` (the largest over the recorded steps) and the
series (``amplitude_t``, ``amplitude``).

Quality gate (fixed before any run was measured): ``decay_rate_error``
<= 25 % (the vortex decays at the rate of the physical viscosity; a
scheme whose own dissipation adds a quarter of nu fails) and
``max_density_error`` <= 5 % (five times what c0 = 10 U allows: the flow is
still nearly incompressible).
"""

from __future__ import annotations

import numpy as np

from psph_bench.analysis.scenes import (
    AMPLITUDE_FLOOR,
    taylor_green_amplitude,
    taylor_green_metrics,
)
from psph_bench.cases.scene_box import (
    BOX,
    SCENE_KEYS,
    SCENE_RANGES,
    SCENE_REQUIRED,
    cell_order,
    check_start,
    start_info,
    unit_box_start,
)
from psph_bench.eos import EOS_NAMES, Linear
from psph_bench.exact import taylor_green as exact_tg
from psph_bench.solver import Particles

NAME = "taylor_green"
DESCRIPTION = ("Taylor-Green vortex, weakly compressible (c0 = 10 U), viscous, periodic unit box "
               "(decay rate, L1(u), density error)")
#: The lattice (every periodic scene's), the kinematic viscosity nu and the
#: equation of state.
KEYS = (*SCENE_KEYS, "viscosity", "eos")
REQUIRED = SCENE_REQUIRED
RANGES = {**SCENE_RANGES, "viscosity": "> 0", "eos": EOS_NAMES}
#: Fewest particles: an 8 x 8 lattice (two spacings per quarter wavelength).
MIN_PARTICLES = 64
U = 1.0
RHO0 = 1.0
#: Sound speed over U (the issue's c0 = 10 U).
MACH_INV = 10.0
GATE_DECAY = 0.25
GATE_DENSITY = 0.05
#: Most points of the A(t) series kept in the run's JSON (the csv has them all).
SERIES_POINTS = 200


def validate(cfg: dict, err) -> None:
    check_start(cfg, err, NAME, MIN_PARTICLES)


def reynolds(cfg: dict) -> float:
    """Re = U L / nu (unit box)."""
    return U / float(cfg["viscosity"])


def background_pressure(gamma: float) -> float:
    """P0 = rho0 c0^2 / gamma: the ideal gas at rest has c0 = 10 U."""
    return RHO0 * (MACH_INV * U) ** 2 / gamma


def sound_speed() -> float:
    """c0 = 10 U."""
    return MACH_INV * U


def positions(cfg: dict) -> tuple[np.ndarray, np.ndarray]:
    """The lattice (or glass) in cell order and each site's lattice index."""
    x = unit_box_start(cfg)
    ids = cell_order(x, 1.0 / np.sqrt(x.shape[0]))
    return x[ids], ids


def setup(cfg: dict, scheme: str) -> Particles:
    x, ids = positions(cfg)
    n = x.shape[0]
    gamma, Re = float(cfg["gamma"]), reynolds(cfg)
    v = exact_tg.velocity(x, 0.0, U, Re)
    p = exact_tg.pressure(x, 0.0, U, Re, RHO0)
    if cfg["eos"] == "linear":
        c0 = sound_speed()
        eos, energy, P0 = Linear(c0=c0, rho0=RHO0), False, 0.0
        m = (RHO0 + p / c0**2) / n
        e = np.zeros(n)  # the solver fills e(rho)
    else:
        eos, energy, P0 = None, True, background_pressure(gamma)
        m = np.full(n, RHO0 / n)
        e = (P0 + p) / ((gamma - 1.0) * RHO0)
    extra = {} if eos is None else {"eos": eos}
    return Particles(
        x=np.ascontiguousarray(x), v=np.ascontiguousarray(v), m=m,
        e=e, spacing=np.full(n, np.sqrt(1.0 / n)), dim=2,
        box_lo=np.zeros(2), box_hi=np.asarray(BOX), periodic=(True, True), walls=False,
        energy=energy, rho0=RHO0, damping_time=0.0, viscosity=float(cfg["viscosity"]),
        ids=np.asarray(ids, dtype=np.int64),
        info={"lattice": cfg["lattice"], "reynolds": Re, "eos": cfg["eos"], "P0": P0},
        **extra)


def exact(cfg: dict):
    return None  # the decaying field: exact.taylor_green.velocity at t_end


def record(sim) -> dict:
    """The vortex's velocity amplitude A and the largest |rho/rho0 - 1| now."""
    return {"amplitude": taylor_green_amplitude(sim.x, sim.v, sim.m),
            "max_density_error": float(np.max(np.abs(sim.rho / RHO0 - 1.0)))}


#: The runner writes the recorded series here (t, step and record's keys).
RECORD_FILE = "decay.csv"


def analyse(final: dict, initial: dict, cfg: dict, history: dict) -> dict:
    t = np.asarray(history["t"], dtype=float)
    A = np.asarray(history["amplitude"], dtype=float)
    ek = np.asarray(history["E_kin"], dtype=float)
    ok = np.isfinite(A)
    out = taylor_green_metrics(final["x"], final["v"], final["rho"], float(final["t"]),
                               t[ok], ek[ok], U=U, Re=reynolds(cfg), rho0=RHO0,
                               history_amplitude=A[ok])
    drho = np.asarray(history["max_density_error"], dtype=float)
    keep = np.unique(np.linspace(0, ok.sum() - 1, min(int(ok.sum()), SERIES_POINTS)).astype(int))
    out.update({"reynolds": reynolds(cfg),
                "max_density_error_run": float(np.nanmax(drho)) if drho.size else float("nan"),
                "amplitude_t": [float(v) for v in t[ok][keep]],
                "amplitude": [float(v) for v in A[ok][keep]],
                **start_info(cfg), "eos": cfg["eos"]})
    return out


def quality(metrics: dict, cfg: dict, history: dict) -> tuple[bool, str]:
    err, drho = metrics.get("decay_rate_error"), metrics.get("max_density_error")
    if err is None or not np.isfinite(err):
        return False, "no decay rate: fewer than 2 recorded amplitudes"
    cut = metrics.get("decay_fit_cut_t")
    window = ("" if cut is None or not np.isfinite(cut) else
              f" (fitted to t = {cut:.3g}, where the amplitude fell below "
              f"{100 * AMPLITUDE_FLOOR:g} % of its start)")
    if err > GATE_DECAY:
        return False, (f"decay rate off by {100 * err:.3g} % (> {100 * GATE_DECAY:g} %): "
                       f"{metrics['decay_rate']:.4g} against {metrics['decay_rate_exact']:.4g}"
                       + window)
    if not drho <= GATE_DENSITY:
        return False, (f"max |rho/rho0 - 1| = {drho:.3g} > {GATE_DENSITY:g}: "
                       "no longer nearly incompressible")
    return True, (f"decay rate off by {100 * err:.3g} %{window}, L1(u) = {metrics['l1_u']:.3g}, "
                  f"max |rho/rho0 - 1| = {drho:.3g}")


# --- the runner's hooks (record and RECORD_FILE above); the rest are
# cases/__init__.py's defaults.
