"""The study of the scenes against h near PySPH's: its runs, and its tables,
notes and verdicts from a tiny synthetic tree (summaries and PySPH scores the
test writes, no solver runs)."""

from __future__ import annotations

import io as io_
import json
from pathlib import Path

import pandas as pd
import pytest

from psph_bench import config as config_mod
from psph_bench.peers import codes
from psph_bench.report import Plan, gather, render, scene_model
from psph_bench.report.studies import pysph_h, scenes
from psph_bench.runner import run_dir_for
from tests.test_report_scenes import _write


def _run_dir(spec):
    return run_dir_for(config_mod.load(spec.path(), list(spec.overrides)), spec.scheme,
                       Path("/r"))[0]


def test_the_band_runs_at_pysphs_counts_and_shares_the_scenes_run():
    runs = pysph_h.study_runs()
    assert len(runs) == len(pysph_h.BANDS) * 2 * len(pysph_h.FACTORS)
    assert all(r.full_only for r in runs) and pysph_h.FACTORS == (1.18, 1.19, 1.2, 1.21, 1.22)
    want = {f"neighbours.mpm={scene_model.neighbours_text(codes.pysph_gaussian_neighbours(k, 2))}"
            for k in pysph_h.FACTORS}
    assert {o for r in runs for o in r.overrides if o.startswith("neighbours.")} == want
    assert "neighbours.mpm=40.715" in scene_model.MPM_MM_GAUSSIAN.overrides
    for band in pysph_h.BANDS:
        # K = 1.2 with the Gaussian is the scene's own Gaussian variant: one run, not two
        (scene_run,) = [r for r in scenes.scene_runs(scenes.SCENES[band.scene])
                        if r.side.variant == "mpm_mm_gauss" and r.side.n == band.n]
        (mine,) = [r for r in runs if r.side == (band.scene, "gaussian", 1.2)]
        assert _run_dir(scene_run) == _run_dir(mine)
        c4 = next(r for r in runs if r.side == (band.scene, "wendland_c4", 1.2))
        assert "kernel=wendland_c4" in c4.overrides and "mpm.switch_start=min" in c4.overrides
        assert _run_dir(c4) != _run_dir(mine)


def _peer(root, case, setting, metrics):
    rd = root / "peers" / "pysph" / case / setting
    rd.mkdir(parents=True)
    rec = {"code": "pysph", "case": case, "scheme": "mpm", "setting": setting,
           "status": "done", "metrics": metrics, "n_particles": 4096, "wall_s": 50.0}
    (rd / "score.json").write_text(json.dumps(rec))
    (rd / "DONE").write_text("{}")


#: Made-up values by K: the suite's Gaussian, PySPH (the suite's C4 is 1.1 x the Gaussian).
GRESHO = {1.18: 0.053, 1.19: 0.051, 1.2: 0.047, 1.21: 0.050, 1.22: 0.049}
GRESHO_PYSPH = {1.18: 0.050, 1.19: 0.049, 1.2: 0.0468, 1.21: 0.048, 1.22: 0.048}
KH = {1.18: 2.2, 1.19: 2.15, 1.2: 2.1, 1.21: 2.12, 1.22: 2.3}
KH_PYSPH = {1.18: 2.0, 1.19: 2.05, 1.2: 2.09, 1.21: 2.0, 1.22: 2.06}


def _tree(root, peers=True):
    plan = Plan(tuple(pysph_h.study_runs()))
    for spec in plan.runs:
        scene, kernel, k = spec.side
        v = (GRESHO if scene == "gresho" else KH)[k] * (1.0 if kernel == "gaussian" else 1.1)
        _write(spec, root, {"l1_vphi": v} if scene == "gresho" else {"growth_rate": v})
    if peers:
        for k in pysph_h.FACTORS:
            tail = "" if k == 1.2 else f"_k{k}"
            _peer(root, "gresho", "mpm_a0.1_64" + tail, {"l1_vphi": GRESHO_PYSPH[k]})
            _peer(root, "kh", "mpm_a0.1_nx100" + tail, {"growth_rate": KH_PYSPH[k]})
    return plan


