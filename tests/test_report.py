"""psph report: tables, figures and REPORT.md from a small results tree.

The tree mixes small real runs (Sod with 80 particles to t = 0.02, settling
with 120 particles) with synthetic summaries for outcomes the test must
control (an infeasible GSPH run, an infeasible P-SPH settling run and its
stand-in, a neighbour sweep with known statuses), so every path of the
report is exercised in well under a minute.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from psph_bench import config as config_mod
from psph_bench import io, report
from psph_bench.cli import app
from psph_bench.report import build, document, gathering, model, provenance, studies, verdicts
from psph_bench.report.studies import dissipation, parity_pysph
from psph_bench.runner import run_dir_for, run_one

PNG = b"\x89PNG\r\n\x1a\n"


def _write_yaml(path: Path, base: str, **changes) -> Path:
    data = yaml.safe_load((config_mod.CONFIG_DIR / base).read_text())
    data.update(changes)
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _synthetic(cfg: dict, scheme: str, root: Path, status: str, reason: str, **extra) -> Path:
    """Write a finished run directory with a made-up summary where the runner would put it."""
    run_dir, _ = run_dir_for(cfg, scheme, root)
    run_dir.mkdir(parents=True, exist_ok=True)
    summary = {
        "case": cfg["case"],
        "config": cfg["_name"],
        "scheme": scheme,
        "status": status,
        "status_reason": reason,
        "run_dir": str(run_dir),
        "n_particles": cfg["particles"]["n"],
        "neighbours_target": float(cfg["neighbours"][scheme]),
        "neighbours_mean": None,
        "steps": 0,
        "t_end": cfg["t_end"],
        "wall_s": 0.0,
        "compile_s": 0.0,
        "particle_updates_per_s": None,
        "code_version": io.code_version(),
        "hash": run_dir.name,
        "snapshots": [],
    }
    summary.update(extra)
    (run_dir / "summary.json").write_text(json.dumps(summary))
    (run_dir / "DONE").write_text(json.dumps({"status": status}))
    return run_dir


#: Statuses and final order parameters of the synthetic neighbour sweep.
SWEEP = {
    ("mpm", "default"): {
        10: ("unstable", None),
        15: ("stable", 12.0),
        40: ("stable", 8.0),
        80: ("inaccurate", 9.0),
    },
    ("psph", "support"): {
        10: ("stable", 5.0),
        15: ("stable", 4.0),
        40: ("infeasible", None),
        80: ("infeasible", None),
    },
    ("psph", "spacing"): {
        10: ("stable", 6.0),
        15: ("stable", 5.5),
        40: ("stable", 5.0),
        80: ("stable", 7.0),
    },
}


def _sweep_runs(sweep_yaml: Path, root: Path) -> None:
    from psph_bench import sweeps as sweep_mod

    sw = sweep_mod.load_sweep(sweep_yaml)
    for p in sweep_mod.expand(sw, root):
        variant = p.swept.get("variant", "default")
        n = int(p.swept["neighbours"])
        status, final = SWEEP[(p.scheme, variant)][n]
        op = (
            {"raw": 30.0, "initial": 30.0, "final": final, "floor": 1.5, "floor_row_aligned": 5.0}
            if final is not None
            else None
        )
        _synthetic(
            p.cfg,
            p.scheme,
            root,
            status,
            f"synthetic {status}",
            order_parameter=op,
            settling={"ke_final": 1e-6, "ke_peak": 1.0},
            wall_s=0.1 * n,
        )


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    base = tmp_path_factory.mktemp("report")
    root = base / "results"
    root.mkdir()
    sod = _write_yaml(
        base / "sod_small.yaml",
        "sod.yaml",
        particles={"n": 80},
        t_end=0.02,
        schemes=["mpm", "gsph"],
    )
    settle = _write_yaml(
        base / "settling_small.yaml",
        "settling.yaml",
        particles={"n": 120},
        t_end=0.1,
        schemes=["mpm", "psph"],
        neighbours={"mpm": 20, "psph": 25},
    )
    sweep_yaml = base / "nb_test.yaml"
    sweep_yaml.write_text(
        yaml.safe_dump(
            {
                "name": "nb_test",
                "base": str(settle),
                "schemes": ["mpm", "psph"],
                "grid": {"neighbours": [10, 15, 40, 80]},  # none a suite run's count
                "variants": {
                    "psph": {
                        "support": {"psph.eps_unit": "support"},
                        "spacing": {"psph.eps_unit": "spacing"},
                    }
                },
            }
        )
    )
    plan = report.Plan(
        runs=(
            report.RunSpec("sod", str(sod), "mpm"),
            report.RunSpec("sod", str(sod), "gsph"),
            report.RunSpec("settling", str(settle), "mpm"),
            report.RunSpec("settling", str(settle), "psph"),
            report.RunSpec(
                "settling",
                str(settle),
                "psph",
                ("psph.eps_unit=spacing",),
                label="eps_unit: spacing",
                fallback_for="settling/psph",
            ),
        ),
        sweeps=(report.SweepSpec("table1", str(sweep_yaml)),),
    )
    # Outcomes the test controls.
    sod_cfg = config_mod.load(sod)
    _synthetic(sod_cfg, "gsph", root, "infeasible", "synthetic: cannot be set up")
    set_cfg = config_mod.load(settle)
    _synthetic(set_cfg, "psph", root, "infeasible", "synthetic: lattice neighbour in the core")
    # A real settling run, and a stand-in made from its snapshots.
    s = run_one(set_cfg, "mpm", root)
    alt_cfg = config_mod.load(settle, ["psph.eps_unit=spacing"])
    alt_dir, _ = run_dir_for(alt_cfg, "psph", root)
    shutil.copytree(s["run_dir"], alt_dir)
    alt = json.loads((alt_dir / "summary.json").read_text())
    alt.update(
        scheme="psph",
        status="stable",
        run_dir=str(alt_dir),
        hash=alt_dir.name,
        neighbours_target=25.0,
    )
    (alt_dir / "summary.json").write_text(json.dumps(alt))
    _sweep_runs(sweep_yaml, root)

    runner = CliRunner()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(studies, "default_plan", lambda: plan)
        first = runner.invoke(app, ["report", "--results", str(root), "--quiet"])
        written_before = sorted(
            p.relative_to(root).as_posix()
            for p in root.rglob("*")
            if p.is_file() and not p.relative_to(root).as_posix().startswith(("runs/", "sweeps/"))
        )
        second = runner.invoke(
            app, ["report", "--results", str(root), "--run-missing", "--workers", "1", "--quiet"]
        )
    return {
        "root": root,
        "plan": plan,
        "first": first,
        "second": second,
        "written_before": written_before,
        "sod": sod,
        "settle": settle,
    }


def _csv(root: Path, name: str) -> pd.DataFrame:
    return pd.read_csv(root / "tables" / f"{name}.csv", keep_default_na=False)


def test_missing_run_is_reported_and_nothing_written(tree):
    first = tree["first"]
    assert first.exit_code == 2, first.output
    out = first.output
    assert "missing" in out and "--run-missing" in out
    assert "sod_small.yaml --scheme mpm" in out  # the one real run not made yet
    assert "--scheme gsph" not in out  # done (infeasible), so not missing
    assert tree["written_before"] == []  # no tables, figures, REPORT.md or summaries


def test_run_missing_writes_the_report(tree):
    second, root = tree["second"], tree["root"]
    assert second.exit_code == 0, second.output
    for n in (1, 2, 3, 4):
        for ext in ("md", "csv", "tex"):
            assert (root / "tables" / f"table{n}.{ext}").stat().st_size > 0
    assert not (root / "tables" / "table5.md").exists()  # no blast wave in this plan
    for name in (
        "extra_l1",
        "extra_cost",
        "extra_features",
        "extra_settling",
        "extra_sweep_nb_test",
    ):
        assert (root / "tables" / f"{name}.md").exists()
        assert (root / "tables" / f"{name}.csv").exists()
    for fig in ("fig2_settling.png", "fig3_sod.png", "fig_gr.png", "fig_table1.png"):
        assert (root / "figures" / fig).read_bytes().startswith(PNG), fig
    text = (root / "REPORT.md").read_text()
    for part in (
        "Table 1",
        "Table 2",
        "Table 3",
        "Table 4",
        "Departures from the paper",
        "Metric definitions",
        "Findings",
        "figures/fig3_sod.png",
        "4.58",
        "0.48",
    ):
        if part in ("4.58", "0.48"):
            continue  # floors for N = 980 only; this tree has 120 particles
        assert part in text, part
    assert "Tait" in text and "7.5e-3" in text  # the mission's departures are listed


def test_cell_traces_to_summary_and_snapshot(tree):
    from psph_bench.analysis.metrics import in_window, r2
    from psph_bench.cases import shock_tube as riemann

    root = tree["root"]
    t3 = _csv(root, "table3")
    row = t3[(t3["quantity"] == "r2") & (t3["scheme"] == "mpm")].iloc[0]
    summary = json.loads((root / row["summary"]).read_text())
    assert summary["code_version"] == row["code_version"]
    assert float(row["measured"]) == pytest.approx(summary["metrics"]["r2_rho"], rel=1e-12)
    assert f"{summary['metrics']['r2_rho']:.4f}" in row["cell"]
    # ... and the summary's number is what the final snapshot gives.
    assert not Path(row["run_dir"]).is_absolute()  # relative to the results root
    snap = io.read_snapshot(root / row["run_dir"] / summary["snapshots"][-1])
    cfg = config_mod.load(tree["sod"])
    x = snap["x"][:, 0]
    m = in_window(x, riemann.window(cfg))
    rho_ex = riemann.exact(cfg).sample(x[m], cfg["t_end"], cfg["x0"])[0]
    assert r2(snap["rho"][m], rho_ex) == pytest.approx(float(row["measured"]), rel=1e-9)
    # The paper's value sits beside it, from configs/paper_values.yaml.
    assert float(row["paper"]) == 0.9651


def test_status_and_stand_in_cells(tree):
    root = tree["root"]
    t3 = _csv(root, "table3")
    g = t3[t3["scheme"] == "gsph"]
    assert set(g["cell"]) == {"infeasible"} and set(g["status"]) == {"infeasible"}
    md = (root / "tables" / "table3.md").read_text()
    assert "| r² |" in md and "infeasible" in md
    assert "cannot be judged" in md  # GSPH has no value: ranking only partly judged
    t2 = _csv(root, "table2")
    cell = t2[(t2["quantity"] == "order_parameter") & (t2["scheme"] == "psph")].iloc[0]
    assert cell["cell"].startswith("infeasible; ") and "[eps_unit: spacing]" in cell["cell"]
    assert cell["stand_in"] == "eps_unit: spacing"
    alt = json.loads((root / cell["summary"]).read_text())
    assert float(cell["measured"]) == pytest.approx(alt["order_parameter"]["final"])


def test_table1_from_the_sweep(tree):
    root = tree["root"]
    t1 = _csv(root, "table1")
    rng = t1[t1["quantity"] == "stable_range"].set_index("scheme")
    assert rng.loc["mpm", "cell"] == "15–40"
    assert "10–15 (support)" in rng.loc["psph", "cell"]
    assert "10–80 (spacing)" in rng.loc["psph", "cell"]
    assert rng.loc["mpm", "paper_cell"] == "120–375"
    width = t1[t1["quantity"] == "range_width"].set_index("scheme")
    assert float(width.loc["mpm", "measured"]) == 25 and float(width.loc["mpm", "paper"]) == 255
    best = t1[t1["quantity"] == "best"].set_index("scheme")
    assert best.loc["mpm", "cell"] == "40"
    md = (root / "tables" / "table1.md").read_text()
    assert "does not cover the paper's 120–375" in md


def test_summaries_copied(tree):
    root = tree["root"]
    copied = list((root / "summaries").rglob("*.json"))
    # 5 suite runs (mpm + gsph sod, mpm + psph + stand-in settling) and 12 sweep runs
    assert len(copied) == 5 + 12
    for p in copied:
        s = json.loads(p.read_text())
        assert p.relative_to(root).as_posix() == gathering.summary_relpath(s)


def test_failure_leaves_outputs_untouched(tree, monkeypatch):
    from psph_bench import figures

    root = tree["root"]
    before = {p: p.read_bytes() for p in (root / "tables").iterdir()}
    (root / "REPORT.md").write_text("sentinel")

    def boom(*a, **k):
        raise RuntimeError("figure failed")

    monkeypatch.setattr(figures, "fig_shock", boom)
    with pytest.raises(RuntimeError, match="figure failed"):
        report.build_report(root, plan=tree["plan"], quiet=True)
    assert (root / "REPORT.md").read_text() == "sentinel"
    assert {p: p.read_bytes() for p in (root / "tables").iterdir()} == before
    assert not [p for p in root.rglob(".*.tmp*")]  # no temporary file left behind


def test_default_plan_lists_the_suite():
    plan = report.default_plan()
    ids = [r.id for r in plan.runs]
    for case in ("sod", "blast", "settling"):
        for s in ("mpm", "gsph", "psph"):
            assert f"{case}/{s}" in ids
    shared = [r for r in plan.runs if r.role == "settling_shared"]
    assert {r.scheme for r in shared} == {"mpm", "gsph", "psph"}
    assert all("shared_start=true" in r.overrides for r in shared)
    assert not any("shared_start=true" in r.overrides for r in plan.runs if r.role == "settling")
    assert any(r.fallback_for == "settling/psph" for r in plan.runs)
    roles = {s.role: s.full_only for s in plan.sweeps}
    assert roles == {"table1": False, "fine": True, "tradeoff": True, "extremes": True,
                     "scene_neighbours_gresho": True, "scene_neighbours_square": True,
                     "scene_tradeoff": True}
    for s in plan.sweeps:
        assert s.path().exists(), s.config


def test_fallback_needed_only_without_result(tmp_path):
    cfg = tmp_path / "sod_tiny.yaml"
    _write_yaml(cfg, "sod.yaml", particles={"n": 40}, t_end=0.01, schemes=["mpm"])
    plan = report.Plan(
        (
            report.RunSpec("sod", str(cfg), "mpm"),
            report.RunSpec(
                "sod", str(cfg), "mpm", ("time.cfl=0.2",), label="cfl 0.2", fallback_for="sod/mpm"
            ),
        )
    )
    g = report.gather(plan, tmp_path, False)
    assert len(g.missing) == 1 and "cfl" not in g.missing[0]  # only the primary
    _synthetic(config_mod.load(cfg), "mpm", tmp_path, "unstable", "synthetic")
    g = report.gather(plan, tmp_path, False)
    assert len(g.missing) == 1 and "time.cfl=0.2" in g.missing[0]  # now the stand-in


def test_missing_runs_listed_once_and_runnable_from_here(tmp_path, monkeypatch):
    """Two specs that resolve to one configuration share a run directory: it
    is listed (and run) once, where the default plan listed 103 commands for
    97 directories; the command's config path works from the current
    directory (it was relative to the repository from anywhere)."""
    cfg = tmp_path / "cfgs" / "sod_tiny.yaml"
    cfg.parent.mkdir()
    _write_yaml(cfg, "sod.yaml", particles={"n": 40}, t_end=0.01, schemes=["mpm"])
    alpha = config_mod.load(cfg)["mpm"]["alpha"]
    plan = report.Plan((report.RunSpec("sod", str(cfg), "mpm"),
                        report.RunSpec("sod_alpha", str(cfg), "mpm", (f"mpm.alpha={alpha}",))))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    for cwd, shown in ((tmp_path, "cfgs/sod_tiny.yaml"), (elsewhere, str(cfg.resolve()))):
        monkeypatch.chdir(cwd)
        g = report.gather(plan, tmp_path / "results", False)
        assert len(g.runs_to_do) == 1 and len(g.missing) == 1, g.missing
        assert g.missing[0].startswith(f"psph run {shown} --scheme mpm"), g.missing[0]


def test_ranking_and_verdict():
    assert report.ranking({"mpm": 0.9, "gsph": 0.95, "psph": 0.99}, "larger") == [
        "psph",
        "gsph",
        "mpm",
    ]
    assert report.ranking({"mpm": 0.1, "gsph": None, "psph": 0.05}, "smaller") == ["psph", "mpm"]
    cells = {
        s: {"text": f"{v}", "value": v, "paper": p, "paper_text": f"{p}"}
        for s, v, p in (("mpm", 0.02, 0.1), ("gsph", 0.03, 0.07), ("psph", 0.01, 0.02))
    }
    t = model.Table(
        "t",
        "T",
        "cite",
        "cap",
        ["mpm", "gsph", "psph"],
        [model.Row("w", "W", "W", "smaller", cells)],
    )
    verdicts.judge(t, {})
    assert "does **not** hold" in t.verdicts[0]
    assert "does not hold in the one row" in t.verdict and "P-SPH is best there" in t.verdict
    t.rows.append(
        model.Row(
            "r2",
            "r²",
            "r2",
            "larger",
            {
                s: {"text": "", "value": v, "paper": p, "paper_text": ""}
                for s, v, p in (("mpm", 0.95, 0.96), ("gsph", 0.97, 0.97), ("psph", 0.99, 0.99))
            },
        )
    )
    verdicts.judge(t, {})
    assert "holds in 1 of the 2 rows" in t.verdict and "P-SPH is best in 2" in t.verdict


def test_pareto_and_markdown():
    mask = report.pareto_mask(np.array([1.0, 2.0, 3.0, 2.5]), np.array([3.0, 1.0, 0.5, 2.0]))
    assert mask.tolist() == [True, True, True, False]
    md = report.markdown_table(["a", "b"], [["x|y", 1.5]])
    assert "x\\|y" in md and md.count("\n") == 3


def test_full_studies_from_synthetic_sweeps(tmp_path):
    """Trade-off (Pareto front, convergence slopes) and stability maps from sweep rows."""
    from psph_bench import sweeps as sweep_mod

    root = tmp_path / "results"
    root.mkdir()
    sod = _write_yaml(
        tmp_path / "sod_small.yaml",
        "sod.yaml",
        particles={"n": 80},
        t_end=0.02,
        schemes=["mpm", "psph"],
    )
    trade = tmp_path / "trade_test.yaml"
    trade.write_text(
        yaml.safe_dump(
            {
                "name": "trade_test",
                "base": str(sod),
                "schemes": ["mpm", "psph"],
                "grid": {"particles.n": [40, 80, 160], "neighbours": {"mpm": [6], "psph": [4]}},
            }
        )
    )
    ext = tmp_path / "ext_test.yaml"
    ext.write_text(
        yaml.safe_dump(
            {
                "name": "ext_test",
                "base": str(sod),
                "schemes": ["mpm", "psph"],
                "parts": [
                    {"label": "cfl", "grid": {"time.cfl": [0.1, 0.3, 1.5]}},
                    {"label": "res", "grid": {"particles.n": [40, 80], "time.cfl": [0.2, 0.4]}},
                ],
            }
        )
    )
    for path in (trade, ext):
        for p in sweep_mod.expand(sweep_mod.load_sweep(path), root):
            n = p.cfg["particles"]["n"]
            k = 1.0 if p.scheme == "mpm" else 2.0
            cfl = p.cfg["time"]["cfl"]
            status = "unstable" if cfl > 1 and p.scheme == "psph" else "stable"
            metrics = {
                "l1_rho": k / n,
                "l1_u": k / n,
                "l1_p": k / n**2,
                "l1_e": k / n,
                "r2_rho": 1 - k / n,
            }
            _synthetic(
                p.cfg, p.scheme, root, status, "synthetic", metrics=metrics, wall_s=k * n / 100.0
            )
    plan = report.Plan(
        (),
        (
            report.SweepSpec("tradeoff", str(trade), full_only=True),
            report.SweepSpec("extremes", str(ext), full_only=True),
        ),
    )
    assert report.build_report(root, plan=plan, full=False, quiet=True) == []
    assert not (root / "tables" / "extra_tradeoff.csv").exists()  # full_only sweeps skipped
    assert report.build_report(root, plan=plan, full=True, quiet=True) == []
    tr = pd.read_csv(root / "tables" / "extra_tradeoff.csv")
    assert len(tr) == 6 and tr["pareto"].any()
    # mpm is both cheaper and more accurate at equal N: every mpm run is on the front
    assert tr[tr["scheme"] == "mpm"]["pareto"].all()
    conv = pd.read_csv(root / "tables" / "extra_convergence.csv")
    assert conv["slope l1_rho"].to_numpy() == pytest.approx([-1.0, -1.0])
    assert conv["slope l1_p"].to_numpy() == pytest.approx([-2.0, -2.0])
    figs = sorted(p.name for p in (root / "figures").glob("*.png"))
    assert "tradeoff_sod_small.png" in figs
    assert "stability_ext_test_sod_small_cfl.png" in figs
    assert "stability_ext_test_sod_small_res.png" in figs


def test_time_to_accuracy_interpolates_log_log():
    import pandas as pd

    from psph_bench.report.studies.tradeoff import extra_time_to_accuracy

    ran = pd.DataFrame({"config": ["sod"] * 3, "scheme": ["mpm"] * 3, "neighbours": [6.0] * 3,
                        "N": [100, 200, 400], "wall_s": [1.0, 4.0, 16.0],
                        "l1_rho": [2e-2, 1e-2, 5e-3]})
    df = extra_time_to_accuracy(ran).df.set_index("L1 ρ level")
    # L1 halves as time quadruples: 1e-2 is reached by the N=200 run (4 s) exactly,
    # 5e-3 by N=400 (16 s); 2e-3 is never reached.
    assert df.loc[1e-2, "fastest run (s)"] == 4.0
    assert abs(df.loc[5e-3, "interpolated (s)"] - 16.0) < 1e-9
    assert df.loc[2e-3, "that run"] == "not reached"
    # A level between two runs: the levels above fall on runs, where any
    # interpolation gives the run's time. L1 2e-2 -> 8e-3 over 1 s -> 4 s:
    # 1e-2 at 4^(ln 0.5 / ln 0.4) = 2.854 s log-log (3.27 s with time linear
    # in log L1, 3.5 s linear), and the fastest run at or below it is the 4 s one.
    ran = ran.iloc[:2].assign(l1_rho=[2e-2, 8e-3])
    df = extra_time_to_accuracy(ran).df.set_index("L1 ρ level")
    assert df.loc[1e-2, "interpolated (s)"] == pytest.approx(4 ** (np.log(0.5) / np.log(0.4)),
                                                             rel=1e-12)
    assert df.loc[1e-2, "fastest run (s)"] == 4.0


def test_parity_rows_and_pysph_measurements(tmp_path):
    """Every PySPH-set-up row is a valid config; PySPH's same-setting figures land on it."""
    from types import SimpleNamespace

    plan = report.default_plan()
    parity = [r for r in plan.runs if r.role.startswith(parity_pysph.PARITY)]
    for case in ("sod", "blast"):
        for key in parity_pysph.PARITY_SETTINGS:
            spec = next(r for r in parity if r.role == f"{parity_pysph.PARITY}{case}_{key}")
            cfg = config_mod.load(spec.path(), list(spec.overrides))  # valid, gamma 1.4
            assert cfg["gamma"] == 1.4 and spec.scheme == "mpm" and spec.label
    gauss = next(r for r in parity if r.role == f"{parity_pysph.PARITY}sod_gaussian")
    assert config_mod.load(gauss.path(), list(gauss.overrides))["kernel"] == "gaussian"

    runs = [r for r in parity if r.role.startswith(f"{parity_pysph.PARITY}sod") and r.scheme == "mpm"]
    entries = {r.id: SimpleNamespace(summary={
        "case": "riemann", "status": "stable", "metrics": {"l1_rho": 2.5e-3 + i * 1e-4},
        "config": "sod", "scheme": "mpm", "hash": f"h{i}"}) for i, r in enumerate(runs)}
    g = SimpleNamespace(plan=SimpleNamespace(runs=runs), entries=entries, root=tmp_path)
    paper = {"pysph_parity": {
        "cite": "PySPH", "l1_rho": {"sod": {"mpm": 2.38e-3}}, "target": {"sod": {"mpm": 2.4e-3}},
        "measured": {"notes": ["measured note"], "sod": {"mpm": {
            "default": {"dt_default": 2.68e-3, "dt_quarter": 2.74e-3, "dt_tenth": 2.76e-3},
            "own": {"dt_fortieth": 2.6e-3},
            "gaussian": {"dt_default": 2.29e-3, "dt_quarter": 2.39e-3}}}}}}
    ex = parity_pysph.extra_parity(g, paper)
    df = ex.df.set_index("setting")
    assert df.loc["default", "verdict"] == "missed"
    assert df.loc["default", "PySPH 1.0b2 (recorded)"] == 2.38e-3
    assert df.loc["default", "PySPH, same setting, dt/4 (recorded)"] == 2.74e-3
    assert df.loc["default", "PySPH, same setting, dt/10 (recorded)"] == 2.76e-3
    assert df.loc["default", "PySPH 1.0b2, its dt/40 (recorded)"] == 2.6e-3
    # no make peers runs under this root: the measured columns stay empty, never
    # filled from the record, and a note says which command fills them
    assert pd.isna(df.loc["default", "PySPH 1.0b2 (make peers), its dt"])
    assert any("make peers" in n for n in ex.notes)
    glabel = parity_pysph.PARITY_SETTINGS["gaussian"][0]
    assert df.loc[glabel, "PySPH, same setting, its dt (recorded)"] == 2.29e-3
    assert pd.isna(df.loc[glabel, "verdict"])  # a setting row is not judged against the target
    assert "measured note" in ex.notes


