"""The 2D speed–accuracy front (``--full``): error against loop wall time on Gresho and Sedov.

``configs/sweeps/scenes_tradeoff.yaml`` runs resolution × neighbour count ×
scheme on the Gresho–Chan vortex (error: L1(v_φ)) and the Sedov–Taylor blast
(errors: the binned L1(ρ) for r < 1.2 r_s and the shock-radius error
|r_s − r_exact| / r_exact), issue #15, deliverable 4. Cost is the solver
loop's wall time (``wall_s``; compile time apart). The Pareto set of each
scene and error (:func:`pareto_set`) is every finished run that no other
finished run beats in both time and error.

Output: the extra tables ``scene_tradeoff`` (every run, the errors and the
fronts each is on) and ``scene_pareto`` (the fronts alone), and
``figures/fig_scene_tradeoff.png`` (one panel per scene and error).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from psph_bench.figures import (
    SCHEME_MARKERS,
    colour,
    declutter,
    label,
    plain_log_ticks,
    plt,
    style,
    tag_point,
    wrap,
)
from psph_bench.report.analysis import pareto_mask
from psph_bench.report.gathering import SweepData, summary_relpath
from psph_bench.report.model import Extra
from psph_bench.report.plan import SCHEME_ORDER, SweepSpec
from psph_bench.report.study import Build, Study

SCENE_TRADEOFF_SWEEP = SweepSpec("scene_tradeoff", "sweeps/scenes_tradeoff.yaml",
                                 full_only=True)
#: Runs that reached t_end and so have an error to place on the front.
FINISHED = ("stable", "inaccurate")


@dataclass(frozen=True)
class Front:
    """One panel: a scene (the sweep's config) and the error it is scored by (lower better)."""

    scene: str
    metric: str
    title: str
    axis: str


FRONTS: tuple[Front, ...] = (
    Front("gresho", "l1_vphi", "Gresho–Chan vortex, t = 1", "L1(v_φ), all particles"),
    # The two Sedov panels' titles name their error: the same title twice
    # left only the axis labels to tell them apart.
    Front("sedov", "l1_rho", "Sedov–Taylor blast, t = 0.1: density",
          "binned L1(ρ), r < 1.2 r_s"),
    Front("sedov", "shock_radius_error", "Sedov–Taylor blast, t = 0.1: shock radius",
          "shock-radius error |r_s − r_exact| / r_exact"),
)
METRICS = tuple(dict.fromkeys(f.metric for f in FRONTS))


def _num(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def resolution(n) -> str:
    """A lattice's side as the label of its point ("32²"; the count itself when not square)."""
    n = int(n)
    side = int(round(math.sqrt(n)))
    return f"{side}²" if side * side == n else str(n)


def front_frame(sw: SweepData) -> pd.DataFrame:
    """One row per run: scene, scheme, counts, status, cost and every front's error."""
    recs = []
    for _, r in sw.rows.iterrows():
        s = r["_summary"] or {}
        m = s.get("metrics") or {}
        n = s.get("n_particles")
        recs.append({
            "scene": s.get("config", r.get("config")),
            "scheme": s.get("scheme", r.get("scheme")),
            "neighbours": _num(r.get("neighbours")),
            "N": int(n) if n is not None else None,
            "resolution": resolution(n) if n is not None else "",
            "status": s.get("status", r.get("status")),
            "steps": s.get("steps"),
            "wall_s": _num(s.get("wall_s")),
            "compile_s": _num(s.get("compile_s")),
            "particle_updates_per_s": _num(s.get("particle_updates_per_s")),
            **{k: _num(m.get(k)) for k in METRICS},
            "summary": summary_relpath(s) if s else "",
        })
    return pd.DataFrame.from_records(recs)


def pareto_set(df: pd.DataFrame, metric: str, cost: str = "wall_s",
               by: str = "scene") -> pd.Series:
    """Whether each row is on its group's Pareto set of ``cost`` against ``metric``.

    Within each value of ``by``, a row is on the set when it finished
    (:data:`FINISHED`), has both numbers finite, and no other finished row of
    the group is at least as cheap and as accurate and better in one of them
    (:func:`psph_bench.report.analysis.pareto_mask`). Rows of other statuses,
    or without the numbers, are never on it.
    """
    out = pd.Series(False, index=df.index)
    done = df[df["status"].isin(FINISHED)]
    for _, sub in done.groupby(by):
        mask = pareto_mask(sub[cost].to_numpy(float), sub[metric].to_numpy(float))
        out.loc[sub.index[mask]] = True
    return out


def with_fronts(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with one boolean column ``pareto_<metric>`` per front (its scene's rows only)."""
    df = df.copy()
    for f in FRONTS:
        col = f"pareto_{f.metric}"
        if col not in df:
            df[col] = False
        mine = df["scene"] == f.scene
        df.loc[mine, col] = pareto_set(df[mine], f.metric)
    return df


def _sorted(df: pd.DataFrame) -> pd.DataFrame:
    order = {s: i for i, s in enumerate(SCHEME_ORDER)}
    return (df.assign(_o=df["scheme"].map(lambda s: order.get(s, len(order))))
            .sort_values(["scene", "_o", "neighbours", "N"]).drop(columns="_o")
            .reset_index(drop=True))


def extra_tradeoff(df: pd.DataFrame) -> Extra:
    rows = _sorted(df)
    fronts = [f for f in FRONTS if f.scene in set(rows["scene"])]
    rows["on the Pareto set of"] = [
        ", ".join(f.metric for f in fronts if f.scene == r["scene"] and r[f"pareto_{f.metric}"])
        for _, r in rows.iterrows()]
    keep = ["scene", "scheme", "neighbours", "resolution", "N", "status", "steps", "wall_s",
            "compile_s", "particle_updates_per_s", *METRICS, "on the Pareto set of", "summary"]
    return Extra(
        "scene_tradeoff",
        "Extra: speed–accuracy on the 2D scenes (every run)",
        rows[keep],
        ["Error against the solver loop's wall time (wall_s; compile time apart). "
         "l1_vphi: Gresho's L1(v_φ) over all particles; l1_rho: Sedov's binned L1(ρ) for "
         "r < 1.2 r_s; shock_radius_error: |r_s − r_exact| / r_exact (the density bins are one "
         "lattice spacing wide, so this error moves in steps of a spacing).",
         "A run is on a scene's Pareto set for an error when it finished (stable or "
         "inaccurate) and no other finished run of the scene is both faster and more "
         "accurate; unstable and infeasible runs have no error and are never on it.",
         "Wall times come from whatever load the machine carried while the sweep ran "
         "(one thread per run): compare them within one sweep, not across machines."],
    )


def extra_pareto(df: pd.DataFrame) -> Extra:
    recs = []
    for f in FRONTS:
        sub = df[(df["scene"] == f.scene) & df[f"pareto_{f.metric}"]].sort_values("wall_s")
        for _, r in sub.iterrows():
            recs.append({"scene": f.scene, "error": f.metric, "scheme": r["scheme"],
                         "neighbours": r["neighbours"], "resolution": r["resolution"],
                         "status": r["status"], "wall_s": r["wall_s"], "value": r[f.metric],
                         "summary": r["summary"]})
    out = pd.DataFrame.from_records(recs)
    notes = ["Each scene's Pareto set per error, fastest first: every run in it is the most "
             "accurate of the runs at most that slow."]
    for f in FRONTS:
        sub = out[(out["scene"] == f.scene) & (out["error"] == f.metric)] if len(out) else out
        if len(sub):
            by = sub.groupby("scheme", sort=False).size()
            notes.append(f"{f.scene}, {f.metric}: {len(sub)} runs on the set ("
                         + ", ".join(f"{label(s)} {n}" for s, n in by.items())
                         + f"); the most accurate: {label(sub.iloc[-1]['scheme'])} at "
                         f"{sub.iloc[-1]['resolution']}, N_ngb {sub.iloc[-1]['neighbours']:g} "
                         f"({sub.iloc[-1]['value']:.4g} in {sub.iloc[-1]['wall_s']:.3g} s).")
    return Extra("scene_pareto", "Extra: the speed–accuracy fronts of the 2D scenes", out, notes)


# --- the figure ---------------------------------------------------------------

LINESTYLES = ("-", "--", "-.", ":")


def missing_text(lost: pd.DataFrame) -> str:
    """The runs a panel cannot place, per scheme: "P-SPH 24²@15, 32²@15 (unstable)"."""
    parts = []
    for scheme, g in lost.groupby("scheme", sort=False):
        runs = ", ".join(f"{r.resolution}@{r.neighbours:g}" for r in g.itertuples())
        parts.append(f"{label(scheme)} {runs} ({'/'.join(sorted(set(g['status'])))})")
    return "no error, not shown: " + "; ".join(parts)


def fig_scene_tradeoff(df: pd.DataFrame) -> Figure:
    """Error against loop wall time, log-log, one panel per scene and error.

    One line per scheme and neighbour count through its resolutions (labelled
    by the lattice side); hollow markers failed the case's gate (inaccurate);
    the Pareto set is ringed and joined by a dotted staircase."""
    fronts = [f for f in FRONTS if f.scene in set(df["scene"])]
    with style():
        fig, axes = plt.subplots(1, max(len(fronts), 1), figsize=(5.6 * max(len(fronts), 1), 5.4),
                                 squeeze=False)
        handles: dict[str, Line2D] = {}
        for ax, f in zip(axes[0], fronts, strict=False):
            sub = df[(df["scene"] == f.scene) & df["status"].isin(FINISHED)]
            sub = sub[np.isfinite(sub["wall_s"].astype(float))
                      & np.isfinite(sub[f.metric].astype(float)) & (sub[f.metric] > 0)]
            tags = []
            for scheme in [s for s in SCHEME_ORDER if s in set(sub["scheme"])]:
                mine = sub[sub["scheme"] == scheme]
                counts = sorted(mine["neighbours"].unique())
                for rank, n_ngb in enumerate(counts):
                    line = mine[mine["neighbours"] == n_ngb].sort_values("N")
                    key = f"{label(scheme)}, N_ngb {n_ngb:g}"
                    mk = SCHEME_MARKERS.get(scheme, "o")
                    ax.plot(line["wall_s"], line[f.metric], color=colour(scheme),
                            ls=LINESTYLES[rank % len(LINESTYLES)], lw=1.3)
                    ok = line["status"] == "stable"
                    ax.scatter(line["wall_s"][ok], line[f.metric][ok], marker=mk, s=38,
                               color=colour(scheme), zorder=4)
                    ax.scatter(line["wall_s"][~ok], line[f.metric][~ok], marker=mk, s=38,
                               facecolors="white", edgecolors=colour(scheme), zorder=4)
                    handles.setdefault(key, Line2D([], [], color=colour(scheme), marker=mk,
                                                   ls=LINESTYLES[rank % len(LINESTYLES)],
                                                   label=key))
                    for _, r in line.iterrows():
                        tags.append(tag_point(ax, r["resolution"], (r["wall_s"], r[f.metric]),
                                              colour(scheme)))
            # Say which runs have no point here (they stopped before t_end, or never
            # started): a front without them must not read as if they were slower.
            lost = df[(df["scene"] == f.scene) & ~df["status"].isin(FINISHED)]
            front = sub[pareto_set(sub, f.metric)].sort_values("wall_s")
            if len(front):
                ax.step(front["wall_s"], front[f.metric], where="post", color="k", lw=1.0,
                        ls=":")
                ax.scatter(front["wall_s"], front[f.metric], s=150, facecolors="none",
                           edgecolors="k", lw=1.0, zorder=5)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.autoscale_view()
            if len(sub):
                plain_log_ticks(ax)
            # Under the axis, where no point can hide it; wrapped to the panel's
            # width (one line ran into the next panel's).
            ax.set_xlabel("solver loop wall time (s)"
                          + (f"\n{wrap(missing_text(lost), 60)}" if len(lost) else ""))
            ax.set_ylabel(f.axis)
            ax.set_title(f.title)
            declutter(fig, tags)
        handles["pareto"] = Line2D([], [], color="k", ls=":", marker="o", mfc="none", ms=11,
                                   label="Pareto set (no run both faster and more accurate)")
        handles["hollow"] = Line2D([], [], color="#777777", ls="none", marker="o", mfc="white",
                                   label="hollow: ran, failed the case's gate")
        fig.legend(handles=list(handles.values()), loc="outside lower center",
                   ncol=min(len(handles), 4), fontsize=8)
        fig.suptitle("Speed–accuracy on the 2D scenes (point labels: lattice side)")
    return fig


def build(b: Build) -> None:
    sw = b.g.sweeps.get(SCENE_TRADEOFF_SWEEP.role)
    if sw is None:
        return
    df = with_fronts(front_frame(sw))
    b.extra(extra_tradeoff(df))
    b.extra(extra_pareto(df))
    b.figure(
        "fig_scene_tradeoff.png",
        fig_scene_tradeoff(df),
        "Speed–accuracy on the 2D scenes: each error against the solver loop's wall time, "
        "one line per scheme and neighbour count through the resolutions; the Pareto set "
        "of each panel is ringed.",
    )


STUDY = Study("scene_tradeoff", build, sweeps=(SCENE_TRADEOFF_SWEEP,))
