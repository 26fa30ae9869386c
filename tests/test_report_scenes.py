"""The scene studies (issue #15): a study from a tiny frozen tree of scene runs,
missing runs listed with their commands, the full build's runs kept out of the
default build, the verdicts and the ladder's slope on made-up numbers, and the
scene drawings of ``psph plot``.

The tree is synthetic: summaries the test writes where the runner would put
them (no solver runs), so every number below is the test's own.
"""

from __future__ import annotations

import io as io_
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from psph_bench import config as config_mod
from psph_bench import figures, io, scene_figures
from psph_bench.report import Plan, build, gather, render, scene_ladder, scene_model
from psph_bench.report.studies import scenes, sedov_scaling
from psph_bench.runner import run_dir_for

PNG = b"\x89PNG\r\n\x1a\n"
GRESHO = scenes.SCENES["gresho"]
KH = scenes.SCENES["kelvin_helmholtz"]


def _runs(*names: str) -> tuple:
    return tuple(r for n in names for r in scenes.scene_runs(scenes.SCENES[n]))


def _write(spec, root: Path, metrics: dict, status: str = "stable", reason: str = "") -> Path:
    """A finished run with a made-up summary, where the runner would put it."""
    cfg = config_mod.load(spec.path(), list(spec.overrides))
    run_dir, _ = run_dir_for(cfg, spec.scheme, root)
    run_dir.mkdir(parents=True, exist_ok=True)
    s = {"case": cfg["case"], "config": cfg["_name"], "scheme": spec.scheme, "status": status,
         "status_reason": reason, "run_dir": str(run_dir),
         "n_particles": cfg["particles"]["n"], "neighbours_target": 40.0, "steps": 10,
         "t_end": cfg["t_end"], "wall_s": 1.5, "compile_s": 0.0,
         "code_version": io.code_version(), "hash": run_dir.name, "snapshots": [],
         "metrics": metrics}
    (run_dir / "summary.json").write_text(json.dumps(s))
    (run_dir / "DONE").write_text(json.dumps({"status": status}))
    return run_dir


#: Made-up L1(v_phi) per variant: c N^(-0.3), so the ladder's slope against sqrt(N) is -0.6.
L1_C = {"mpm": 2.2, "mpm_gauss": 2.1, "mpm_mm": 1.0, "mpm_cd": 1.1, "mpm_mm_gauss": 0.9,
        "mpm_mm_gauss0": 0.95, "mpm_a1_gauss0": 2.0, "gsph": 1.0, "gsph_hllc": 1.6, "psph": 3.0}


def _gresho_metrics(variant: str, n: int) -> dict:
    v = L1_C[variant] * n ** -0.3
    return {"l1_vphi": v, "l1_vphi_core": 1.5 * v, "max_vr": 0.01}


def _tree(root: Path, full: bool) -> Plan:
    plan = Plan(_runs("gresho", "kelvin_helmholtz"))
    for spec in plan.runs:
        if spec.full_only and not full:
            continue
        side = spec.side
        if side.scene == "gresho":
            if side.variant == "psph":
                _write(spec, root, {}, "infeasible", "synthetic: lattice pair inside the core")
            else:
                _write(spec, root, _gresho_metrics(side.variant, side.n))
        else:
            rate = {"mpm": 0.5, "mpm_mm": 2.5, "mpm_cd": 3.7}.get(side.variant, 2.0)
            t = np.linspace(0, 1.5, 30)
            _write(spec, root, {"growth_rate": rate, "growth_rate_linear": 2.832,
                                "growth_rate_ratio": rate / 2.832, "fit_window": [0.2, 1.0],
                                "mode_amplitude_t": t.tolist(),
                                "mode_amplitude": (1e-3 * np.exp(rate * t)).tolist()},
                   "stable" if rate > 1.4 else "inaccurate", "synthetic")
    return plan