def test_dissipation_study_runs_and_verdicts():
    """The dissipation studies: valid configs at each value, kept out of the
    suite's tables, and notes that count where each metric is lowest from the runs."""
    from types import SimpleNamespace

    plan = report.default_plan()
    study = [r for r in plan.runs if isinstance(r.side, dissipation.StudyRun)]
    assert len(study) == 2 * sum(len(st.keys) * len(st.values) for st in dissipation.PARAMETERS)
    for r in study:
        st, key, v = r.side.param, r.side.key, r.side.value
        assert key == st.keys[r.scheme] and v in st.values
        assert config_mod.get(config_mod.load(r.path(), list(r.overrides)), key) == v
    # MPM on Sod: alpha_u 0.1 best on L1 rho and W_cd, 1.0 best on L1 P; P-SPH's
    # 0.1 run is inaccurate. The other metrics are absent (not counted). The
    # kernel-average study: hbar lower on L1 rho only, the rest a tie.
    assert len({r.id for r in plan.runs}) == len(plan.runs)  # the report keys entries by id
    runs = [r for r in study if r.side.case == "sod"]
    by_value = {0.1: (1.0, 2.0, 3.0), 0.3: (2.0, 3.0, 2.0), 1.0: (3.0, 4.0, 1.0),
                "mean": (1.0, 2.0, 3.0), "hbar": (0.9, 2.0, 3.0)}
    entries = {}
    for i, r in enumerate(runs):
        v = r.side.value
        l1, wcd, l1p = by_value[v]
        entries[r.id] = SimpleNamespace(summary={
            "case": "riemann", "config": "sod", "scheme": r.scheme, "hash": f"h{i}",
            "status": "inaccurate" if (r.scheme, v) == ("psph", 0.1) else "stable",
            "metrics": {"l1_rho": l1, "w_cd_rho": wcd, "l1_p": l1p, "r2_rho": 0.8,
                        "precursor": 0.2 * (1.0 + 1e-5 * (v if isinstance(v, float) else 1))}})
    g = SimpleNamespace(plan=SimpleNamespace(runs=runs), entries=entries)
    assert provenance.suite_sources(g) == []
    ex = dissipation.extra_dissipation(g)
    df = ex.df
    assert len(df) == len(runs)
    mine = df[(df["scheme"] == "MPM") & (df["default"] == "yes")]
    assert mine.set_index("parameter")["value"].to_dict() == {
        "mpm.alpha_u": f"{config_mod.defaults()['mpm']['alpha_u']:g}",
        "mpm.dissipation_kernel": config_mod.defaults()["mpm"]["dissipation_kernel"]}
    mpm_note = next(n for n in ex.notes if n.startswith("sod, MPM, mpm.alpha_u"))
    assert "of the 3 metrics that it moves, the lowest at 0.1 on 2 (L1 ρ, W_cd ρ); " \
        "1 on 1 (L1 P); within 0.1% at every value: precursor" in mpm_note
    assert "L1 ρ spans 1-3 (200.0%)" in mpm_note
    kern = next(n for n in ex.notes if n.startswith("sod, MPM, mpm.dissipation_kernel"))
    assert "of the 1 metrics that it moves, the lowest at hbar on 1 (L1 ρ); within 0.1% at " \
        "every value: L1 P, W_cd ρ, precursor" in kern
    psph_note = next(n for n in ex.notes if n.startswith("sod, P-SPH"))
    assert "not stable at 0.1 (inaccurate" in psph_note
    # The verdicts against the design's values, one per scheme and parameter.
    verdict = {n.split(":")[0]: n for n in ex.notes if n.startswith(("MPM,", "P-SPH,"))}
    assert verdict["MPM, mpm.alpha_u"] == ("MPM, mpm.alpha_u: the default 0.1 leaves docs/schemes.md's "
                                           "1: it changes L1 ρ by -66.7% on sod against "
                                           "docs/schemes.md's 1.")
    assert verdict["MPM, mpm.dissipation_kernel"].endswith(
        "is docs/schemes.md's, but hbar changes L1 ρ by -10.0% on sod, past the 5% bar on both "
        "tubes: the default should move.")
    # P-SPH: 0.1 is inaccurate and cannot count; 0.3 (2.0 against 3.0) clears the bar.
    assert "but 0.3 changes L1 ρ by -33.3% on sod" in verdict["P-SPH, psph.alpha_u"]
    near = df.copy()
    near.loc[near["value"] == "hbar", "L1 ρ"] = 0.97  # a 3 % gain: under the bar
    kern = near[(near["parameter"] == "mpm.dissipation_kernel")]
    assert dissipation.study_verdict(kern, "MPM", "mpm.dissipation_kernel").endswith(
        "keeps docs/schemes.md's value: no other value stable on both tubes lowers L1 ρ by more "
        "than 5% on both (the best, hbar: -3.0% on sod).")


