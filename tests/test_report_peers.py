"""The parity study reads PySPH's figures from ``make peers`` runs, never
silently from the typed-in record (issue 16, item 3)."""

from __future__ import annotations

import json
import shutil
from types import SimpleNamespace

import numpy as np
import pytest

from psph_bench.report.analysis import median_interval
from psph_bench.report.studies import parity_pysph
from tests.conftest import REPO

PEERS = REPO / "results" / "peers"


def _tree(tmp_path):
    root = tmp_path / "results"
    shutil.copytree(PEERS, root / "peers")
    return root


def test_peer_columns_come_from_the_scored_runs(tmp_path):
    root = _tree(tmp_path)
    runs = parity_pysph._peer_runs(root)
    score = json.loads((root / "peers/pysph/sod/mpm/score.json").read_text())
    assert runs[("sod", "mpm")]["l1_rho"] == score["metrics"]["l1_rho"]
    # PySPH's own MPM at its fixed dt = 1e-4 is the figure the issue quotes (2.38e-3).
    assert f"{runs[('sod', 'mpm')]['l1_rho']:.3g}" == "0.00238"
    assert f"{runs[('sod', 'mpm_dt1e-5')]['l1_rho']:.3g}" == "0.00258"


def test_throughput_table_from_the_pairs_or_says_how_to_get_it(tmp_path):
    x = parity_pysph.extra_peer_throughput(SimpleNamespace(root=_tree(tmp_path)))
    t = json.loads((PEERS / "throughput" / "throughput.json").read_text())
    assert list(x.df["ratio (suite / PySPH)"]) == [p["ratio"] for p in t["pairs"]]
    assert "Median ratio" in x.notes[0]
    empty = parity_pysph.extra_peer_throughput(SimpleNamespace(root=tmp_path / "none"))
    assert "make peers" in empty.notes[0] and empty.df.iloc[0].isna().all()
    assert parity_pysph._peer_runs(tmp_path / "none") == {}


def test_2d_throughput_table_from_the_pairs_or_says_how_to_get_it(tmp_path):
    """The 2D pairs' table carries each scheme's median ratio per suite
    setting with its verdict against the 5x bar, from throughput_2d's files."""
    root = tmp_path / "results"
    base = root / "peers" / "throughput_2d" / "mpm"
    base.mkdir(parents=True)
    t = {"scheme": "mpm", "pairs": [{"ratio": {"default": 6.0, "gaussian": 4.5}}],
         "median_ratio": {"default": 6.0, "gaussian": 4.5},
         "us_per_particle_step": {"pysph": 12.0, "suite": {"default": 2.0, "gaussian": 2.67}},
         "neighbours": {"pysph": {"volume": 40.7, "within": 38.2, "kernel_gamma": 3.0},
                        "suite": {"default": 39.5, "gaussian": 39.0}},
         "list_entries_per_particle": {"default": 52.0, "gaussian": 51.0},
         "suite_config": "configs/kelvin_helmholtz.yaml",
         "suite_set": {"default": ["particles.n=40000"], "gaussian": ["kernel=gaussian"]},
         "pysph_command": "python -m x", "version": "1.0b2",
         "n_particles": {"suite": 40000, "pysph": 40000},
         "steps": {"suite": {"default": 14, "gaussian": 14}, "pysph": 12}, "threads": 1}
    (base / "throughput.json").write_text(json.dumps(t))
    (base / "DONE").write_text("{}")
    x = parity_pysph.extra_peer_throughput_2d(SimpleNamespace(root=root))
    assert list(x.df["ratio (suite / PySPH)"]) == [6.0, 4.5]
    assert list(x.df["ratio >= 5"]) == ["met", "missed"]
    assert list(x.df["each pair's ratio"]) == ["6", "4.5"]
    assert list(x.df["median's interval (coverage)"]) == ["[6, 6] (0 %)", "[4.5, 4.5] (0 %)"]
    assert "MPM 6x [6, 6]: met" in x.verdict
    # the same pair as time to the same simulated time: 6 x (12 PySPH steps / 14 suite steps)
    assert list(x.df["wall-time ratio to the same t (median, interval)"]) == [
        "5.14 [5.14, 5.14]", "3.86 [3.86, 3.86]"]
    assert "where the suite takes 14 steps to PySPH's 12, 5.14x [5.14, 5.14]" in x.verdict
    (base / "DONE").unlink()  # unfinished: not shown
    empty = parity_pysph.extra_peer_throughput_2d(SimpleNamespace(root=root))
    assert "make peers" in empty.notes[0] and empty.df.iloc[0].isna().all()