def test_missing_scene_runs_are_listed_with_their_commands(tmp_path):
    plan = Plan(_runs("gresho"))
    g = gather(plan, tmp_path, full=False)
    # VARIANTS, the Gaussian switch and the Gaussian fixed alpha, each of
    # PySPH's classes again from PySPH's start of the switch (alpha = 0)
    n_variants = len(scenes.SCENES["gresho"].variants)
    assert n_variants == len(scene_model.VARIANTS) + 4
    assert len(g.missing) == n_variants  # the default build's: 32^2, every variant
    # a smooth scene's switches start at alpha_min, as PySPH's runs start theirs
    assert any(m.startswith("psph run configs/gresho.yaml --scheme mpm --set "
                            "mpm.switch=morris_monaghan --set mpm.switch_start=min")
               for m in g.missing)
    # a variant that names its own start keeps it, and gets no second one
    zero = [m for m in g.missing if "mpm.switch_start=zero" in m]
    assert len(zero) == 2 and not any("switch_start=min" in m for m in zero)
    assert any("--scheme gsph --set gsph.riemann=hllc" in m for m in g.missing)
    assert not any("particles.n" in m for m in g.missing)  # the preset's own count
    g = gather(plan, tmp_path, full=True)  # the full build adds 64^2 and 128^2
    assert len(g.missing) == 3 * n_variants
    assert sum("--set particles.n=16384" in m for m in g.missing) == n_variants


def test_scene_study_renders_from_a_tiny_tree(tmp_path):
    root = tmp_path / "results"
    plan = _tree(root, full=False)
    g = gather(plan, root, full=False)
    assert g.missing == []  # the full build's runs are not missing from a default build
    files, _ = render(g)
    rows = pd.read_csv(io_.BytesIO(files["tables/extra_scene_gresho.csv"]))
    assert set(rows["N"]) == {1024}  # no row for a run the build did not make
    mpm = rows[rows["setting"] == scene_model.VARIANT["mpm"].label].iloc[0]
    assert mpm["L1 v_φ"] == pytest.approx(_gresho_metrics("mpm", 1024)["l1_vphi"])
    # 2.2 * 1024^-0.3 = 0.275 > PySPH's 0.167 at 32^2: judged, and missed
    assert "0.167" in mpm["PySPH anchor (quoted)"] and "less accurate" in mpm["verdict"]
    gsph = rows[rows["setting"] == scene_model.VARIANT["gsph"].label].iloc[0]
    assert "as accurate or more" in gsph["verdict"]  # 1.0 * 1024^-0.3 = 0.125 <= 0.144
    mm = rows[rows["setting"] == scene_model.VARIANT["mpm_mm"].label].iloc[0]
    assert mm["verdict"].startswith("not compared (anchor at 64² only")
    psph = rows[rows["setting"] == scene_model.VARIANT["psph"].label].iloc[0]
    assert psph["status"] == "infeasible" and "inside the core" in psph["verdict"]
    text = files["REPORT.md"].decode()
    assert "### Scene: Gresho–Chan vortex" in text and "![scene_gresho.png]" in text
    assert "P-SPH (no PySPH anchor exists for it): 32², N_ngb 40: **infeasible**" in text
    assert "(`make report-full`) adds 64², 128²" in text
    glance = text[text.index("## Verdicts at a glance"):text.index("## Paper tables")]
    assert "* **Scene: Gresho–Chan vortex** — Against PySPH's quoted anchors: 1 metric(s) as " \
        "accurate or more, 4 less accurate" in glance and "**infeasible**" in glance
    # the section reads: the paragraph, the table, the figure, then the verdict
    sec = text[text.index("### Scene: Gresho–Chan vortex\n"):]
    assert sec.index(GRESHO.measured) < sec.index("| setting") < sec.index(
        "![scene_gresho.png]") < sec.index("**Verdict.**")
    assert files["figures/scene_gresho.png"].startswith(PNG)
    assert files["figures/scene_kelvin_helmholtz.png"].startswith(PNG)


def _full_render(plan: Plan, root: Path) -> dict:
    """The full build's files of a tree holding every run of ``plan``."""
    g = gather(plan, root, full=True)
    assert g.missing == []
    return render(g)[0]


