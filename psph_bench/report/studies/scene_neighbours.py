"""Stable neighbour ranges on the 2D scenes (``--full``): Table 1's question asked in a flow.

The paper's Table 1 measures each scheme's stable neighbour range on the
settling test, at rest. Here the same question is asked of the Gresho–Chan
vortex (``configs/sweeps/gresho_neighbours.yaml``) and the
pressure-equilibrium square (``configs/sweeps/square_neighbours.yaml``),
every scheme over 8–120 neighbours (issue #15, deliverable 4).

"Stable" is each case's own quality gate (the run's ``stable`` status): the
run reached t_end, no outcome stopped it, and

* Gresho: the vortex is still there, L1(v_φ) below a gas at rest's
  (``cases/gresho.py``);
* the square: at most 5 % of the dense particles escaped and v_rms < 0.1
  (``cases/square.py``).

The range is the sweeps package's one rule (:func:`psph_bench.sweeps.stable_range`):
the contiguous run of stable counts around the best one, here the stable
count with the lowest gate metric (L1(v_φ), v_rms). Output: the extra table
``scene_neighbours`` (one row per scene and scheme, beside the paper's
Table 1 range at rest), ``scene_neighbours_runs`` (every run) and
``figures/fig_scene_neighbours.png``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter

from psph_bench import sweeps
from psph_bench.cases import square as square_case
from psph_bench.figures import (
    SCHEME_MARKERS,
    STATUS_COLOURS,
    STATUS_ORDER,
    colour,
    label,
    plt,
    status_of,
    style,
)
from psph_bench.report.gathering import SweepData, summary_relpath
from psph_bench.report.model import Extra, fmt_num
from psph_bench.report.plan import SCHEME_ORDER, SweepSpec
from psph_bench.report.study import Build, Study


@dataclass(frozen=True)
class Scene:
    """One scene's neighbour sweep and the gate metric its stable range is judged by."""

    name: str
    title: str
    spec: SweepSpec
    metric: str        # the gate's metric, lower is better (picks the best count)
    metric_label: str
    gate: str          # the gate in words (table notes, figure)


SCENES: tuple[Scene, ...] = (
    Scene("gresho", "Gresho–Chan vortex",
          SweepSpec("scene_neighbours_gresho", "sweeps/gresho_neighbours.yaml", full_only=True),
          "l1_vphi", "L1(v_φ)",
          "ran to t_end and L1(v_φ) < a gas at rest's (the vortex is still there)"),
    Scene("square", "pressure-equilibrium square",
          SweepSpec("scene_neighbours_square", "sweeps/square_neighbours.yaml", full_only=True),
          "v_rms", "v_rms",
          f"ran to t_end, at most {100 * square_case.GATE_ESCAPED:g} % of the dense particles "
          f"escaped and v_rms < {square_case.GATE_V_RMS:g}"),
)
#: One letter per status in the table's "statuses" column.
STATUS_LETTER = {"stable": "S", "inaccurate": "I", "unstable": "U", "infeasible": "X",
                 "timeout": "T"}


def _num(v) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return math.nan
    return f


def scene_frame(sw: SweepData, scene: Scene) -> pd.DataFrame:
    """One row per run of a scene's neighbour sweep: count, status, gate metric, cost."""
    recs = []
    for _, r in sw.rows.iterrows():
        s = r["_summary"] or {}
        m = s.get("metrics") or {}
        recs.append({
            "scene": scene.name,
            "scheme": s.get("scheme", r.get("scheme")),
            "neighbours": _num(r.get("neighbours")),
            "status": s.get("status", r.get("status")),
            "reason": s.get("status_reason", r.get("status_reason")),
            scene.metric: _num(m.get(scene.metric)),
            "l1_vphi_rest": _num(m.get("l1_vphi_rest")),
            "escaped": _num(m.get("escaped")),
            "neighbours_mean": _num(s.get("neighbours_mean")),
            "t_reached": _num(s.get("t_reached")),
            "steps": s.get("steps"),
            "wall_s": _num(s.get("wall_s")),
            "summary": summary_relpath(s) if s else "",
        })
    df = pd.DataFrame.from_records(recs)
    return df.sort_values(["scheme", "neighbours"], key=_scheme_key).reset_index(drop=True)


def _scheme_key(col: pd.Series) -> pd.Series:
    if col.name != "scheme":
        return col
    order = {s: i for i, s in enumerate(SCHEME_ORDER)}
    return col.map(lambda s: order.get(s, len(order)))


def scheme_range(rows: pd.DataFrame, metric: str) -> tuple:
    """(lo, hi, best) of one scheme's runs by :func:`psph_bench.sweeps.stable_range`.

    The best count is the stable one with the lowest ``metric``: stable_range
    takes a higher-is-better metric other than the order parameter, so it is
    handed the negated value as ``score``.
    """
    recs = [{"neighbours": r["neighbours"], "status": r["status"], "score": -r[metric]}
            for r in rows.to_dict("records")]
    return sweeps.stable_range(recs, "neighbours", metric="score")


