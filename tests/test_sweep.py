"""Sweeps (docs/outputs.md, "Sweeps"): grids, resume, the index, Dask, bad input, refinement."""

from __future__ import annotations

import json
import subprocess
import sys

import pandas as pd
import pytest

from psph_bench import sweeps as sw
from psph_bench.config import ConfigError
from psph_bench.sweeps import driver, progress, schema
from psph_bench.sweeps import index as sweep_index
from tests.conftest import CONFIGS, REPO

SOD_SMALL = """\
name: {name}
base: {base}
schemes: [mpm]
set: {{t_end: 0.02}}
grid:
  particles.n: {ns}
  neighbours: [5]
"""


def _small_sweep(write_yaml, name="tiny", ns="[100, 120]"):
    return write_yaml(SOD_SMALL.format(name=name, base=CONFIGS / "sod.yaml", ns=ns),
                      f"{name}.yaml")


def _json_out(result) -> dict:
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout.strip().splitlines()[-1])


def _done_dirs(root):
    return sorted(p.parent for p in (root / "runs").glob("*/*/*/DONE"))


def _check_index_agrees(root, name):
    """Every index row is a completed run whose summary says the same; every run is indexed."""
    df = pd.read_csv(root / "sweeps" / name / "index.csv", dtype={"hash": str})
    for row in df.to_dict("records"):
        d = root / row["run_dir"]
        assert (d / "DONE").exists(), row["run_dir"]
        s = json.loads((d / "summary.json").read_text())
        assert s["status"] == row["status"] and s["hash"] == row["hash"] == d.name
        assert s["scheme"] == row["scheme"] and s["config"] == row["config"]
        for k, v in s["swept"].items():
            if k in row and k != "variant":
                assert row[k] == pytest.approx(v)
    assert sorted(root / r for r in df["run_dir"]) == _done_dirs(root)
    return df


# ----------------------------------------------------------------------------
# Pure parts


def test_module_imports_no_numba():
    code = "import sys, psph_bench.sweeps; sys.exit('numba' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], cwd=REPO).returncode == 0


def test_parse_range():
    assert sw.parse_range("10..40:10") == [10, 20, 30, 40]
    assert sw.parse_range("10..45:10") == [10, 20, 30, 40]
    assert sw.parse_range("5..5") == [5]
    logs = sw.parse_range("10..400")
    assert logs[0] == 10 and logs[-1] == 400 and 10 <= len(logs) <= 12
    assert all(isinstance(v, int) for v in logs) and logs == sorted(set(logs))
    assert sw.parse_range("2..5") == [2, 3, 4, 5]  # rounded and deduplicated
    assert len(sw.parse_range("10..400/10")) == 10
    assert set(sw.parse_range("10..400/10")) <= set(sw.parse_range("10..400/19"))
    assert sw.parse_range("0.1..0.3:0.1") == [0.1, 0.2, 0.3]
    cfl = sw.parse_range("0.1..1.5/5")
    assert cfl[0] == 0.1 and cfl[-1] == 1.5 and len(cfl) == 5
    for bad in ("10..5", "..", "10..", "..10", "abc", "1..10", "10..20:0", "10..20:-1",
                "10..20/0", "a..b"):
        with pytest.raises(ConfigError):
            sw.parse_range(bad, minimum=2)


def _rows(statuses: dict, metric: str = "order_parameter_final", values=None, other=10.0):
    values = values or {}
    return [{"neighbours": n, "status": s, metric: values.get(n, other)}
            for n, s in statuses.items()]