def _ladder(files: dict, scene: str) -> pd.DataFrame:
    """A scene's ladder table, every row indexed by its setting."""
    lad = pd.read_csv(io_.BytesIO(files[f"tables/extra_scene_{scene}_ladder.csv"]))
    return lad.set_index("setting")


def test_full_build_ladder_slope_and_kh_verdicts(tmp_path):
    root = tmp_path / "results"
    files = _full_render(_tree(root, full=True), root)
    lad = _ladder(files, "gresho")
    suite = lad[lad["source"] == "suite runs"]
    assert suite.loc[scene_model.VARIANT["mpm"].label, "slope"] == pytest.approx(-0.6)
    assert math.isnan(suite.loc[scene_model.VARIANT["psph"].label, "slope"])  # infeasible: no value
    pysph = lad[lad["source"] != "suite runs"]
    assert pysph.loc["PySPH MPM (α ≥ 1)", "slope"] == pytest.approx(
        np.polyfit(np.log([32, 64, 128]), np.log([0.167, 0.118, 0.074]), 1)[0])
    assert files["figures/scene_gresho_ladder.png"].startswith(PNG)
    kh = pd.read_csv(io_.BytesIO(files["tables/extra_scene_kelvin_helmholtz.csv"]))
    at = kh[kh["N"] == 10000].set_index("setting")
    # MPM's switches against PySPH's 2.08 (linear 2.832): 2.5 is nearer, 3.7 overshoots more
    assert "as accurate or more" in at.loc[scene_model.VARIANT["mpm_mm"].label, "verdict"]
    assert "less accurate" in at.loc[scene_model.VARIANT["mpm_cd"].label, "verdict"]
    assert "as accurate or more" in at.loc[scene_model.VARIANT["mpm"].label, "verdict"]  # 0.5 vs 0.4


def test_default_build_reads_a_committed_full_run_and_keeps_it(tmp_path):
    """A full-only run whose directory is gone is read from the summary copy a
    full build committed (same hash: the same code), and not rewritten."""
    root = tmp_path / "results"
    plan = _tree(root, full=True)
    g = gather(plan, root, full=True)
    files, _ = render(g)
    build.write_outputs(root, files)
    spec = next(r for r in plan.runs if r.full_only and r.side.variant == "mpm"
                and r.side.n == 4096 and r.side.scene == "gresho")
    run_dir = g.entries[spec.id].run_dir
    (run_dir / "DONE").unlink()
    (run_dir / "summary.json").unlink()
    g = gather(plan, root, full=False)
    e = g.entries[spec.id]
    assert e.committed and e.summary["hash"] == run_dir.name and g.missing == []
    files, _ = render(g)
    assert not any(run_dir.name in k for k in files if k.startswith("summaries/"))
    rows = pd.read_csv(io_.BytesIO(files["tables/extra_scene_gresho.csv"]))
    assert 4096 in set(rows["N"])  # shown in the default build, judged against 0.118


@pytest.mark.parametrize("value,anchor,exact,want", [
    (0.10, 0.118, None, "met"), (0.118, 0.118, None, "met"), (0.2, 0.118, None, "missed"),
    (None, 0.118, None, "no value")])
def test_judge_smaller(value, anchor, exact, want):
    assert scene_model.judge(scene_model.Metric("l1", "L1"), value, anchor, exact) == want


@pytest.mark.parametrize("value,want", [(2.5, "met"), (3.58, "met"), (3.7, "missed"),
                                        (1.9, "missed"), (None, "no value")])
def test_judge_closer_to_the_exact_value(value, want):
    """Nearer the linear rate 2.83 than PySPH's 2.08 is at least as accurate; an
    overshoot counts as far as an undershoot."""
    m = scene_model.Metric("growth_rate", "rate", "closer", "growth_rate_linear")
    exact = scene_model.exact_of(m, {"growth_rate_linear": 2.83})
    assert scene_model.judge(m, value, 2.08, exact) == want
    assert scene_model.judge(m, 2.5, 2.08, None) == "no value"  # no exact value: no verdict
    assert scene_model.exact_of(scene_model.Metric("r", "r", "closer", 1.0), {}) == 1.0


