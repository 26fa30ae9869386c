"""Sedov's scaling, r_s ∝ (E t²/ρ)^(1/4): the blast again at half the energy and half the time.

Issue #15 asks Sedov's measured shock radius within 3 % of the exact one,
and within 3 % of the exact scaling when ``energy`` and ``t_end`` change.
The scene study (``extra_scene_sedov``) runs E = 1 to t = 0.1; this one runs
each scheme's default again at E = 0.5 and at t = 0.05, at the scene's
counts (32² in the default build, the anchor's 104² in the full one), and
sets each radius beside the exact one and each ratio to the E = 1, t = 0.1
run beside the exact ratio, (E t²)^(1/4) over the base's: 0.8409 and
0.7071. The radius is the scene's ``shock_radius`` (the binned density's
peak, as the issue names it), with the front (``shock_radius_front``, the
scene's quality gate) beside it. A shorter time puts fewer spacings behind
the shock, so the bar is harder there at a fixed count.

Output: ``extra_sedov_scaling`` and ``figures/fig_sedov_scaling.png`` (each
radius's error against the exact radius, per scheme and count).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import matplotlib.pyplot as plt
import pandas as pd
from matplotlib.figure import Figure

from psph_bench.figures import SCHEME_COLOURS, style
from psph_bench.report.gathering import summary_relpath
from psph_bench.report.model import Extra, extra_fmt, scheme_label
from psph_bench.report.plan import NO_RESULT, RunSpec
from psph_bench.report.scene_model import (
    DEFAULTS,
    SceneRun,
    lattice_label,
    metrics_of,
    value_of,
)
from psph_bench.report.studies.scenes import SCENES, scene_runs
from psph_bench.report.study import Build, Study

#: Issue #15's bar on the radius and on the scaling (relative).
BAR = 0.03
ROLE = "sedov_scaling_"  # role prefix of the study's runs (an id, never parsed)


@dataclass(frozen=True)
class Change:
    """One (E, t) of the study: its ``--set`` items beside the base run's."""

    key: str
    label: str
    overrides: tuple[str, ...]


BASE = Change("base", "E = 1, t = 0.1", ())
CHANGES = (BASE, Change("e0.5", "E = 0.5", ("energy=0.5",)),
           Change("t0.05", "t = 0.05", ("t_end=0.05",)))


def _base_runs() -> list[RunSpec]:
    """The Sedov scene's runs of each scheme's default at its default and
    anchor counts (not along its convergence ladder: the scaling is judged
    where the radius is, and three changes per ladder rung would triple it)."""
    sc = SCENES["sedov"]
    return [r for r in scene_runs(sc)
            if r.side.variant in DEFAULTS and r.side.n in (sc.default_n, *sc.full_n)]


def study_runs() -> list[RunSpec]:
    """The base runs themselves (the scene's, so the same runs) and each change of them."""
    out = []
    for base in _base_runs():
        for ch in CHANGES:
            out.append(base if ch is BASE else replace(
                base, role=f"{ROLE}{base.side.variant}_{ch.key}_{base.side.n}",
                overrides=(*base.overrides, *ch.overrides), label=f"{base.label}, {ch.label}",
                side=(base.side.variant, ch.key, base.side.n)))
    return out


def _key(spec: RunSpec) -> tuple[str, str, int]:
    """(variant, change, n): a base run is the scene's own (its side a SceneRun)."""
    return ((spec.side.variant, BASE.key, spec.side.n) if isinstance(spec.side, SceneRun)
            else spec.side)


def _radii(e) -> tuple[float | None, float | None, float | None]:
    """(peak radius, exact r_s, front) of a run with a result; Nones otherwise."""
    s = e.summary if e is not None else None
    m = metrics_of(e) if s and s["status"] not in NO_RESULT else {}
    return tuple(value_of(m.get(k)) for k in ("shock_radius", "shock_radius_exact",
                                                "shock_radius_front"))


def _pct(v: float | None) -> float | None:
    return None if v is None else 100.0 * v


def frame(b: Build) -> pd.DataFrame | None:
    """One row per scheme, count and (E, t); the ratios to that scheme's base run."""
    planned = {spec.id for spec in b.g.plan.runs}
    runs = {_key(spec): b.g.entries[spec.id] for spec in study_runs() if spec.id in planned}
    if not any(e.summary for e in runs.values()):
        return None
    labels = {ch.key: ch.label for ch in CHANGES}
    recs = []
    # Grouped by count, then scheme, then (E, t): the order study_runs lists them in.
    for (variant, change, n), e in sorted(runs.items(), key=lambda kv: kv[0][2]):
        s = e.summary
        if s is None and not b.g.full and n != SCENES["sedov"].default_n:
            continue  # the full build's count, not made here
        r, rx, front = _radii(e)
        rb, rbx, _ = _radii(runs.get((variant, BASE.key, n)))
        ratio = r / rb if r is not None and rb else None
        ratio_x = rx / rbx if rx is not None and rbx else None
        recs.append({
            "scheme": scheme_label(variant), "N": lattice_label(n), "change": labels[change],
            "status": (s or {}).get("status", "not run"),
            "shock radius": r, "exact r_s": rx,
            "radius error %": _pct(r / rx - 1.0) if r is not None and rx else None,
            "front": front,
            "front error %": _pct(front / rx - 1.0) if front is not None and rx else None,
            "ratio to base": ratio if change != BASE.key else None,
            "exact ratio": ratio_x if change != BASE.key else None,
            "scaling error %": (_pct(ratio / ratio_x - 1.0) if change != BASE.key
                                and ratio is not None and ratio_x else None),
            "wall s": (s or {}).get("wall_s"),
            "summary": summary_relpath(s) if s else None,
        })
    return pd.DataFrame.from_records(recs)