def test_stable_range_synthetic():
    st = {10: "unstable", 20: "stable", 30: "stable", 40: "stable", 50: "inaccurate",
          60: "stable", 70: "stable"}
    # settling: the best is the lowest final order parameter
    rows = _rows(st, values={30: 5.0, 60: 6.0})
    assert sw.stable_range(rows) == (20, 40, 30)
    rows = _rows(st, values={30: 7.0, 70: 6.0})
    assert sw.stable_range(rows) == (60, 70, 70)
    # shock tubes: the best is the highest r2(rho); DataFrames work too
    rows = _rows(st, "r2_rho", {20: 0.95, 60: 0.99}, other=0.9)
    assert sw.stable_range(pd.DataFrame(rows)) == (60, 70, 60)
    assert sw.stable_range(_rows({10: "unstable", 20: "infeasible"})) == (None, None, None)
    assert sw.stable_range([]) == (None, None, None)
    # no metric: the middle stable value; unsorted input, a single stable value
    rows = [{"neighbours": n, "status": "stable"} for n in (40, 20, 30)]
    assert sw.stable_range(rows) == (20, 40, 30)
    assert sw.stable_range(_rows({5: "unstable", 6: "stable", 7: "timeout"})) == (6, 6, 6)
    # the open edges' integer midpoints
    assert sw.refinement_candidates(_rows({10: "unstable", 20: "stable", 30: "stable",
                                           31: "unstable"})) == [15]
    assert sw.refinement_candidates(_rows({10: "unstable", 11: "stable"})) == []


# ----------------------------------------------------------------------------
# Specifications (nothing runs)


def test_command_line_neighbour_sweep_expands_settling_over_every_scheme():
    from psph_bench.schemes import SCHEMES

    s = sw.load_sweep(None, "10..400")
    pts = sw.expand(s)
    counts = sw.parse_range("10..400")
    assert {p.cfg["_name"] for p in pts} == {"settling"}
    assert {p.scheme for p in pts} == set(SCHEMES)
    psph = [p for p in pts if p.scheme == "psph"]
    assert {p.swept["variant"] for p in psph} == {"support", "spacing"}
    assert len(pts) == len(counts) * (len(SCHEMES) + 1)
    for p in psph:
        assert p.cfg["psph"]["eps_unit"] == p.swept["variant"]
        assert p.cfg["neighbours"]["psph"] == p.swept["neighbours"]
        assert p.cfg["_swept"] == p.swept
    assert s.name == "settling_neighbours_10-400"
    case = sw.load_sweep(CONFIGS / "sod.yaml", "4..6", overrides=["particles.n=100"])
    assert case.name.startswith("sod_neighbours_4-6_set-")
    cpts = sw.expand(case)
    assert {p.cfg["particles"]["n"] for p in cpts} == {100}
    assert len(cpts) == 3 * 3


def test_sweep_configs_expand():
    specs = {p.stem: sw.load_sweep(p) for p in sorted((CONFIGS / "sweeps").glob("*.yaml"))}
    assert {"neighbours", "neighbours_fine", "tradeoff", "extremes"} <= set(specs)
    coarse = sw.expand(specs["neighbours"])
    counts = sorted({p.swept["neighbours"] for p in coarse})
    assert counts[0] == 10 and counts[-1] == 400 and 8 <= len(counts) <= 12
    fine = sw.expand(specs["neighbours_fine"])
    assert set(counts) < {p.swept["neighbours"] for p in fine}
    assert specs["neighbours_fine"].parts[0].refine == "neighbours"
    trade = sw.expand(specs["tradeoff"])
    assert {p.cfg["_name"] for p in trade} == {"sod", "blast"}
    ns = sorted({p.swept["particles.n"] for p in trade})
    assert len(ns) >= 5 and ns[0] == 100 and ns[-1] == 3200
    for scheme in ("mpm", "gsph", "psph"):
        assert len({p.swept["neighbours"] for p in trade if p.scheme == scheme}) == 2
    ext = sw.expand(specs["extremes"])
    parts = {p.part for p in ext}
    assert parts == {"neighbours_1d", "cfl", "pressure_ratio", "toro123"}
    ratio = [p for p in ext if p.part == "pressure_ratio"]
    assert min(p.swept["pressure_ratio"] for p in ratio) == 10
    assert max(p.swept["pressure_ratio"] for p in ratio) == 1e10
    for p in ratio:
        assert p.cfg["left"]["p"] / p.cfg["right"]["p"] == pytest.approx(p.swept["pressure_ratio"])
    toro = [p for p in ext if p.part == "toro123"][0].cfg
    assert (toro["left"]["u"], toro["right"]["u"], toro["left"]["p"]) == (-2.0, 2.0, 0.4)
    cfl = sorted({p.swept["time.cfl"] for p in ext if p.part == "cfl"})
    assert cfl[0] == 0.1 and cfl[-1] == 1.5
    nb = sorted({p.swept["neighbours"] for p in ext if p.part == "neighbours_1d"})
    assert nb[0] == 2 and nb[-1] == 64


