"""Sedov's scaling study (report/studies/sedov_scaling.py) on a synthetic tree.

The summaries are the test's own (no solver runs): radii made up so that
each error and ratio below is known, and P-SPH unstable.
"""

from __future__ import annotations

import io as io_

import pandas as pd
import pytest

from psph_bench.report import Plan, gather, render
from psph_bench.report.studies import sedov_scaling as study
from tests.test_report_scenes import _write

#: Exact radii at (E, t) = (1, 0.1), (0.5, 0.1), (1, 0.05): 1.1538 (E t^2)^(1/4).
EXACT = {"base": 0.3649, "e0.5": 0.3649 * 0.5 ** 0.25, "t0.05": 0.3649 * 0.5 ** 0.5}
#: Made-up peak radii over the exact: MPM 2 % short everywhere (the scaling exact),
#: GSPH 4 % short at the base and 1 % short at E = 0.5 (its ratio 3.1 % long).
OFF = {"mpm": {"base": 0.98, "e0.5": 0.98, "t0.05": 0.98},
       "gsph": {"base": 0.96, "e0.5": 0.99, "t0.05": 0.96}}


def _key(spec):
    return study._key(spec)


def _tree(root):
    plan = Plan(tuple(dict.fromkeys(study.study_runs())))
    for spec in plan.runs:
        if spec.full_only:
            continue
        variant, change, _ = _key(spec)
        if variant == "psph":
            _write(spec, root, {}, "unstable", "synthetic: energy off")
            continue
        rx = EXACT[change]
        r = OFF[variant][change] * rx
        _write(spec, root, {"shock_radius": r, "shock_radius_exact": rx,
                            "shock_radius_front": 1.01 * rx})
    return plan


def test_runs_are_the_scene_defaults_and_their_changes():
    runs = study.study_runs()
    bases = study._base_runs()
    assert {r.side.variant for r in bases} == {"mpm", "gsph", "psph"}
    assert len(runs) == 3 * len(bases)
    for base in bases:
        mine = [r for r in runs if r.scheme == base.scheme and r.full_only == base.full_only
                and _key(r)[2] == base.side.n]
        assert base in mine  # the scene's own run is the base, not a copy of it
        extra = {tuple(r.overrides[len(base.overrides):]) for r in mine if r != base}
        assert extra == {("energy=0.5",), ("t_end=0.05",)}


def test_frame_errors_ratios_and_verdicts(tmp_path):
    root = tmp_path / "results"
    plan = _tree(root)
    g = gather(plan, root, full=False)
    files, _ = render(g)
    df = pd.read_csv(io_.BytesIO(files["tables/extra_sedov_scaling.csv"]))
    assert set(df["N"]) == {"32²"}  # the full build's 104² not made: no row
    gsph = df[df["scheme"] == "GSPH"].set_index("change")
    assert gsph.loc["E = 1, t = 0.1", "radius error %"] == pytest.approx(-4.0)
    assert gsph.loc["E = 0.5", "ratio to base"] == pytest.approx(0.99 / 0.96 * 0.5 ** 0.25)
    assert gsph.loc["E = 0.5", "exact ratio"] == pytest.approx(0.5 ** 0.25)
    assert gsph.loc["E = 0.5", "scaling error %"] == pytest.approx(100 * (0.99 / 0.96 - 1))
    assert gsph.loc["t = 0.05", "scaling error %"] == pytest.approx(0.0, abs=1e-9)
    assert pd.isna(gsph.loc["E = 1, t = 0.1", "scaling error %"])
    mpm = df[df["scheme"] == "MPM"]
    assert mpm["scaling error %"].dropna().abs().max() < 1e-9
    lines = study.verdicts(df)
    assert lines[0].startswith("MPM at 32²: the peak radius is within 3 % of the exact r_s in "
                               "3 of 3")
    assert "exact scaling within 3 % in 2 of 2 changes" in lines[0]
    assert "in 1 of 3 (E, t) (worst -4.0 %)" in lines[1]
    assert "in 1 of 2 changes (worst +3.1 %)" in lines[1]
    assert lines[2] == "P-SPH at 32²: no radius measured (unstable)."
    assert "figures/fig_sedov_scaling.png" in files
