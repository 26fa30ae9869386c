"""The statuses that fill the tables: each case's quality gate on either side
of its threshold (synthetic metrics, so a gate's number and direction are
pinned), and the runner's guards that end a run ``unstable``, triggered by a
real run.

Every real-run test elsewhere accepts ``stable`` or ``inaccurate``; these are
the tests that say which one a number gives.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from psph_bench import config
from psph_bench.cases import gresho, kelvin_helmholtz, noh, settling, square
from psph_bench.cases import shock_tube as tube
from tests.conftest import CONFIGS

SOD = config.load(CONFIGS / "sod.yaml")
SETTLING = config.load(CONFIGS / "settling.yaml")


def _gate(case, metrics, cfg=None):
    return case.quality(metrics, cfg if cfg is not None else {}, {})


def test_shock_tube_gate_is_r2_min():
    gate = SOD["stability"]["r2_min"]
    ok, why = _gate(tube, {"r2_rho": gate + 1e-6}, SOD)
    assert ok and ">=" in why
    ok, why = _gate(tube, {"r2_rho": gate - 1e-6}, SOD)
    assert not ok and "below the quality gate" in why
    ok, why = _gate(tube, {"r2_rho": float("nan")}, SOD)
    assert not ok and "could not be computed" in why


def test_settling_gate_needs_settled_and_ordered():
    gate = SETTLING["stability"]["settle_ke_ratio"]
    op = {"initial": 40.0, "final": 20.0}
    ok, _ = _gate(settling, {"order_parameter": op, "ke_final": 0.5 * gate, "ke_peak": 1.0},
                  SETTLING)
    assert ok
    ok, why = _gate(settling, {"order_parameter": op, "ke_final": 2 * gate, "ke_peak": 1.0},
                    SETTLING)
    assert not ok and "not settled" in why
    ok, why = _gate(settling, {"order_parameter": {"initial": 40.0, "final": 40.0},
                               "ke_final": 0.0, "ke_peak": 1.0}, SETTLING)
    assert not ok and "did not order" in why


def test_gresho_gate_is_a_gas_at_rests_score():
    ok, _ = _gate(gresho, {"l1_vphi": 0.2499, "l1_vphi_rest": 0.25})
    assert ok
    ok, why = _gate(gresho, {"l1_vphi": 0.25, "l1_vphi_rest": 0.25})
    assert not ok and "vortex lost" in why
    assert not _gate(gresho, {"l1_vphi": float("nan"), "l1_vphi_rest": 0.25})[0]


def test_square_gate_escaped_and_v_rms():
    base = {"v_rms": 0.5 * square.GATE_V_RMS, "l1_p": 0.01, "n_dense": 1000}
    assert square.GATE_ESCAPED == 0.05 and square.GATE_V_RMS == 0.1  # docs/scenes.md's gate
    assert _gate(square, {**base, "escaped": 50})[0]
    ok, why = _gate(square, {**base, "escaped": 51})
    assert not ok and "broke up" in why
    ok, why = _gate(square, {**base, "escaped": 0, "v_rms": square.GATE_V_RMS})
    assert not ok and "does not stay at rest" in why


def test_kelvin_helmholtz_gate_is_half_the_linear_rate():
    assert kelvin_helmholtz.GATE_RATIO == 0.5
    assert _gate(kelvin_helmholtz, {"growth_rate": 1.42, "growth_rate_linear": 2.83})[0]
    ok, why = _gate(kelvin_helmholtz, {"growth_rate": 1.41, "growth_rate_linear": 2.83})
    assert not ok and "damped" in why
    ok, why = _gate(kelvin_helmholtz, {"growth_rate": None, "growth_rate_linear": 2.83})
    assert not ok and "fewer than 3 samples" in why


@pytest.mark.parametrize("dp,dr,ok,words", [
    (-0.14, 0.09, True, "plateau rho"),
    (-0.16, 0.0, False, "no plateau"),
    (0.16, 0.0, False, "no plateau"),
    (0.0, 0.11, False, "shock radius"),
    (float("nan"), 0.0, False, "no particles in the plateau"),
    (0.0, float("nan"), False, "no shock found"),
])
def test_noh_gate_plateau_and_radius(dp, dr, ok, words):
    assert noh.GATE_PLATEAU == 0.15 and noh.GATE_RADIUS == 0.10
    m = {"plateau_rho_error": dp, "shock_radius_error": dr, "plateau_rho": 16 * (1 + dp),
         "plateau_rho_exact": 16.0, "shock_radius": 0.2 * (1 + dr), "shock_radius_exact": 0.2}
    got, why = _gate(noh, m)
    assert got is ok and words in why, why


# --- the runner's guards, on real runs (a Sod tube of 240 particles, t = 0.02)

TINY_SOD = ["--set", "particles.n=240", "--set", "t_end=0.02", "--set", "output.snapshots=2"]


def _run(cli, tmp_path, *sets):
    res = cli("run", CONFIGS / "sod.yaml", "--scheme", "mpm", "--results", tmp_path, "--json",
              "--quiet", *TINY_SOD, *sets)
    assert res.exit_code == 0, res.output
    return json.loads(res.output.strip().splitlines()[-1])


def test_energy_error_is_the_statistics_series_last_drift(cli, tmp_path):
    """The summary's energy_error is |E_tot - E_0| / |E_0| of statistics.csv's
    first and last rows, and under stability.energy_tol the run is stable."""
    s = _run(cli, tmp_path)
    assert s["status"] == "stable", s["status_reason"]
    st = np.genfromtxt(tmp_path / "runs" / "sod" / "mpm" / s["hash"] / "statistics.csv",
                       delimiter=",", names=True)
    drift = abs(st["E_tot"][-1] - st["E_tot"][0]) / abs(st["E_tot"][0])
    assert s["energy_error"] == pytest.approx(drift, rel=1e-6, abs=1e-15)
    assert 0 < s["energy_error"] < 1e-5
    # docs/metrics.md: N x steps / wall_s, the loop's own time (compile apart)
    assert s["particle_updates_per_s"] == pytest.approx(
        s["n_particles"] * s["steps"] / s["wall_s"], rel=1e-9)
    assert s["steps"] == len(st) - 1 and s["compile_s"] >= 0


def test_energy_tol_ends_the_run_unstable(cli, tmp_path):
    """A drift past stability.energy_tol is an instability, reported with its
    time and the tolerance (the guard no test had triggered)."""
    s = _run(cli, tmp_path, "--set", "stability.energy_tol=1e-12")
    assert s["status"] == "unstable"
    assert "total energy off by" in s["status_reason"], s["status_reason"]
    assert "stability.energy_tol 1e-12" in s["status_reason"]
    assert 0 < s["status_time"] < 0.02 and s["t_reached"] < 0.02


@pytest.mark.parametrize("case,sets,words", [
    # the rarefaction's particles expand past 1.5 x their start
    ("sod.yaml", ["density.h_bound=1.5", "particles.n=240", "t_end=0.05"],
     ("at the H bound", "density.h_bound = 1.5")),
    # Sod's CFL step shrinks a little as the flow speeds up
    ("sod.yaml", ["stability.min_dt_fraction=0.999", "particles.n=240", "t_end=0.05"],
     ("time step collapsed", "of its initial value")),
    ("settling.yaml", ["stability.ke_max=1e-9", "particles.n=200", "neighbours.mpm=20"],
     ("kinetic energy", "above stability.ke_max")),
])
def test_runner_guards_end_runs_unstable(cli, tmp_path, case, sets, words):
    """The solver's and the cases' guards, each pushed past its limit by one
    key: the run ends ``unstable`` with the reason and the time."""
    args = ["run", CONFIGS / case, "--scheme", "mpm", "--results", tmp_path, "--json", "--quiet",
            "--set", "output.snapshots=2"]
    for s in sets:
        args += ["--set", s]
    res = cli(*args)
    assert res.exit_code == 0, res.output
    s = json.loads(res.output.strip().splitlines()[-1])
    assert s["status"] == "unstable", s["status_reason"]
    for w in words:
        assert w in s["status_reason"], s["status_reason"]
    assert s["status_time"] is not None and 0 < s["status_time"] < s["t_end"]