BAD_YAML = {
    "empty_grid": "grid:\n  neighbours: []\n",
    "no_axes": "grid: {}\n",
    "unknown_key": "grid:\n  particles.nn: [100, 200]\n",
    "unknown_section": "grid:\n  foo.bar: [1]\n",
    "bad_later_point": "grid:\n  t_end: [0.02, -1.0]\n",
    "inverted_range": "grid:\n  neighbours: '10..5'\n",
    "wrong_case_key": "grid:\n  box: [[1.0, 0.6]]\n",
    "variant_overlaps_grid": ("grid:\n  mpm.alpha: [0.5, 1.0]\n"
                              "variants:\n  mpm: [{mpm.alpha: 2.0}]\n"),
    "unknown_top_key": "grid:\n  neighbours: [5]\ngrids: {}\n",
    "refine_named": "grid:\n  r: {a: {right.p: 0.01}}\nrefine: r\n",
}


@pytest.mark.parametrize("case", sorted(BAD_YAML))
def test_bad_sweep_yaml_exits_2_and_writes_nothing(case, cli, write_yaml, tmp_path):
    text = f"name: bad\nbase: {CONFIGS / 'sod.yaml'}\nschemes: [mpm]\n" + BAD_YAML[case]
    spec = write_yaml(text, "bad.yaml")
    root = tmp_path / "res"
    r = cli("sweep", spec, "--results", root, "--quiet")
    assert r.exit_code == 2, r.output
    assert "error:" in r.output and "Traceback" not in r.output
    assert not root.exists()  # not even the results root (#13: nothing written on bad input)


@pytest.mark.parametrize("args", [
    ["--neighbours", "10..5"], ["--neighbours", ".."], ["--neighbours", "1..10"],
    ["--neighbours", "ten..20"], ["--neighbours", "10..20:0"],
    [str(CONFIGS / "sod.yaml")],                                # a case file needs --neighbours
    [str(CONFIGS / "sod.yaml"), "--neighbours", "4..6", "--set", "neighbours.mpm=5"],
    ["--neighbours", "10..20", "--scheme", "nope"],
    ["--neighbours", "10..20", "--set", "particles.nn=3"],
    ["--neighbours", "10..20", "--workers", "0"],
])
def test_bad_command_line_exits_2_and_writes_nothing(args, cli, tmp_path):
    root = tmp_path / "res"
    r = cli("sweep", *args, "--results", root, "--quiet")
    assert r.exit_code == 2, r.output
    assert "error:" in r.output and "Traceback" not in r.output
    assert not root.exists()  # not even the results root (#13: nothing written on bad input)


@pytest.mark.parametrize("text", ["10..5", "ten..20", "10..20:0", "10..20/0", "10"])
def test_bad_neighbour_range_names_the_accepted_forms(text, cli, tmp_path):
    r = cli("sweep", "--neighbours", text, "--results", tmp_path / "res", "--quiet")
    assert r.exit_code == 2 and "--neighbours" in r.output, r.output
    assert "A..B, A..B:STEP or A..B/N" in r.output


