"""Kelvin--Helmholtz instability, McNally, Lyra & Passy (2012) set-up (issue #15).

Periodic unit box, rho 1 outside / 2 inside the band 1/4 < y < 3/4, shear
U = +-0.5, both smoothed over L = 0.025 (their eq. 1--4), P = 2.5, ideal gas
(gamma 5/3 in the preset), seeded with v_y = 0.01 sin(4 pi x), energy
integrated, no damping (:mod:`psph_bench.exact.kelvin_helmholtz`).

Particles sit on a lattice or a glass of the unit box (``lattice``), each with the
mass rho(y_i) V of its site (V = 1/n; PySPH's McNally example does the
same): one lattice for the smooth profile, where equal masses would need a
y-stretched one. e_i = P0 / ((gamma - 1) rho(y_i)).

The runner calls :func:`record` every ``output.statistics_every`` steps
(and at the last): McNally's mode amplitude M(t) goes into statistics.csv
and mode_amplitude.csv. Metrics
(:func:`psph_bench.analysis.scenes.kelvin_helmholtz_metrics`):
``growth_rate`` (slope of ln M over the linear phase: from t >= 0.2, or
later where M is still falling there, until M has grown tenfold), ``growth_rate_linear`` (the eigenvalue solve, 2.83 for these
numbers), their ratio, and the series (``mode_amplitude_t``,
``mode_amplitude``).

Quality gate: ``growth_rate`` >= half ``growth_rate_linear`` (the mode grows
at the rate of the physics, not of the dissipation); below it the run is
inaccurate, with the rate in the reason.
"""

from __future__ import annotations

import numpy as np

from psph_bench.analysis.scenes import kelvin_helmholtz_metrics, mode_amplitude
from psph_bench.cases.scene_box import (
    SCENE_KEYS,
    SCENE_RANGES,
    SCENE_REQUIRED,
    cell_order,
    check_start,
    gas_in_unit_box,
    start_info,
    unit_box_start,
)
from psph_bench.exact.kelvin_helmholtz import MCNALLY, initial_velocity, linear_growth_rate, profile

NAME = "kelvin_helmholtz"
DESCRIPTION = "Kelvin-Helmholtz, McNally et al. 2012 set-up, periodic unit box (growth rate)"
# The lattice key and its range: what every periodic scene reads (scene_box).
KEYS, REQUIRED, RANGES = SCENE_KEYS, SCENE_REQUIRED, SCENE_RANGES
#: Fewest particles: an 8 x 8 lattice (four rows per shear layer pair).
MIN_PARTICLES = 64
#: Collocation points of the linear growth-rate solve (2.832 converged; 256: 3 digits).
LINEAR_N = 256
#: The linear phase of the fit: from t = FIT_T_MIN until M has grown FIT_GROWTH-fold.
FIT_T_MIN = 0.2
FIT_GROWTH = 10.0
GATE_RATIO = 0.5
#: Most points of the M(t) series kept in the run's JSON (the csv has them all).
SERIES_POINTS = 200

_LAYERS = {k: MCNALLY[k] for k in ("rho1", "rho2", "U1", "U2", "L")}


def validate(cfg: dict, err) -> None:
    check_start(cfg, err, NAME, MIN_PARTICLES)


def positions(cfg: dict) -> tuple[np.ndarray, np.ndarray]:
    x = unit_box_start(cfg)
    ids = cell_order(x, 1.0 / np.sqrt(x.shape[0]))
    return x[ids], ids


def setup(cfg: dict, scheme: str):
    x, ids = positions(cfg)
    n = x.shape[0]
    rho = profile(x[:, 1], **_LAYERS)[0]
    vx, vy = initial_velocity(x[:, 0], x[:, 1], MCNALLY["amplitude"], MCNALLY["wavelength"],
                              **_LAYERS)
    e = MCNALLY["P0"] / ((cfg["gamma"] - 1.0) * rho)
    return gas_in_unit_box(x, np.column_stack([vx, vy]), rho / n, e, rho, ids,
                           {"lattice": cfg["lattice"]})


def exact(cfg: dict):
    return None  # the answer is a rate: growth_rate_linear in the metrics


def growth_rate_linear(gamma: float) -> float:
    """The linear growth rate of the set-up for this gamma (cached per process)."""
    return float(linear_growth_rate(LINEAR_N, gamma=float(gamma), P0=MCNALLY["P0"],
                                    wavelength=MCNALLY["wavelength"], **_LAYERS).real)


def record(sim) -> dict:
    """McNally's mode amplitude M of the current state (eq. 6--8)."""
    return {"mode_amplitude": mode_amplitude(sim.x, sim.v, sim.m, sim.rho,
                                             MCNALLY["wavelength"])}


#: The runner writes the recorded series here (t, step and record's keys).
RECORD_FILE = "mode_amplitude.csv"


def analyse(final: dict, initial: dict, cfg: dict, history: dict) -> dict:
    t = np.asarray(history["t"], dtype=float)
    M = np.asarray(history["mode_amplitude"], dtype=float)
    ok = np.isfinite(M)
    t, M = t[ok], M[ok]
    out = kelvin_helmholtz_metrics(t, M, growth_rate_linear(cfg["gamma"]),
                                   t_min=FIT_T_MIN, growth=FIT_GROWTH)
    keep = np.unique(np.linspace(0, len(t) - 1, min(len(t), SERIES_POINTS)).astype(int))
    out.update({"mode_amplitude_initial": float(M[0]) if len(M) else float("nan"),
                "mode_amplitude_final": float(M[-1]) if len(M) else float("nan"),
                "mode_amplitude_t": [float(v) for v in t[keep]],
                "mode_amplitude": [float(v) for v in M[keep]],
                **start_info(cfg)})
    return out


def quality(metrics: dict, cfg: dict, history: dict) -> tuple[bool, str]:
    rate, lin = metrics.get("growth_rate"), metrics.get("growth_rate_linear")
    if rate is None or not np.isfinite(rate):
        return False, "no growth rate: the linear phase has fewer than 3 samples"
    if rate < GATE_RATIO * lin:
        return False, (f"growth rate {rate:.3g} below {GATE_RATIO:g} x the linear "
                       f"{lin:.3g}: the mode is damped")
    return True, f"growth rate {rate:.3g} (linear theory {lin:.3g})"


# --- the runner's hooks (record and RECORD_FILE above)
