"""The 2D scenes' sweeps (issue #15, deliverable 4): the sweep files, the Pareto
set, and both full-build studies rendered from a small frozen set of sweep
results (synthetic summaries with known statuses and errors; nothing runs)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
import yaml

from psph_bench import report
from psph_bench import sweeps as sweep_mod
from psph_bench.config import CONFIG_DIR
from psph_bench.report.studies import scene_neighbours, scene_tradeoff
from psph_bench.report.studies.scene_tradeoff import pareto_set
from tests.test_report import _synthetic

SWEEP_FILES = {"gresho_neighbours": 24, "square_neighbours": 24, "scenes_tradeoff": 42}


@pytest.mark.parametrize("name", sorted(SWEEP_FILES))
def test_scene_sweep_files_validate(name):
    """Each sweep file loads, every point resolves, and the grid has the size its cost assumes."""
    sw = sweep_mod.load_sweep(CONFIG_DIR / "sweeps" / f"{name}.yaml")
    points = sweep_mod.expand(sw)
    assert len(points) == SWEEP_FILES[name]
    assert {p.scheme for p in points} == {"mpm", "gsph", "psph"}
    for p in points:
        n = p.cfg["neighbours"][p.scheme]
        assert 8 <= n <= 120 and p.cfg["dimension"] == 2
        assert 256 <= p.cfg["particles"]["n"] <= 2304  # 16^2 .. 48^2: the cost budget
    # P-SPH's counts sit in its 2D lattice window (about 12.3-22.3) where they must run.
    inside = {p.cfg["neighbours"]["psph"] for p in points
              if p.scheme == "psph" and 12.3 < p.cfg["neighbours"]["psph"] < 22.3}
    assert len(inside) >= 2


def test_pareto_set_on_made_up_points():
    df = pd.DataFrame({
        "scene": ["a"] * 6 + ["b"] * 2,
        "status": ["stable", "stable", "inaccurate", "stable", "unstable", "stable",
                   "stable", "stable"],
        "wall_s": [1.0, 2.0, 3.0, 2.5, 0.1, 2.0, 10.0, 20.0],
        "err": [3.0, 1.0, 0.5, 2.0, 0.01, 1.0, 5.0, 1.0],
    })
    on = pareto_set(df, "err").tolist()
    # a: 1 (cheapest), 2 and its exact tie 6 (neither beats the other), 3 (most
    # accurate, inaccurate still has an error); 4 is beaten by 2; 5 is unstable
    # (no error to stand on, however good its number). b: its own front.
    assert on == [True, True, True, False, False, True, True, True]
    df.loc[0, "err"] = math.nan  # an undefined error is never on the set ...
    on = pareto_set(df, "err").tolist()
    assert on[:6] == [False, True, True, False, False, True]
    df.loc[1, "wall_s"] = 0.5  # ... and a run that got faster now beats its tie
    assert pareto_set(df, "err").tolist()[:6] == [False, True, True, False, False, False]


def test_scheme_range_uses_the_lowest_gate_metric_as_best():
    rows = pd.DataFrame({"neighbours": [8, 12, 18, 27, 40, 60],
                         "status": ["unstable", "stable", "stable", "inaccurate", "stable",
                                    "stable"],
                         "l1_vphi": [math.nan, 0.2, 0.15, 0.3, 0.05, 0.08]})
    # The best stable count is 40 (lowest L1); the range is its contiguous run, 40-60,
    # not 12-18 (which a higher-is-better reading would pick).
    assert scene_neighbours.scheme_range(rows, "l1_vphi") == (40, 60, 40)


#: Synthetic outcomes: (scene, scheme) -> {count: (status, gate metric)}.
NEIGHBOURS = {
    ("gresho", "mpm"): {8: ("unstable", None), 40: ("stable", 0.12), 120: ("inaccurate", 0.3)},
    ("gresho", "psph"): {12: ("infeasible", None), 15: ("inaccurate", 0.35),
                         20: ("stable", 0.2)},
    ("square", "mpm"): {8: ("stable", 0.05), 40: ("stable", 0.02), 120: ("stable", 0.03)},
    ("square", "psph"): {12: ("infeasible", None), 15: ("stable", 0.01),
                         20: ("inaccurate", 0.2)},
}


def _write(path, data) -> str:
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return str(path)


@pytest.fixture(scope="module")
def scene_tree(tmp_path_factory):
    base = tmp_path_factory.mktemp("scene_sweeps")
    root = base / "results"
    root.mkdir()
    nb = {}
    for scene in ("gresho", "square"):
        nb[scene] = _write(base / f"{scene}_nb.yaml", {
            "name": f"{scene}_nb", "base": str(CONFIG_DIR / f"{scene}.yaml"),
            "schemes": ["mpm", "psph"],
            "grid": {"neighbours": {s: sorted(NEIGHBOURS[(scene, s)]) for s in ("mpm", "psph")}},
        })
    trade = _write(base / "trade.yaml", {
        "name": "trade", "schemes": ["mpm", "psph"],
        "parts": [
            {"label": "gresho", "base": str(CONFIG_DIR / "gresho.yaml"),
             "grid": {"particles.n": [256, 576], "neighbours": {"mpm": [20, 40], "psph": [15]}}},
            {"label": "sedov", "base": str(CONFIG_DIR / "sedov.yaml"),
             "grid": {"particles.n": [576, 1024], "neighbours": {"mpm": [40], "psph": [15]}}},
        ],
    })
    for scene, path in nb.items():
        for p in sweep_mod.expand(sweep_mod.load_sweep(path), root):
            n = p.cfg["neighbours"][p.scheme]
            status, value = NEIGHBOURS[(scene, p.scheme)][n]
            key = "l1_vphi" if scene == "gresho" else "v_rms"
            metrics = {} if value is None else {key: value, "l1_vphi_rest": 0.25, "escaped": 0}
            _synthetic(p.cfg, p.scheme, root, status, f"synthetic {status}", metrics=metrics,
                       wall_s=0.01 * n)
    for p in sweep_mod.expand(sweep_mod.load_sweep(trade), root):
        n, n_ngb = p.cfg["particles"]["n"], p.cfg["neighbours"][p.scheme]
        k = 1.0 if p.scheme == "mpm" else 3.0   # P-SPH: slower and less accurate, never on a front
        err = k * 10.0 / math.sqrt(n) * (40.0 / n_ngb) ** 0.25
        metrics = ({"l1_vphi": err} if p.cfg["case"] == "gresho"
                   else {"l1_rho": err, "shock_radius_error": err / 10.0})
        _synthetic(p.cfg, p.scheme, root, "stable", "synthetic", metrics=metrics,
                   wall_s=k * n * math.sqrt(n_ngb) / 1e4, steps=100)
    specs = (report.SweepSpec(scene_neighbours.SCENES[0].spec.role, nb["gresho"], full_only=True),
             report.SweepSpec(scene_neighbours.SCENES[1].spec.role, nb["square"], full_only=True),
             report.SweepSpec(scene_tradeoff.SCENE_TRADEOFF_SWEEP.role, trade, full_only=True))
    return root, report.Plan((), specs)


def test_scene_studies_only_in_the_full_build(scene_tree):
    root, plan = scene_tree
    assert report.build_report(root, plan=plan, full=False, quiet=True) == []
    assert not list((root / "tables").glob("extra_scene_*"))
    assert not (root / "figures" / "fig_scene_neighbours.png").exists()


def test_scene_studies_render_from_frozen_sweeps(scene_tree):
    root, plan = scene_tree
    assert report.build_report(root, plan=plan, full=True, quiet=True) == []
    rng = pd.read_csv(root / "tables" / "extra_scene_neighbours.csv", keep_default_na=False)
    got = {(r["scene"], r["scheme"]): (r["stable range"], str(r["best count"]))
           for _, r in rng.iterrows()}
    assert got == {("gresho", "mpm"): ("40–40", "40.0"), ("gresho", "psph"): ("20–20", "20.0"),
                   ("square", "mpm"): ("8–120", "40.0"), ("square", "psph"): ("15–15", "15.0")}
    runs = pd.read_csv(root / "tables" / "extra_scene_neighbours_runs.csv")
    assert len(runs) == sum(len(v) for v in NEIGHBOURS.values())
    trade = pd.read_csv(root / "tables" / "extra_scene_tradeoff.csv", keep_default_na=False)
    assert len(trade) == 6 + 4
    # Some MPM run beats each P-SPH run in both time and error: the fronts are MPM's alone,
    # each faster run on it less accurate than the next.
    pareto = pd.read_csv(root / "tables" / "extra_scene_pareto.csv")
    assert set(pareto["scheme"]) == {"mpm"}
    assert set(pareto["error"]) == {"l1_vphi", "l1_rho", "shock_radius_error"}
    g = pareto[pareto["error"] == "l1_vphi"]
    assert np.all(np.diff(g["wall_s"]) > 0) and np.all(np.diff(g["value"]) < 0)
    md = (root / "REPORT.md").read_text()
    for fig in ("fig_scene_neighbours.png", "fig_scene_tradeoff.png"):
        assert (root / "figures" / fig).read_bytes().startswith(b"\x89PNG")
        assert fig in md


def test_front_panels_name_the_runs_they_cannot_place():
    lost = pd.DataFrame({"scheme": ["psph", "psph", "gsph"], "resolution": ["24²", "32²", "16²"],
                         "neighbours": [15.0, 15.0, 20.0],
                         "status": ["unstable", "infeasible", "unstable"]})
    text = scene_tradeoff.missing_text(lost)
    assert text == ("no error, not shown: P-SPH 24²@15, 32²@15 (infeasible/unstable); "
                    "GSPH 16²@20 (unstable)")