def test_unreachable_scheduler_exits_2(cli, write_yaml, tmp_path):
    root = tmp_path / "res"
    r = cli("sweep", _small_sweep(write_yaml), "--scheduler", "tcp://127.0.0.1:1",
            "--results", root, "--quiet")
    assert r.exit_code == 2, r.output
    assert "cannot reach Dask scheduler at tcp://127.0.0.1:1" in r.output
    assert not root.exists()


# ----------------------------------------------------------------------------
# Refinement (fake completed runs: an oracle decides each count's status)


def _fake_done(point, status: str, order_final: float) -> None:
    d = point.run_dir
    d.mkdir(parents=True, exist_ok=True)
    summary = {"case": "settling", "config": point.cfg["_name"], "scheme": point.scheme,
               "status": status, "status_reason": "oracle", "status_time": None,
               "run_dir": str(d), "hash": d.name, "code_version": "test",
               "order_parameter": {"initial": 30.0, "final": order_final},
               "swept": point.cfg["_swept"], "steps": 1, "wall_s": 0.0}
    (d / "summary.json").write_text(json.dumps(summary))
    (d / "DONE").write_text("{}\n")


def test_refinement_bisects_both_edges_to_adjacent_counts(write_yaml, tmp_path):
    spec = write_yaml(f"name: ref\nbase: {CONFIGS / 'settling.yaml'}\nschemes: [mpm, gsph]\n"
                      "grid:\n  neighbours: [4, 16, 64]\nrefine: neighbours\n", "ref.yaml")
    edges = {"mpm": (7, 23), "gsph": (16, 40)}

    def oracle(p):
        lo, hi = edges[p.scheme]
        n = p.swept["neighbours"]
        return ("stable" if lo <= n <= hi else "unstable"), abs(n - 15) + 1.0

    sweep = sw.load_sweep(spec)
    root = tmp_path / "res"
    root.mkdir()
    state = sweep_index.SweepState(sweep, root, sw.expand(sweep, root))
    for p in state.points:
        _fake_done(p, *oracle(p))
        state.finish(p.run_dir, json.loads((p.run_dir / "summary.json").read_text()))
    registry = set(schema.schemes_registry())
    rounds = 0
    while True:
        needed = driver._refine_round(state, sweep, registry, None)
        if not needed:
            break
        rounds += 1
        assert len(needed) <= 4  # at most two edges per scheme per round
        for p in needed:
            assert not p.run_dir.exists() and p.refined
            _fake_done(p, *oracle(p))
            state.finish(p.run_dir, json.loads((p.run_dir / "summary.json").read_text()))
    assert rounds <= 6
    df = sw.collect(spec, root)
    assert set(df.columns) >= {"neighbours", "refined", "status", "run_dir", "hash"}
    for scheme, (lo, hi) in edges.items():
        rows = df[df.scheme == scheme]
        assert sw.stable_range(rows) == (lo, hi, 16)
        tested = set(rows.neighbours)
        assert {lo - 1, lo, hi, hi + 1} <= tested  # the edges are exact, not the grid's
        refined = rows[rows.refined].neighbours
        assert 0 < len(refined) <= 12 and set(refined).isdisjoint({4, 16, 64})
        assert set(rows[~rows.refined].neighbours) == {4, 16, 64}
    # everything is done: a real sweep call runs nothing and says complete
    out = sw.run_sweep(spec, root=root, quiet=True)
    assert out["ran"] == 0 and out["failed"] == 0 and out["complete"]
    assert out["skipped"] == out["runs"] == len(df) and out["refined"] == int(df.refined.sum())
    info = json.loads((root / "sweeps" / "ref" / "sweep.json").read_text())
    assert info["complete"] and info["done"] == info["expected"] == len(df)
    # --scheme runs only that scheme; the index still covers the sweep, and says
    # it is incomplete while another scheme's run is missing
    gone = root / df[(df.scheme == "gsph") & ~df.refined].run_dir.iloc[0]
    (gone / "DONE").unlink()
    out = sw.run_sweep(spec, schemes=["mpm"], root=root, quiet=True)
    n_mpm = int((df.scheme == "mpm").sum())
    assert (out["runs"], out["ran"], out["skipped"]) == (n_mpm, 0, n_mpm)
    assert not out["complete"]
    index = pd.read_csv(root / "sweeps" / "ref" / "index.csv", dtype={"hash": str})
    assert set(index.scheme) == {"mpm", "gsph"} and str(gone.relative_to(root)) not in set(
        index.run_dir)