def test_tables_notes_and_verdicts_from_a_tiny_tree(tmp_path):
    root = tmp_path / "results"
    files, _ = render(gather(_tree(root), root, full=True))
    df = pd.read_csv(io_.BytesIO(files["tables/extra_h_gresho.csv"]))
    assert list(df["K"]) == list(pysph_h.FACTORS)
    assert list(df["suite Gaussian L1 v_φ"]) == [GRESHO[k] for k in pysph_h.FACTORS]
    assert list(df["PySPH L1 v_φ"]) == [GRESHO_PYSPH[k] for k in pysph_h.FACTORS]
    row = df[df["K"] == 1.2].iloc[0]
    assert row["N_ngb"] == pytest.approx(40.715, abs=1e-3)
    assert row["suite Gaussian / PySPH"] == pytest.approx(0.047 / 0.0468)
    text = files["REPORT.md"].decode()
    assert "L1 v_φ 0.047 meets the ≤ 0.049 asked (PySPH here: 0.0468)" in text
    # medians 0.05 (suite) and 0.048 (PySPH): stated, not hidden by the one h that meets
    assert "the suite's median is 0.05 and PySPH's 0.048, so the suite's is 4% above" in text
    assert "on both sides of the ≤ 0.049 asked within this band" in text
    assert "Both codes' best L1 v_φ in the band is at the same K = 1.2" in text
    # KH: higher is better; 2.1 meets >= 2.08 at K = 1.2, and so does every K
    assert "growth rate 2.1 meets the ≥ 2.08 asked (PySPH here: 2.09)" in text
    assert "the suite is as accurate or more at the median" in text
    assert "meets the ≥ 2.08 asked at every K of the band" in text
    assert "Both codes' best growth rate" not in text  # ours at K = 1.22, PySPH's at 1.2
    for name in ("fig_h_gresho.png", "fig_h_kelvin_helmholtz.png"):
        assert files[f"figures/{name}"].startswith(b"\x89PNG")


def test_without_pysphs_runs_the_table_says_so(tmp_path):
    root = tmp_path / "results"
    files, _ = render(gather(_tree(root, peers=False), root, full=True))
    df = pd.read_csv(io_.BytesIO(files["tables/extra_h_gresho.csv"]))
    assert set(df["PySPH status"]) == {"not run (make peers)"}
    assert df["PySPH L1 v_φ"].isna().all()
    text = files["REPORT.md"].decode()
    assert "L1 v_φ 0.047 meets the ≤ 0.049 asked." in text
    assert "on both sides of the ≤ 0.049 asked" in text


@pytest.mark.parametrize("kh_floor, both", [
    (2.1, "The setting that meets both bars: from the floor."),
    (2.06, "No one start meets both bars."),
])
def test_the_two_starts_of_the_switch_are_judged_on_both_bars(tmp_path, monkeypatch, kh_floor,
                                                              both):
    # Issue #15's "best switch setting" is one setting for both scenes: the
    # note puts the floor start (the band's K = 1.2 run) and PySPH's start
    # from 0 (the scene's MPM_MM_GAUSSIAN_ZERO run) against both bars at once.
    monkeypatch.setitem(KH, 1.2, kh_floor)
    root = tmp_path / "results"
    plan = _tree(root)
    zero = {"gresho": {"l1_vphi": 0.0504}, "kelvin_helmholtz": {"growth_rate": 2.109}}
    extra = []
    for band in pysph_h.BANDS:
        spec = pysph_h._scene_run(band, scene_model.MPM_MM_GAUSSIAN_ZERO.key)
        assert "mpm.switch_start=zero" in spec.overrides
        _write(spec, root, zero[band.scene])
        extra.append(spec)
    files, _ = render(gather(Plan((*plan.runs, *extra)), root, full=True))
    text = files["REPORT.md"].decode()
    note = (f"from the floor: Gresho 64² 0.047 meets ≤ 0.049, Kelvin–Helmholtz 100² {kh_floor:g} "
            f"{'meets' if kh_floor >= 2.08 else 'misses'} ≥ 2.08; from α = 0 (PySPH's start): "
            "Gresho 64² 0.0504 misses ≤ 0.049, Kelvin–Helmholtz 100² 2.109 meets ≥ 2.08. " + both)
    assert text.count(note) == 3  # in both bands' notes, and once at a glance
    glance = text[text.index("## Verdicts at a glance"):text.index("## Paper tables")]
    assert glance.count(note) == 1