def test_committed_summary_copies_carry_relative_run_dirs(tmp_path):
    """results/summaries/ is committed: a copy names its run relative to the
    results root, never by this machine's absolute path; the rest is as written."""
    rd = tmp_path / "runs" / "sod" / "mpm" / "abc"
    rd.mkdir(parents=True)
    s = {"case": "riemann", "run_dir": str(rd), "wall_s": 0.1234567890123}
    (rd / "summary.json").write_text(json.dumps(s, indent=1))
    out = json.loads(build.portable_summary(rd, tmp_path))
    assert out == {**s, "run_dir": "runs/sod/mpm/abc"}
    s["run_dir"] = "/elsewhere/runs/x"  # outside the root: kept
    (rd / "summary.json").write_text(json.dumps(s, indent=1))
    assert json.loads(build.portable_summary(rd, tmp_path))["run_dir"] == "/elsewhere/runs/x"


def test_contents_links_every_heading_by_githubs_anchor():
    lines = ["# Title", "## Verdicts at a glance", "text", "### Table 3: Sod's shock tube, density",
             "## Figures\n### fig_gr.png", "### Extra: speed–accuracy (`make bench`, 1.0)",
             "## Figures"]
    toc = document.contents(lines)
    assert toc[:2] == ["## Contents", ""]
    assert toc[2:] == [
        "* [Verdicts at a glance](#verdicts-at-a-glance)",
        "  * [Table 3: Sod's shock tube, density](#table-3-sods-shock-tube-density)",
        "* [Figures](#figures)",
        "  * [fig_gr.png](#fig_grpng)",
        "  * [Extra: speed–accuracy (make bench, 1.0)](#extra-speedaccuracy-make-bench-10)",
        "* [Figures](#figures-1)",
    ]