def _within(v) -> bool:
    return abs(v) <= 100.0 * BAR


def verdicts(df: pd.DataFrame) -> list[str]:
    """Per scheme and count: how many radii and ratios are within the 3 % bar."""
    out = []
    for (scheme, n), part in df.groupby(["scheme", "N"], sort=False):
        rad = [v for v in part["radius error %"] if value_of(v) is not None]
        sca = [v for v in part["scaling error %"] if value_of(v) is not None]
        if not rad:
            why = ", ".join(sorted(set(part["status"])))
            out.append(f"{scheme} at {n}: no radius measured ({why}).")
            continue
        worst_r = max(rad, key=abs)
        text = (f"{scheme} at {n}: the peak radius is within {100 * BAR:g} % of the exact r_s in "
                f"{sum(map(_within, rad))} of {len(rad)} (E, t) (worst {worst_r:+.1f} %)")
        if sca:
            worst_s = max(sca, key=abs)
            text += (f"; its ratio to {BASE.label} follows the exact scaling within {100 * BAR:g} % in "
                     f"{sum(map(_within, sca))} of {len(sca)} changes (worst {worst_s:+.1f} %)")
        out.append(text + ".")
    return out


def fig_scaling(df: pd.DataFrame) -> Figure:
    """Each radius's error against the exact r_s: peak filled, front open, per scheme."""
    counts = list(dict.fromkeys(df["N"]))
    with style():
        fig, axes = plt.subplots(1, len(counts), figsize=(max(6.4, 4.6 * len(counts)), 4.4),
                                 sharey=True, squeeze=False)
        for ax, n in zip(axes[0], counts, strict=True):
            part = df[df["N"] == n]
            ax.axhspan(-100 * BAR, 100 * BAR, color="#eeeeee", zorder=0,
                       label="the 3 % bar")
            ax.axhline(0.0, color="#999999", lw=0.8)
            for scheme in DEFAULTS:
                rows = part[part["scheme"] == scheme_label(scheme)]
                rows = rows[rows["exact r_s"].notna()]
                if rows.empty:
                    continue
                colour = SCHEME_COLOURS[scheme]
                for col, mk, mfc, what in (("radius error %", "o", colour, "density peak"),
                                           ("front error %", "s", "white", "front")):
                    ok = rows[rows[col].notna()]
                    if not ok.empty:
                        ax.plot(ok["exact r_s"], ok[col].astype(float), mk + "-", color=colour,
                                mfc=mfc, label=f"{scheme_label(scheme)}, {what}")
                for _, r in rows.iterrows():
                    if value_of(r["radius error %"]) is not None:
                        ax.annotate(r["change"], (r["exact r_s"], r["radius error %"]),
                                    textcoords="offset points", xytext=(4, 4), fontsize=7,
                                    color=colour)
            ax.set_title(f"Sedov–Taylor {n}: shock radius at three (E, t)")
            ax.set_xlabel("exact shock radius r_s = 1.1538 (E t²/ρ)^(1/4)")
            ax.margins(x=0.15)  # room for the (E, t) tags at both ends
        axes[0][0].set_ylabel("measured / exact − 1 (%)")
        handles, labels = axes[0][0].get_legend_handles_labels()
        fig.legend(handles, labels, fontsize=8, loc="outside lower center", ncol=3,
                   frameon=False)
    return fig


def build(b: Build) -> None:
    df = frame(b)
    if df is None:
        return
    lines = verdicts(df)
    name = "fig_sedov_scaling.png"
    b.figure(name, fig_scaling(df), "Sedov–Taylor at E = 1, t = 0.1, at E = 0.5 and at t = "
             "0.05: each scheme's shock radius (filled: the binned density's peak; open: the "
             "front) relative to the exact r_s; grey band: issue #15's 3 %.")
    notes = [*lines,
             "radius error: the peak's over the exact r_s; scaling error: the ratio of the "
             "peak to the same scheme's E = 1, t = 0.1 peak, over the exact ratio (E t²)^(1/4) "
             "/ (0.1²)^(1/4); the front is the scene's quality gate (extra_scene_sedov). "
             f"Default build: {lattice_label(SCENES['sedov'].default_n)}; the full build adds "
             + ", ".join(lattice_label(n) for n in SCENES["sedov"].full_n)
             + f". {extra_fmt(BAR * 100)} % is issue #15's bar for both."]
    b.extra(Extra("sedov_scaling", "Extra: Sedov's scaling with energy and time",
                  df, notes, figure=name, intro=" ".join(__doc__.split("\n\n")[1].split()),
                  verdict=" ".join(lines)))


STUDY = Study("sedov_scaling", build, runs=tuple(study_runs()))