# ----------------------------------------------------------------------------
# Real runs: the local pool, resume, interrupts, Dask


def test_local_pool_sweep_index_and_resume(cli, write_yaml, tmp_path):
    spec = _small_sweep(write_yaml, ns="[100, 110, 120]")
    root = tmp_path / "res"
    out = _json_out(cli("sweep", spec, "--results", root, "--workers", "2", "--json", "--quiet"))
    assert (out["runs"], out["ran"], out["skipped"], out["failed"]) == (3, 3, 0, 0)
    assert out["index"] == str(root / "sweeps" / "tiny" / "index.csv")
    df = _check_index_agrees(root, "tiny")
    assert sorted(df["particles.n"]) == [100, 110, 120] and set(df.neighbours) == {5}
    assert list(df.columns[:5]) == ["config", "scheme", "variant", "particles.n", "neighbours"]
    for col in ("status", "status_reason", "l1_rho", "r2_rho", "wall_s", "compile_s", "steps",
                "n_particles", "neighbours_mean", "code_version"):
        assert col in df.columns, col
    assert json.loads((root / "sweeps" / "tiny" / "sweep.json").read_text())["complete"]

    # simulate an interrupted run: one directory loses DONE; the rerun redoes only it
    dirs = _done_dirs(root)
    (dirs[0] / "DONE").unlink()
    stamps = {d: (d / "DONE").stat().st_mtime_ns for d in dirs[1:]}
    out = _json_out(cli("sweep", spec, "--results", root, "--workers", "2", "--json", "--quiet"))
    assert (out["runs"], out["ran"], out["skipped"], out["failed"]) == (3, 1, 2, 0)
    assert {d: (d / "DONE").stat().st_mtime_ns for d in dirs[1:]} == stamps
    assert (dirs[0] / "DONE").exists()
    _check_index_agrees(root, "tiny")


def test_a_scheme_subset_says_what_is_left_of_the_sweep(cli, write_yaml, tmp_path):
    """psph sweep --scheme runs that scheme's share: the sweep stays incomplete,
    and the line (and the JSON's expected/pending) says the rest is the other
    schemes', not a failure."""
    spec = write_yaml(SOD_SMALL.replace("schemes: [mpm]", "schemes: [mpm, gsph]").format(
        name="two", base=CONFIGS / "sod.yaml", ns="[100]"), "two.yaml")
    root = tmp_path / "res"
    res = cli("sweep", spec, "--scheme", "mpm", "--results", root, "--workers", "1", "--quiet")
    assert res.exit_code == 0, res.output
    assert ("(INCOMPLETE: 1 of its 2 runs not done, those of the schemes --scheme did not "
            "pick): 1 runs, 1 ran") in res.stdout
    out = _json_out(cli("sweep", spec, "--results", root, "--workers", "1", "--json", "--quiet"))
    assert out["complete"] and (out["expected"], out["pending"], out["ran"]) == (2, 0, 1)


