"""Run directories: DONE last, reuse, --force, atomic files, interrupted runs."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from psph_bench import config
from psph_bench.runner import run_dir_for, run_one
from tests.conftest import CONFIGS

SMALL = ["particles.n=120", "t_end=0.03"]


def test_run_writes_complete_directory(tmp_path):
    cfg = config.load(CONFIGS / "sod.yaml", SMALL)
    s = run_one(cfg, "mpm", tmp_path)
    d = tmp_path / "runs" / "sod" / "mpm" / s["hash"]
    for name in ("config.resolved.yaml", "statistics.csv", "log.txt", "summary.json", "DONE",
                 "snapshot_0000.hdf5", "snapshot_0001.hdf5"):
        assert (d / name).exists(), name
    assert not list(d.glob(".*.tmp*"))
    done = json.loads((d / "DONE").read_text())
    assert done["status"] == s["status"] and done["code_version"] == s["code_version"]
    for key in ("case", "scheme", "status", "run_dir", "n_particles", "neighbours_target",
                "neighbours_mean", "steps", "t_end", "neighbours_spread", "wall_s",
                "compile_s", "particle_updates_per_s", "status_reason", "code_version"):
        assert key in s, key
    for key in ("l1_rho", "l1_u", "l1_p", "l1_e", "r2_rho", "r2_u", "w_rt_rho", "w_cd_rho",
                "w_sw_rho", "w_rt_u", "w_cd_u", "w_sw_u", "precursor"):
        assert key in s["metrics"], key
    resolved = config.yaml.safe_load((d / "config.resolved.yaml").read_text())
    assert resolved["particles"]["n"] == 120 and resolved["schemes"] == ["mpm"]
    stats = np.genfromtxt(d / "statistics.csv", delimiter=",", names=True)
    assert stats["t"][-1] == pytest.approx(0.03, abs=0, rel=1e-12)  # lands on t_end


def test_done_run_is_reused_and_force_reruns(tmp_path):
    cfg = config.load(CONFIGS / "sod.yaml", SMALL)
    first = run_one(cfg, "mpm", tmp_path)
    again = run_one(cfg, "mpm", tmp_path)
    assert again.get("reused") and again["hash"] == first["hash"]
    forced = run_one(cfg, "mpm", tmp_path, force=True)
    assert not forced.get("reused")


def test_incomplete_directory_is_redone(tmp_path):
    cfg = config.load(CONFIGS / "sod.yaml", SMALL)
    run_dir, _ = run_dir_for(cfg, "mpm", tmp_path)
    run_dir.mkdir(parents=True)
    (run_dir / "snapshot_0000.hdf5").write_bytes(b"half written")
    s = run_one(cfg, "mpm", tmp_path)
    assert not s.get("reused") and (run_dir / "DONE").exists()


@pytest.mark.parametrize("damage", [b'{"case": "riemann", "sta', b"", b"\xff\xfe", b"[1, 2]"])
def test_done_run_with_a_damaged_summary_is_redone(tmp_path, damage):
    """DONE with a truncated, empty, undecodable or non-mapping summary.json
    is an incomplete run (redone), not a traceback from load_summary."""
    cfg = config.load(CONFIGS / "sod.yaml", SMALL)
    first = run_one(cfg, "mpm", tmp_path)
    run_dir, _ = run_dir_for(cfg, "mpm", tmp_path)
    (run_dir / "summary.json").write_bytes(damage)
    again = run_one(cfg, "mpm", tmp_path)
    assert not again.get("reused") and again["hash"] == first["hash"]
    assert json.loads((run_dir / "summary.json").read_text())["status"] == first["status"]


def test_interrupted_run_leaves_no_done(tmp_path, monkeypatch):
    from psph_bench import solver

    cfg = config.load(CONFIGS / "sod.yaml", SMALL)
    calls = {"n": 0}
    real = solver.Simulation.step

    def boom(self, t_stop):
        calls["n"] += 1
        if calls["n"] > 5:
            raise KeyboardInterrupt
        return real(self, t_stop)

    monkeypatch.setattr(solver.Simulation, "step", boom)
    with pytest.raises(KeyboardInterrupt):
        run_one(cfg, "mpm", tmp_path)
    run_dir, _ = run_dir_for(cfg, "mpm", tmp_path)
    assert not (run_dir / "DONE").exists() and not (run_dir / "summary.json").exists()
    monkeypatch.undo()
    assert not run_one(cfg, "mpm", tmp_path).get("reused")


def test_cli_run_json(cli, tmp_path):
    res = cli("run", CONFIGS / "sod.yaml", "--scheme", "mpm", "--set", "particles.n=100",
              "--set", "t_end=0.02", "--results", tmp_path, "--json", "--quiet")
    assert res.exit_code == 0, res.output
    out = json.loads(res.output.strip().splitlines()[-1])
    assert out["scheme"] == "mpm" and out["status"] in ("stable", "inaccurate")


def test_fixed_dt_above_limit_is_infeasible(tmp_path):
    cfg = config.load(CONFIGS / "sod.yaml", SMALL + ["time.dt=0.01"])
    s = run_one(cfg, "mpm", tmp_path)
    assert s["status"] == "infeasible" and "exceeds the stability limit" in s["status_reason"]


def test_waves_reaching_walls_infeasible(tmp_path):
    cfg = config.load(CONFIGS / "sod.yaml", ["particles.n=100", "t_end=0.5"])
    s = run_one(cfg, "mpm", tmp_path)
    assert s["status"] == "infeasible" and "wall" in s["status_reason"]


def test_set_up_failure_reports_the_particles_made(tmp_path):
    """P-SPH refusing Noh's lattice at 3 neighbours fails in the solver's set-up,
    after the case made its 4421 particles (the disc holds more than the 4418
    asked): the summary counts those, not particles.n."""
    cfg = config.load(CONFIGS / "noh.yaml", ["neighbours.psph=3"])
    s = run_one(cfg, "psph", tmp_path)
    assert s["status"] == "infeasible" and s["steps"] == 0, s["status_reason"]
    assert cfg["particles"]["n"] == 4418 and s["n_particles"] == 4421


def test_timeout_guard(tmp_path):
    cfg = config.load(CONFIGS / "sod.yaml", ["particles.n=100", "run.max_wall_s=0.001"])
    s = run_one(cfg, "mpm", tmp_path)
    assert s["status"] == "timeout" and "max_wall_s" in s["status_reason"]
    # The configured guard, never what setup left of it (it read "-0.345968 s").
    assert "run.max_wall_s = 0.001 s" in s["status_reason"], s["status_reason"]
    assert " -" not in s["status_reason"]


def test_compile_timer_counts_nested_compiles_once():
    """A function compiles its callees inside its own compile; the timer
    counts that time once, so it never exceeds the wall time around the call."""
    import time

    from numba import njit

    from psph_bench.runner import compile_timer

    @njit
    def inner(x):
        return x * 2.0

    @njit
    def middle(x):
        return inner(x) + 1.0

    @njit
    def outer(x):
        return middle(x) - 0.5

    with compile_timer() as acc:
        t0 = time.perf_counter()
        outer(1.0)
        wall = time.perf_counter() - t0
    assert 0.0 < acc[0] <= wall


@pytest.mark.slow
def test_cold_run_keeps_compile_out_of_the_loop_time(tmp_path):
    """A run with an empty numba cache compiles everything it calls: its loop
    time stays positive and loop + compile fit inside the run's total (a
    compile between the compile-counter reading and the loop clock's start
    once made a cold Sod run's loop time -0.08 s)."""
    import subprocess
    import sys
    from pathlib import Path

    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    out = subprocess.run(
        [str(Path(sys.executable).parent / "psph"), "run", str(CONFIGS / "sod.yaml"), "--scheme", "mpm",
         "--set", "particles.n=200", "--results", str(tmp_path / "r"), "--json", "--quiet"],
        env=env, capture_output=True, text=True, check=True)
    s = json.loads(out.stdout.strip().splitlines()[-1])
    assert s["compile_s"] > 1.0  # it really compiled
    assert 0.0 < s["wall_s"] and s["wall_s"] + s["compile_s"] <= s["total_s"]