def test_median_interval_is_the_order_statistic_interval_of_binomial_coverage():
    """For n values the interval is [x_(k), x_(n+1-k)] with the largest k of
    coverage 1 - 2 P(Binomial(n, 1/2) < k) >= the asked coverage: the whole
    range for n = 5 (1 - 2/32), the 3rd to 9th of 11, the 4th to 12th of 15."""
    five = [7.14, 4.56, 4.25, 5.77, 7.83]
    assert median_interval(five) == (4.25, 7.83, 1 - 2 / 32)
    lo, hi, c = median_interval(range(11))
    assert (lo, hi) == (2, 8) and c == pytest.approx(1 - 2 * (1 + 11 + 55) / 2 ** 11)
    lo, hi, c = median_interval(range(15))
    assert (lo, hi) == (3, 11) and c == pytest.approx(1 - 2 * (1 + 15 + 105 + 455) / 2 ** 15)
    assert median_interval([3.0, 1.0, 2.0]) == (1.0, 3.0, 0.75)  # short of 90 %: the range
    # Coverage by simulation: the interval holds the true median about that often.
    rng = np.random.default_rng(3)
    draws = rng.lognormal(size=(4000, 11))
    hits = [lo <= 1.0 <= hi for lo, hi, _ in map(median_interval, draws)]  # lognormal's median 1
    assert np.mean(hits) == pytest.approx(median_interval(range(11))[2], abs=0.015)
    with pytest.raises(ValueError):
        median_interval([])


def test_speed_verdict_reads_the_whole_interval():
    assert parity_pysph.speed_verdict(5.8, 5.03, 8.47) == "met"
    assert parity_pysph.speed_verdict(4.0, 2.97, 4.99) == "missed"
    assert parity_pysph.speed_verdict(5.77, 4.25, 7.83).startswith("not resolved (the median met")
    assert parity_pysph.speed_verdict(4.9, 4.25, 7.83).startswith("not resolved (the median missed")


def _peer_run(root, case, setting, status="done", metrics=None, reason=None):
    rd = root / "peers" / "pysph" / case / setting
    rd.mkdir(parents=True)
    rec = {"code": "pysph", "case": case, "scheme": setting.split("_")[0], "setting": setting,
           "status": status, "metrics": metrics, "n_particles": 10000, "wall_s": 83.0}
    if reason:
        rec["reason"] = reason
    (rd / "score.json").write_text(json.dumps(rec))
    (rd / "DONE").write_text("{}")


def test_scene_rows_of_pysph_runs_beside_the_quoted_anchor(tmp_path):
    """Noh's study shows PySPH's own example as scored rows (a failed run says
    why) and puts the measured values beside the quoted anchor they repeat."""
    from psph_bench.report import scene_peers
    from psph_bench.report.studies import scenes

    root = tmp_path / "results"
    m = {"plateau_rho": 14.21, "centre_min_rho": 7.70, "l1_rho_preshock": 0.025,
         "shock_radius": 0.215}
    _peer_run(root, "noh", "mpm_dt1e-3", metrics=m)
    _peer_run(root, "noh", "gsph", status="failed", reason="nan in rho")
    recs, lines = scene_peers.peer_rows(scenes.SCENES["noh"], scene_peers.peer_results(root), root)
    by = {r["setting"]: r for r in recs}
    mpm = next(r for k, r in by.items() if k.startswith("PySPH MPM"))
    assert mpm["plateau ρ"] == 14.21 and mpm["N"] == 10000 and mpm["status"] == "peer run"
    gsph = next(r for k, r in by.items() if k.startswith("PySPH GSPH"))
    assert gsph["status"] == "peer run failed" and "nan in rho" in gsph["verdict"]
    (line,) = lines
    assert "plateau ρ 14.21 (quoted 14.6)" in line and "make peers" in line
    none = tmp_path / "no"
    assert scene_peers.peer_rows(scenes.SCENES["noh"], scene_peers.peer_results(none), none) == ([], [])