def test_a_second_interrupt_during_the_abort_leaves_a_clean_abort():
    """Ctrl-C twice (or `timeout -s INT`, which signals the process and its
    group) cut the first abort short after its pool's shutdown; the sweep's
    own abort then met the shut-down pool, whose _processes is None: an
    AttributeError traceback instead of exit 130 and an index marked
    interrupted. The pool is let go first now, and a later abort is a no-op."""
    import concurrent.futures as cf
    import multiprocessing
    import time

    from psph_bench.sweeps import execute

    local = execute._Local(1)
    local.pool = cf.ProcessPoolExecutor(max_workers=1,
                                        mp_context=multiprocessing.get_context("spawn"))
    fut = local.pool.submit(time.sleep, 30)
    procs = []
    while not procs:  # the worker is up
        procs = list((local.pool._processes or {}).values())
        time.sleep(0.05)
    local.pool.shutdown(wait=False, cancel_futures=True)  # the cut-short abort's first step
    assert local.pool._processes is None
    try:
        local.abort([fut])  # the sweep's own abort: no AttributeError
        assert local.pool is None
        local.abort([fut])  # ... and the executor's __exit__ after it
    finally:
        for p in procs:
            p.terminate()
            p.join(timeout=5)


def test_interrupt_leaves_an_index_of_finished_runs_only(write_yaml, tmp_path, monkeypatch):
    spec = _small_sweep(write_yaml, name="cut", ns="[100, 110, 120]")
    root = tmp_path / "res"
    original = progress.RunsProgress.finished

    def finished_then_ctrl_c(self, label, status, note=""):
        original(self, label, status, note)
        raise KeyboardInterrupt

    monkeypatch.setattr(progress.RunsProgress, "finished", finished_then_ctrl_c)
    with pytest.raises(KeyboardInterrupt):
        sw.run_sweep(spec, workers=1, root=root, quiet=True)
    info = json.loads((root / "sweeps" / "cut" / "sweep.json").read_text())
    assert not info["complete"] and info["interrupted"]
    df = _check_index_agrees(root, "cut")  # only finished runs, each with DONE
    n_done = len(_done_dirs(root))
    assert 1 <= len(df) == n_done == info["done"] < 3
    monkeypatch.undo()
    out = sw.run_sweep(spec, workers=2, root=root, quiet=True)
    assert (out["ran"], out["skipped"], out["failed"]) == (3 - n_done, n_done, 0)
    assert out["complete"]
    assert len(_check_index_agrees(root, "cut")) == 3


def test_dask_local_cluster_runs_the_sweep(write_yaml, tmp_path):
    distributed = pytest.importorskip("distributed")
    spec = _small_sweep(write_yaml, name="dask", ns="[100, 120]")
    root = tmp_path / "res"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        out = sw.run_sweep(spec, scheduler=cluster.scheduler_address, root=root, quiet=True)
        assert (out["runs"], out["ran"], out["skipped"], out["failed"]) == (2, 2, 0, 0)
        again = sw.run_sweep(spec, scheduler=cluster.scheduler_address, root=root, quiet=True)
        assert (again["ran"], again["skipped"]) == (0, 2)
    df = _check_index_agrees(root, "dask")
    assert sorted(df["particles.n"]) == [100, 120] and out["complete"]
    logs = [(root / r / "log.txt").exists() for r in df.run_dir]
    assert all(logs)


def test_undefined_metric_in_a_real_sweep_is_an_empty_cell(cli, write_yaml, tmp_path):
    """A stationary contact (p_L = p_R) leaves r2(u) undefined: the sweep finishes (#13)."""
    spec = _small_sweep(write_yaml, name="still", ns="[100]")
    root = tmp_path / "res"
    r = cli("sweep", spec, "--set", "right.p=1.0", "--results", root, "--workers", "1", "--json")
    out = _json_out(r)
    assert (out["ran"], out["failed"]) == (1, 0) and out["complete"]
    df = pd.read_csv(out["index"], dtype={"hash": str})
    run = json.loads((root / df.run_dir[0] / "summary.json").read_text())
    assert run["metrics"]["r2_u"] is None and pd.isna(df.r2_u[0])
    assert "start sod/mpm" in r.stderr and "1/1 sod/mpm" in r.stderr