def _range_text(lo, hi) -> str:
    return "none stable" if lo is None else f"{fmt_num(lo)}–{fmt_num(hi)}"


def extra_ranges(frames: dict[str, pd.DataFrame], paper: dict) -> Extra:
    """Per scene and scheme: the stable range, its best count and the paper's Table 1 range."""
    recs, verdicts = [], []
    for scene in SCENES:
        df = frames.get(scene.name)
        if df is None:
            continue
        for scheme, rows in df.groupby("scheme", sort=False):
            lo, hi, best = scheme_range(rows, scene.metric)
            p_lo, p_hi = paper.get(scheme, (None, None))
            at_best = rows.loc[rows["neighbours"] == best, scene.metric] if best is not None \
                else pd.Series(dtype=float)
            covers = ("—" if lo is None or p_lo is None else
                      "yes" if lo <= p_lo and hi >= p_hi else
                      "overlaps" if lo <= p_hi and hi >= p_lo else "no")
            recs.append({
                "scene": scene.name,
                "scheme": scheme,
                "counts swept": f"{fmt_num(rows['neighbours'].min())}–"
                                f"{fmt_num(rows['neighbours'].max())} ({len(rows)})",
                "stable range": _range_text(lo, hi),
                "width": (hi - lo) if lo is not None else None,
                "best count": best,
                "gate metric at best": float(at_best.iloc[0]) if len(at_best) else None,
                "statuses (count:status)": " ".join(
                    f"{fmt_num(n)}:{STATUS_LETTER.get(st, '?')}"
                    for n, st in zip(rows["neighbours"], rows["status"], strict=True)),
                "paper's Table 1 range (settling, at rest)":
                    f"{p_lo}–{p_hi}" if p_lo is not None else "—",
                "covers the paper's": covers,
            })
            verdicts.append(f"{scene.title}, {label(scheme)}: "
                            + (f"stable {_range_text(lo, hi)}" if lo is not None
                               else "no stable count")
                            + (f" (best {fmt_num(best)})" if best is not None else "")
                            + (f"; the paper's range at rest is {p_lo}–{p_hi}"
                               if p_lo is not None else ""))
    gates = [f"{scene.title}: {scene.gate}; best = the stable count with the lowest "
             f"{scene.metric_label}" for scene in SCENES if scene.name in frames]
    return Extra(
        "scene_neighbours",
        "Extra: stable neighbour range on the 2D scenes (Table 1's question in a flow)",
        pd.DataFrame.from_records(recs),
        ["\"Stable\" is the case's own quality gate (the run's status): " + "; ".join(gates)
         + ". The range is the contiguous run of stable counts around the best "
         "(psph_bench.sweeps.stable_range, as Table 1). Statuses: S stable, I inaccurate "
         "(ran, failed the gate), U unstable, X infeasible (P-SPH's lattice calibration "
         "admits about 12.3–22.3 neighbours in 2D), T timeout.",
         "The paper's range is Table 1's, measured on the settling test at rest; \"covers\" "
         "compares the two."] + verdicts,
    )


def extra_runs(frames: dict[str, pd.DataFrame]) -> Extra:
    cols = ["scene", "scheme", "neighbours", "status", "reason", "l1_vphi", "v_rms",
            "escaped", "neighbours_mean", "t_reached", "steps", "wall_s", "summary"]
    df = pd.concat(list(frames.values()), ignore_index=True)
    df = df[[c for c in cols if c in df.columns]]
    return Extra("scene_neighbours_runs",
                 "Extra: every run of the scene neighbour sweeps",
                 df, ["wall_s: the solver loop's wall time, compile time apart (machine load "
                      "varies between runs)."])


# --- the figure ---------------------------------------------------------------