@pytest.mark.parametrize("from_step, status", [(0, "infeasible"), (3, "unstable")])
def test_a_step_that_does_not_advance_t_ends_the_run(tmp_path, monkeypatch, from_step, status):
    """A time step of 0 repeats forever, and the collapse test (dt below a
    fraction of the first dt) is blind when the first step is already 0:
    such a run sat at 0.0 % until its wall-clock guard."""
    from psph_bench.solver import Simulation

    real = Simulation.timestep

    def stalled(self):
        dt, which = real(self)
        return (0.0, "force") if self.step_count >= from_step else (dt, which)

    monkeypatch.setattr(Simulation, "timestep", stalled)
    s = run_one(config.load(CONFIGS / "sod.yaml", SMALL), "mpm", tmp_path)
    assert s["status"] == status and s["steps"] == from_step, s["status_reason"]
    assert "does not advance" in s["status_reason"]


def test_force_limit_of_an_acceleration_whose_square_overflows():
    """|a| = 1.4e200 squared is inf: the limit read 0 and stepped by 0."""
    from psph_bench.solver import _dt_limits

    H = np.array([0.2, 0.2])
    vsig = np.ones(2)
    a = np.array([[1e200, 1e200], [3.0, 4.0]])
    _, dt_force = _dt_limits(H, vsig, a, 0.3, 0.25)
    assert dt_force == pytest.approx(0.25 * np.sqrt(0.1 / (np.sqrt(2) * 1e200)), rel=1e-14)
    _, dt_small = _dt_limits(H[1:], vsig[1:], a[1:], 0.3, 0.25)
    assert dt_small == 0.25 * np.sqrt(0.1 / 5.0)  # the ordinary path, bit for bit


def test_states_the_exact_solver_cannot_solve_are_infeasible(tmp_path):
    """gamma = 1 + 1e-10 left the star-state iteration unconverged: a
    RuntimeError (exit 1) and a run directory without DONE. Like vacuum, it
    leaves nothing to score against."""
    cfg = config.load(CONFIGS / "sod.yaml", SMALL + ["gamma=1.0000000001"])
    s = run_one(cfg, "mpm", tmp_path)
    assert s["status"] == "infeasible" and s["steps"] == 0
    assert "no exact solution" in s["status_reason"] and "1.0000000001" in s["status_reason"]