def test_a_one_value_stability_map_is_one_grid_over_every_schemes_values():
    """One swept value: a row per scheme (per variant where a scheme has
    several) over the union of the values, the cells a row did not sweep left
    pale, so the stable ranges line up column by column."""
    from psph_bench.report.studies.stability import fig_stability_maps

    rows = [("mpm", "default", n, "stable" if n >= 18 else "unstable") for n in (10, 18, 40)]
    rows += [("psph", v, n, "infeasible" if v == "spacing" else "stable")
             for v in ("support", "spacing") for n in (13, 18)]
    df = pd.DataFrame(rows, columns=["scheme", "variant", "neighbours", "status"])
    df["config"] = "settling"
    [(name, fig)] = fig_stability_maps(df, ["neighbours"], "fine")
    assert name == "stability_fine_settling.png"
    [ax] = fig.axes
    assert [t.get_text() for t in ax.get_yticklabels()] == ["MPM", "P-SPH (support)",
                                                            "P-SPH (spacing)"]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["10", "13", "18", "40"]
    grid = ax.images[0].get_array()
    assert grid.mask[0, 1] and grid.mask[1, 0] and not grid.mask[0, 0]  # not swept: masked
    assert grid[0, 0] != grid[0, 2]  # unstable at 10, stable at 40