@pytest.mark.parametrize("anchor,half", [(14.6, 0.05), (0.037, 0.0005), (48, 0.5), (0.118, 0.0005),
                                         (2.08, 0.005), (0.0, 0.5)])
def test_quoted_half_unit(anchor, half):
    assert scene_model.quoted_half_unit(anchor) == pytest.approx(half, rel=1e-12)


def test_a_value_within_the_quoted_precision_is_tied_not_missed():
    """PySPH's Noh plateau is quoted as 14.6: 14.598 is farther from 16 but the
    same number at that precision; 14.54 is not, and neither is 0.1252 beside
    0.118 for a smaller-is-better metric."""
    plateau = scene_model.Metric("plateau_rho", "plateau", "closer", 16.0)
    assert scene_model.judge(plateau, 14.598, 14.6, 16.0) == "tied"
    assert scene_model.judge(plateau, 14.54, 14.6, 16.0) == "missed"
    assert scene_model.judge(plateau, 14.61, 14.6, 16.0) == "met"
    l1 = scene_model.Metric("l1", "L1")
    assert scene_model.judge(l1, 0.1252, 0.118, None) == "missed"
    assert scene_model.judge(l1, 0.11849, 0.118, None) == "tied"
    text = scene_model.verdict_text(plateau, 14.598, 14.6, 16.0, "PySPH MPM")
    assert text.endswith("the same at the anchor's quoted precision (±0.05)")


def test_fit_slope():
    assert scene_ladder.fit_slope([1024, 4096], [0.2, 0.1]) == pytest.approx(-1.0)
    assert scene_ladder.fit_slope([1024, 4096, 16384], [0.1, None, 0.025]) == pytest.approx(-1.0)
    assert scene_ladder.fit_slope([1024], [0.1]) is None


def test_every_scene_entry_is_consistent():
    """Every anchor names known variants and metrics; every run resolves."""
    for sc in scenes.SCENES.values():
        keys = {m.key for m in sc.metrics}
        for a in (*sc.anchors, *sc.counterparts):
            judged = set(a.values) if isinstance(a, scene_model.Anchor) else set(a.metrics)
            assert set(a.variants) <= set(scene_model.VARIANT) and judged <= keys
            assert a.n in (sc.default_n, *sc.full_n, *sc.ladder)
        # a counterpart is a row of the scene's table too
        assert {c.peer for c in sc.counterparts} <= {p.run for p in sc.peers}
        runs = scenes.scene_runs(sc)
        assert len({r.id for r in runs}) == len(runs)
        for r in runs:
            cfg = config_mod.load(r.path(), list(r.overrides))
            assert cfg["case"] in scene_figures.SCENE_FIGURES
            assert r.full_only == (r.side.n != sc.default_n)
            # the full build's runs get a guard long enough for 128^2 GSPH
            assert cfg["run"]["max_wall_s"] == (scenes.FULL_WALL_S if r.full_only else 900.0)


def _panel(scheme: str, x, v, rho, P=None, **kw) -> dict:
    return {"scheme": scheme, "title": scheme.upper(), "subtitle": "", "status": "stable",
            "reason": "", "metrics": kw.pop("metrics", {}), "n": len(x), "x": x, "v": v,
            "rho": rho, "P": P, "time": 0.1, **kw}


