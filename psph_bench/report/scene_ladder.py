"""A scene's convergence ladder (``Scene.ladder``, the full build's): its
metric at each count per setting beside PySPH's, the fitted slope against the
linear resolution, the figure, and each default's error against a bar
(``Scene.ladder_bars``). Gresho's and Sedov's studies
(:mod:`psph_bench.report.studies.scenes`) call :func:`build_ladder`."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from psph_bench import scene_figures
from psph_bench.report.gathering import Gathered
from psph_bench.report.model import Extra
from psph_bench.report.plan import NO_RESULT
from psph_bench.report.scene_model import (
    DEFAULTS,
    VARIANT,
    Scene,
    exact_of,
    lattice_label,
    metrics_of,
    scene_specs,
    value_of,
)
from psph_bench.report.study import Build


def fit_slope(ns, values) -> float | None:
    """Least-squares slope of ln L1 against ln sqrt(N) (the linear resolution);
    None with fewer than two positive values."""
    pts = [(math.log(math.sqrt(n)), math.log(v)) for n, v in zip(ns, values, strict=True)
           if v is not None and v > 0]
    if len(pts) < 2:
        return None
    x, y = np.array(pts).T
    return float(np.polyfit(x, y, 1)[0])


def ladder_table(sc: Scene, g: Gathered, done: dict) -> tuple[pd.DataFrame, dict]:
    """Per variant (and PySPH's quoted ladders), the ladder metric at each count
    and the fitted slope; with the points for the figure."""
    by: dict[str, dict[int, float | None]] = {}
    schemes: dict[str, str] = {}
    for spec in scene_specs(sc, g):
        side = spec.side
        if side.n not in sc.ladder:
            continue
        s = g.entries[spec.id].summary
        v = None
        if s is not None and s["status"] not in NO_RESULT:
            v = value_of((s.get("metrics") or {}).get(sc.ladder_metric))
        by.setdefault(spec.label, {})[side.n] = v
        schemes[spec.label] = spec.scheme
    recs, points = [], {}
    for label, vals in by.items():
        ns = [n for n in sc.ladder if vals.get(n) is not None]
        recs.append({"setting": label, "source": "suite runs",
                     **{lattice_label(n): vals.get(n) for n in sc.ladder},
                     "slope": fit_slope(ns, [vals[n] for n in ns])})
        points[label] = (schemes[label], {n: vals[n] for n in ns})
    for label, vals in sc.ladder_anchors.items():
        ns = sorted(vals)
        recs.append({"setting": label, "source": "PySPH 1.0b2, quoted (docs/scenes.md)",
                     **{lattice_label(n): vals.get(n) for n in sc.ladder},
                     "slope": fit_slope(ns, [vals[n] for n in ns])})
        points[label] = ("pysph", dict(vals))
    # The figure's legend names a run by the anchor it repeats (short).
    short = {a.peer: a.setting for a in sc.anchors if a.peer}
    measured: dict[str, dict[int, float]] = {}
    for row in sc.peers:  # PySPH run here (make peers), at the counts it ran
        r = done.get(row.run)
        v = value_of(((r or {}).get("metrics") or {}).get(sc.ladder_metric))
        n = (r or {}).get("n_particles")
        if r is None or r["status"] != "done" or v is None or n not in sc.ladder:
            continue
        measured.setdefault(f"{short.get(row.run, row.label)}, run here", {})[n] = v
    for label, vals in measured.items():  # one row and one curve per setting
        ns = sorted(vals)
        recs.append({"setting": label, "source": "PySPH 1.0b2, run here (make peers)",
                     **{lattice_label(n): vals.get(n) for n in sc.ladder},
                     "slope": fit_slope(ns, [vals[n] for n in ns])})
        points[label] = ("pysph_run", dict(vals))
    return pd.DataFrame.from_records(recs), points


def build_ladder(sc: Scene, b: Build, done: dict) -> None:
    df, points = ladder_table(sc, b.g, done)
    have = [lab for lab, (sch, pts) in points.items()
            if sch not in ("pysph", "pysph_run") and len(pts) >= 2]
    name = f"scene_{sc.name}_ladder.png"
    label = next(m.label for m in sc.metrics if m.key == sc.ladder_metric)
    fig = scene_figures.fig_ladder(points, sc.ladder, f"{sc.title}: convergence of {label}", label,
                                   slopes=dict(zip(df["setting"], df["slope"], strict=True)))
    b.figure(name, fig, f"{sc.title}: {label} against the linear resolution √N, "
             "suite runs (coloured), PySPH 1.0b2's quoted values (open) and its runs here by "
             "`make peers` (black), log-log; the legend gives each line's fitted slope.")
    counts = ", ".join(lattice_label(n) for n in sc.ladder)
    notes = [f"The convergence ladder ({counts}), the full build's: slope = least-squares "
             f"d ln ({label}) / d ln √N over the counts with a value (PySPH's quoted "
             "ladders and its runs here by `make peers` fitted the same way)."
             + ("" if have else " No suite setting has two counts in this build: no slope.")]
    bars = closer_ladder_notes(sc, b.g)
    b.extra(Extra(f"scene_{sc.name}_ladder", f"Scene: {sc.title}, convergence ladder", df,
                  notes + bars, figure=name, verdict=" ".join(bars)))


def closer_ladder_notes(sc: Scene, g: Gathered) -> list[str]:
    """Each scheme default's relative error in the metrics of
    ``sc.ladder_bars`` at every ladder count: where along the ladder the bar
    is met."""
    out = []
    for m in sc.metrics:
        bar = sc.ladder_bars.get(m.key)
        if not bar:
            continue
        parts = []
        for variant in DEFAULTS:
            errs = {}
            for spec in scene_specs(sc, g):
                side, e = spec.side, g.entries[spec.id]
                if (side.variant != variant or side.n not in sc.ladder or e.summary is None
                        or e.summary["status"] in NO_RESULT):
                    continue
                got = metrics_of(e)
                v, exact = value_of(got.get(m.key)), exact_of(m, got)
                if v is not None and exact:
                    errs[side.n] = v / exact - 1.0
            label = VARIANT[variant].label
            if not errs:
                parts.append(f"{label}: no value")
                continue
            ok = [lattice_label(n) for n in sorted(errs) if abs(errs[n]) <= bar]
            listing = ", ".join(f"{lattice_label(n)} {100 * x:+.1f} %" for n, x in sorted(errs.items()))
            where = (f"within {100 * bar:g} % at {', '.join(ok)}" if ok
                     else f"outside {100 * bar:g} % at every count")
            parts.append(f"{label}: {listing} ({where})")
        out.append(f"{m.label[:1].upper()}{m.label[1:]} against the exact, relative error "
                   "along the ladder: "
                   + "; ".join(parts) + ".")
    return out