def fig_scene_neighbours(frames: dict[str, pd.DataFrame], paper: dict) -> Figure:
    """Per scene (columns): the status of each run per scheme with its stable range
    and the paper's Table 1 range (top), the gate metric against the count (bottom)."""
    scenes = [s for s in SCENES if s.name in frames]
    with style():
        fig, axes = plt.subplots(2, len(scenes), figsize=(6.4 * len(scenes), 7.4),
                                 squeeze=False, height_ratios=(1.0, 1.25))
        for k, scene in enumerate(scenes):
            df = frames[scene.name]
            schemes = list(dict.fromkeys(df["scheme"]))
            top, bottom = axes[0, k], axes[1, k]
            for j, scheme in enumerate(schemes):
                rows = df[df["scheme"] == scheme]
                y = len(schemes) - 1 - j
                lo, hi, best = scheme_range(rows, scene.metric)
                if lo is not None:
                    top.plot([lo, hi], [y + 0.2] * 2, color=colour(scheme), lw=5, alpha=0.55,
                             solid_capstyle="butt")
                    top.plot([best], [y + 0.2], marker="*", ms=11, color=colour(scheme),
                             mec="k", mew=0.5, zorder=5)
                pr = paper.get(scheme)
                if pr:
                    top.plot(pr, [y - 0.22] * 2, color="#999999", lw=3, solid_capstyle="butt")
                top.scatter(rows["neighbours"], np.full(len(rows), y),
                            c=[STATUS_COLOURS[status_of(s)] for s in rows["status"]], s=46,
                            edgecolors="#333333", linewidths=0.6, zorder=4)
                # Only runs that reached t_end: a broken run's last state is scored
                # too, but its number says nothing about the count.
                ran = rows[np.isfinite(rows[scene.metric].astype(float))
                           & rows["status"].isin(("stable", "inaccurate"))]
                ok = ran["status"] == "stable"
                bottom.plot(ran["neighbours"], ran[scene.metric], color=colour(scheme), lw=1.2,
                            label=label(scheme))
                bottom.scatter(ran["neighbours"][ok], ran[scene.metric][ok],
                               marker=SCHEME_MARKERS.get(scheme, "o"), color=colour(scheme),
                               s=36, zorder=4)
                bottom.scatter(ran["neighbours"][~ok], ran[scene.metric][~ok],
                               marker=SCHEME_MARKERS.get(scheme, "o"), facecolors="white",
                               edgecolors=colour(scheme), s=36, zorder=4)
            top.set_yticks(range(len(schemes)))
            top.set_yticklabels([label(s) for s in schemes][::-1])
            top.set_ylim(-0.7, len(schemes) - 0.3)
            top.grid(axis="y", visible=False)
            top.set_title(f"{scene.title}: status per neighbour count")
            if scene.name == "gresho":
                rest = df["l1_vphi_rest"].astype(float)
                if np.isfinite(rest).any():
                    bottom.axhline(float(np.nanmean(rest)), color="k", ls=":", lw=1.0,
                                   label="gate: a gas at rest's L1(v_φ) (mean of the runs')")
            elif scene.name == "square":
                bottom.axhline(square_case.GATE_V_RMS, color="k", ls=":", lw=1.0,
                               label=f"gate: v_rms = {square_case.GATE_V_RMS:g}")
                bottom.set_yscale("log")
            bottom.set_ylabel(f"{scene.metric_label} at t_end")
            bottom.set_title(f"{scene.title}: {scene.metric_label} (hollow: failed the gate)")
            bottom.legend(fontsize=8)
            counts = _thin(sorted(set(df["neighbours"].dropna()) | {375.0}))
            for ax in (top, bottom):
                ax.set_xscale("log")
                ax.set_xlabel("target neighbour count N_ngb")
                # The swept counts (and the paper's edges) as plain ticks, not decades.
                ax.set_xticks(counts, minor=False)
                ax.set_xticks([], minor=True)
                ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _p: f"{v:g}"))
                ax.tick_params(axis="x", labelsize=7.5)
            bottom.set_xlim(top.get_xlim())
        present = [s for s in STATUS_ORDER
                   if s in {status_of(x) for df in frames.values() for x in df["status"]}]
        handles = [Line2D([], [], ls="none", marker="o", ms=7, mfc=STATUS_COLOURS[s],
                          mec="#333333", label=s) for s in present]
        handles += [
            Line2D([], [], color="#777777", lw=5, alpha=0.55, label="measured stable range"),
            Line2D([], [], ls="none", marker="*", ms=10, color="#777777", mec="k",
                   label="best count (lowest gate metric)"),
            Line2D([], [], color="#999999", lw=3, label="paper's Table 1 range (settling)"),
        ]
        fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 5),
                   fontsize=8.5)
    return fig


def _thin(ticks: list[float], ratio: float = 1.25) -> list[float]:
    """Ticks at least ``ratio`` apart (P-SPH's dense counts would print over each other)."""
    out: list[float] = []
    for t in ticks:
        if not out or t >= ratio * out[-1] or t == ticks[-1]:
            if out and t == ticks[-1] and t < ratio * out[-1]:
                out.pop()
            out.append(t)
    return out


def build(b: Build) -> None:
    frames = {sc.name: scene_frame(b.g.sweeps[sc.spec.role], sc)
              for sc in SCENES if sc.spec.role in b.g.sweeps}
    if not frames:
        return
    paper = b.paper["table1"]["stable_range"]
    b.extra(extra_ranges(frames, paper))
    b.extra(extra_runs(frames))
    b.figure(
        "fig_scene_neighbours.png",
        fig_scene_neighbours(frames, paper),
        "Stable neighbour range on the 2D scenes: the status of every run per scheme and "
        "count, the measured stable range (bar, best count starred) beside the paper's "
        "Table 1 range at rest (grey); below, the gate metric against the count.",
    )


STUDY = Study("scene_neighbours", build, sweeps=tuple(sc.spec for sc in SCENES))