@pytest.mark.parametrize("case", sorted(scene_figures.SCENE_FIGURES))
def test_scene_drawings(case):
    """Each scene drawing renders real-looking panels and an empty one (no snapshot)."""
    cfg = config_mod.load(config_mod.CONFIG_DIR / f"{case}.yaml")
    rng = np.random.default_rng(1)
    x = rng.random((200, 2)) - (0.5 if case == "sedov" else 0.0)
    panels = [_panel("mpm", x, rng.normal(size=(200, 2)), 1 + rng.random(200),
                     5 + rng.random(200),
                     series={"t": np.linspace(0, 1, 10), "mode_amplitude": np.exp(np.arange(10.))},
                     metrics={"growth_rate_linear": 2.8, "fit_window": [0.2, 0.8],
                              "growth_rate": 2.0}),
              {"scheme": "psph", "title": "P-SPH", "status": "infeasible",
               "reason": "synthetic", "metrics": {}}]
    fig = scene_figures.SCENE_FIGURES[case](panels, scene_figures.scene_info(cfg), case)
    assert fig.axes and figures.png_bytes(fig).startswith(PNG)


def test_psph_plot_draws_a_scene_run(tmp_path, cli):
    """psph plot on a scene run directory: the run's own snapshot, its scene drawing."""
    spec = next(r for r in scenes.scene_runs(GRESHO) if r.side.variant == "mpm")
    cfg = config_mod.load(spec.path(), list(spec.overrides))
    run_dir = _write(spec, tmp_path, _gresho_metrics("mpm", 1024))
    (run_dir / "config.resolved.yaml").write_text(json.dumps(config_mod.for_scheme(cfg, "mpm")))
    out = tmp_path / "g.png"
    res = cli("plot", run_dir, "--out", out)
    assert res.exit_code == 0, res.output
    assert out.read_bytes().startswith(PNG)


def test_pysph_run_here_joins_the_table_ladder_and_glance(tmp_path):
    """A make peers run of PySPH on Gresho at 64^2 is a row of the scene's
    table, a point of its ladder, and a tally of its own in the verdicts."""
    root = tmp_path / "results"
    plan = _tree(root, full=True)
    rd = root / "peers" / "pysph" / "gresho" / "gsph_64"
    rd.mkdir(parents=True)
    (rd / "score.json").write_text(json.dumps({
        "code": "pysph", "case": "gresho", "scheme": "gsph", "setting": "gsph_64",
        "status": "done", "metrics": {"l1_vphi": 0.01, "l1_vphi_core": 0.02, "max_vr": 0.0},
        "n_particles": 4096, "wall_s": 1.0}))
    (rd / "DONE").write_text("{}")
    files, _ = render(gather(plan, root, full=True))
    rows = pd.read_csv(io_.BytesIO(files["tables/extra_scene_gresho.csv"])).set_index("setting")
    peer = rows.loc[[k for k in rows.index if k.startswith("PySPH GSPH")][0]]
    assert peer["L1 v_φ"] == 0.01 and peer["status"] == "peer run"
    lad = pd.read_csv(io_.BytesIO(files["tables/extra_scene_gresho_ladder.csv"]))
    assert (lad["source"] == "PySPH 1.0b2, run here (make peers)").sum() == 1
    text = files["REPORT.md"].decode()
    glance = text[text.index("## Verdicts at a glance"):text.index("## Paper tables")]
    # both GSPH settings at 64^2 (1.0 * 4096^-0.3 and HLLC's) are above 0.01: missed
    assert "Against PySPH run here (`make peers`): 0 as accurate or more, 2 less accurate" \
        in glance


def test_a_counterpart_without_an_anchor_is_judged_against_its_run(tmp_path):
    """PySPH's GSPH on KH has no quoted anchor; its make peers run judges the
    suite's GSPH settings at 100^2 (growth rate nearer the linear 2.832 is
    more accurate), with its own lines and in the scene's tally."""
    root = tmp_path / "results"
    plan = _tree(root, full=True)  # the suite's GSPH settings grow at 2.0
    rd = root / "peers" / "pysph" / "kh" / "gsph_nx100"
    rd.mkdir(parents=True)
    (rd / "score.json").write_text(json.dumps({
        "code": "pysph", "case": "kh", "scheme": "gsph", "setting": "gsph_nx100",
        "status": "done", "metrics": {"growth_rate": 1.455, "growth_rate_linear": 2.832},
        "n_particles": 10000, "wall_s": 993.0}))
    (rd / "DONE").write_text("{}")
    text = render(gather(plan, root, full=True))[0]["REPORT.md"].decode()
    for label in (scene_model.VARIANT["gsph"].label, scene_model.VARIANT["gsph_hllc"].label):
        assert (f"{label} at 100² against PySPH's GSPH as run here: growth rate 2 is 0.832 "
                "from the exact 2.832, ≤ PySPH's GSPH's 1.377 (1.455): as accurate or more"
                ) in text
    glance = text[text.index("## Verdicts at a glance"):text.index("## Paper tables")]
    assert "Against PySPH run here (`make peers`): 2 as accurate or more, 0 less accurate" \
        in glance