def test_scene_row_without_an_anchor_says_its_score_notes(tmp_path):
    """A peer row no anchor repeats (Taylor-Green's WCSPH) gets a line of its
    score's notes, after the anchor's line, so an empty cell (a vortex lost,
    no decay rate) says why; the routine notes are left out."""
    import json

    from psph_bench.report import scene_peers
    from psph_bench.report.studies import scenes

    root = tmp_path / "results"
    lost = "the amplitude is 0.00218 U at t = 2, below the decay fit's floor"
    for setting, notes in (("edac", ["one snapshot"]),
                           ("wcsph", ["the file states no box: checked", "one snapshot", lost])):
        _peer_run(root, "tg", setting, metrics={"decay_rate_error": 0.0127, "l1_u": 0.0138})
        f = root / "peers" / "pysph" / "tg" / setting / "score.json"
        rec = json.loads(f.read_text())
        f.write_text(json.dumps({**rec, "score": {"notes": notes}}))
    recs, lines = scene_peers.peer_rows(scenes.SCENES["taylor_green"],
                                        scene_peers.peer_results(root), root)
    assert len(recs) == 2 and len(lines) == 2
    assert lines[0].startswith("PySPH EDAC") and "The score notes: one snapshot." in lines[0]
    assert lines[1].startswith("PySPH WCSPH") and lines[1].endswith(
        "the score notes: one snapshot; " + lost + ".")


def test_paired_2d_timing_runs_pysphs_example_as_it_ships(monkeypatch, tmp_path):
    """The 2D throughput pairs time PySPH's KH example itself (python -m, at its
    own resolution), not the suite's wrapper script that the scene runs use
    (which asks for --nx or --ic, and refused the pairs' command once)."""
    import subprocess

    from psph_bench.peers import codes, paired

    seen = []

    def fake_run(cmd, **kw):
        seen.append(cmd)
        return subprocess.CompletedProcess(cmd, 1, "", "stop here")

    monkeypatch.setattr(paired.subprocess, "run", fake_run)
    env = codes.Env(python="/nonexistent/python", version="1.0b2")
    with pytest.raises(RuntimeError, match="stop here"):
        paired.run_throughput_2d(env, tmp_path, "gsph", pairs=1, log=lambda *a: None)
    (cmd,) = seen
    assert cmd[1:3] == ["-m", codes.EXAMPLES["kh"]] and "--tf" in cmd
    assert not any(str(codes.SCRIPTS["kh"]) == a for a in cmd)


def test_peer_readers_default_to_the_results_root_of_psph_run(monkeypatch, tmp_path):
    """Outside the repository the peers' results are read from ./results, as
    psph run and psph report write and read theirs (docs/cli.md)."""
    from psph_bench.peers import driver, paired

    for name in ("throughput", "throughput_2d/mpm"):
        d = tmp_path / "results" / "peers" / name
        d.mkdir(parents=True)
        (d / "throughput.json").write_text(json.dumps({"where": name}))
        (d / "DONE").write_text("{}\n")
    monkeypatch.chdir(tmp_path)
    assert paired.throughput() == {"where": "throughput"}
    assert paired.throughput_2d() == {"mpm": {"where": "throughput_2d/mpm"}}
    assert driver.results() == []
    monkeypatch.chdir(REPO)  # inside the repository: its own results/
    assert paired.throughput() == paired.throughput(REPO / "results")