def test_a_full_build_removes_the_outputs_no_study_writes(tmp_path):
    """A renamed or removed study's tables and figures do not stay beside the
    current ones: a full build (which writes every file a default build does,
    and more) removes what it did not write, except make bench's scene cost
    table; a default build removes nothing."""
    from psph_bench.report.build import build_report

    root = tmp_path / "results"
    plan = _tree(root, full=True)
    full_files, _ = render(gather(plan, root, full=True))
    default_files, _ = render(gather(plan, root, full=False))
    assert set(default_files) <= set(full_files)
    for rel in ("tables/extra_gone.md", "figures/fig_gone.png", "tables/scene_cost.csv"):
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text("old")
    assert build_report(root, full=False, plan=plan, quiet=True) == []
    assert (root / "tables/extra_gone.md").exists() and (root / "figures/fig_gone.png").exists()
    assert build_report(root, full=True, plan=plan, quiet=True) == []
    assert not (root / "tables/extra_gone.md").exists()
    assert not (root / "figures/fig_gone.png").exists()
    assert (root / "tables/scene_cost.csv").read_text() == "old"  # make bench's, not the report's
    assert (root / "tables/extra_scene_gresho.md").exists()


def test_sedov_ladder_gives_each_default_radius_error_against_the_bar(tmp_path):
    """Sedov's ladder fits L1 rho and, for issue #15's 3 % on the shock radius,
    lists each default's radius error along it and the counts that meet it."""
    root = tmp_path / "results"
    sedov = scenes.SCENES["sedov"]
    assert sedov.ladder == tuple(sorted(sedov.ladder)) and sedov.ladder_bars == {"shock_radius": 0.03}
    plan = Plan(_runs("sedov"))
    exact = 0.3649
    gsph_err = dict(zip(sedov.ladder, (-0.10, -0.06, -0.034, -0.025, -0.02), strict=True))
    for spec in plan.runs:
        side = spec.side
        if side.variant == "psph":
            _write(spec, root, {}, "unstable", "synthetic: energy")
            continue
        err = gsph_err[side.n] if spec.scheme == "gsph" else 0.01
        _write(spec, root, {"shock_radius": exact * (1 + err), "shock_radius_exact": exact,
                            "peak_rho_ratio": 0.8, "l1_rho": 3.0 / math.sqrt(side.n)})
    files = _full_render(plan, root)
    gsph = _ladder(files, "sedov").loc[scene_model.VARIANT["gsph"].label]
    assert gsph["source"] == "suite runs" and gsph["slope"] == pytest.approx(-1.0)
    text = files["REPORT.md"].decode()
    note = next(line for line in text.splitlines()
                if line.startswith("* Shock radius against the exact"))
    assert "GSPH, default (exact Riemann solver): 32² -10.0 %, 64² -6.0 %, 104² -3.4 %, " \
        "128² -2.5 %, 160² -2.0 % (within 3 % at 128², 160²)" in note
    assert "MPM, default (fixed α): 32² +1.0 %" in note and "P-SPH, default: no value" in note
    # the scaling study stays at the default and anchor counts, off the ladder
    assert {r.side.n for r in sedov_scaling._base_runs()} == {sedov.default_n, *sedov.full_n}
