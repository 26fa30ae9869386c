"""Stability maps (``--full``): every run's status over the swept values of the
extremes, fine and trade-off sweeps, and results/tables/stability_*.csv."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from psph_bench.figures import STATUS_COLOURS, STATUS_ORDER, label, plt, short, status_of, style
from psph_bench.report.analysis import sweep_frame
from psph_bench.report.gathering import SweepData
from psph_bench.report.plan import EXTREMES_SWEEP, FINE_SWEEP, TRADEOFF_SWEEP
from psph_bench.report.study import Build, Study


def stability_tables(sw: SweepData) -> dict[str, pd.DataFrame]:
    """results/tables/stability_<sweep>[_<part>].csv: every run's status and reason."""
    rows = sw.rows.drop(columns=["_summary"])
    keep = [c for c in ("part", "config", "scheme", "variant", *sw.swept, "status",
                        "status_reason", "status_time", "steps", "wall_s", "run_dir")
            if c in rows.columns]
    keep = list(dict.fromkeys(keep))
    out = {}
    groups = rows.groupby("part") if "part" in rows.columns else [(None, rows)]
    for part, sub in groups:
        name = f"stability_{sw.name}" + (f"_{part}" if part else "")
        cols = [c for c in keep if sub[c].notna().any()]
        out[name] = sub[cols].reset_index(drop=True)
    return out


# --- the figure ---------------------------------------------------------------


def fig_stability_maps(df, swept: list[str], sweep_name: str) -> list[tuple[str, Figure]]:
    """Status maps over the swept values: one figure per config (and part), a panel per scheme.

    Two swept values that vary give a heat map (x: the first, y: the second);
    one gives a strip (y: the variant when there are several). Several runs
    in one cell (a third swept value) show the worst status.
    """
    out: list[tuple[str, Figure]] = []
    if df.empty:
        return out
    cmap = ListedColormap([STATUS_COLOURS[s] for s in STATUS_ORDER])
    keys = ["config"] + (["part"] if "part" in df.columns else [])
    for key, sub in df.groupby(keys, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        cand = [
            c
            for c in swept
            if c in sub.columns
            and c not in ("part", "variant")
            and sub[c].dropna().astype(str).nunique() > 1
        ]
        if not cand:
            continue
        xcol = cand[0]
        ycol = cand[1] if len(cand) > 1 else None
        if ycol is None and "variant" in sub.columns and sub["variant"].astype(str).nunique() > 1:
            ycol = "variant"
        schemes = [s for s in ("mpm", "gsph", "psph") if s in set(sub["scheme"])]
        schemes += [s for s in sub["scheme"].unique() if s not in schemes]
        nx = max(len(_sorted_values(sub[xcol].dropna())), 1)
        ny = max(len(_sorted_values(sub[ycol].dropna())), 1) if ycol else 1
        with style():
            # One row per scheme, stacked: a long swept axis stays readable
            # (side by side, a 19-count sweep made a figure 3400 px wide).
            fig, axes = plt.subplots(
                len(schemes),
                1,
                figsize=(
                    max(5.0, 0.42 * nx + 1.6),
                    ((1.9 if ycol else 1.5) + 0.42 * ny) * len(schemes) + 0.6,
                ),
                squeeze=False,
            )
            for j, s in enumerate(schemes):
                ax = axes[j, 0]
                ss = sub[sub["scheme"] == s]
                xv = _sorted_values(ss[xcol].dropna())
                yv = _sorted_values(ss[ycol].dropna()) if ycol else [""]
                grid = np.full((len(yv), len(xv)), STATUS_ORDER.index("missing"), float)
                seen = np.zeros(grid.shape, bool)
                for _, r in ss.iterrows():
                    if str(r[xcol]) not in xv or (ycol and str(r[ycol]) not in yv):
                        continue
                    ix = xv.index(str(r[xcol]))
                    iy = yv.index(str(r[ycol])) if ycol else 0
                    code = STATUS_ORDER.index(status_of(r["status"]))
                    grid[iy, ix] = code if not seen[iy, ix] else max(grid[iy, ix], code)
                    seen[iy, ix] = True
                ax.imshow(
                    grid,
                    cmap=cmap,
                    vmin=-0.5,
                    vmax=len(STATUS_ORDER) - 0.5,
                    aspect="auto",
                    origin="lower",
                    interpolation="nearest",
                )
                ax.set_xticks(np.arange(len(xv) + 1) - 0.5, minor=True)
                ax.set_yticks(np.arange(len(yv) + 1) - 0.5, minor=True)
                ax.grid(which="minor", color="white", lw=1.5)
                ax.grid(which="major", visible=False)
                ax.tick_params(which="minor", length=0)
                rot = len(xv) > 5
                ax.set_xticks(range(len(xv)))
                ax.set_xticklabels(
                    [short(v) for v in xv],
                    rotation=45 if rot else 0,
                    ha="right" if rot else "center",
                )
                ax.set_yticks(range(len(yv)) if ycol else [])
                if ycol:
                    ax.set_yticklabels([short(v) for v in yv])
                ax.set_xlabel(xcol)
                if ycol:
                    ax.set_ylabel(ycol)
                ax.set_title(label(s))
                for sp in ax.spines.values():
                    sp.set_visible(False)
            present = [s for s in STATUS_ORDER if s in {status_of(x) for x in sub["status"]}]
            fig.legend(
                handles=[Patch(fc=STATUS_COLOURS[s], ec="#333333", label=s) for s in present],
                loc="outside lower center",
                ncol=len(present),
            )
            where = ", ".join(str(k) for k in key if isinstance(k, str) and k)
            fig.suptitle(f"Stability map: sweep {sweep_name} ({where})")
        tag = "_".join(_slug(str(k)) for k in key if isinstance(k, str) and k)
        out.append((f"stability_{_slug(sweep_name)}_{tag}.png", fig))
    return out


def _sorted_values(col) -> list[str]:
    vals = list(dict.fromkeys(col.astype(str)))
    try:
        return sorted(vals, key=float)
    except ValueError:
        return vals


def _slug(s: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in s)


def build(b: Build) -> None:
    for role in ("extremes", "fine"):
        sw = b.g.sweeps.get(role)
        if sw is not None:
            for name, df in stability_tables(sw).items():
                b.csv(f"tables/{name}.csv", df)
    for role in ("extremes", "fine", "tradeoff"):
        sw = b.g.sweeps.get(role)
        if sw is None:
            continue
        for name, fig in fig_stability_maps(sweep_frame(sw), sw.swept, sw.name):
            b.figure(
                name,
                fig,
                f"Stability map of sweep `{sw.name}`: the status of every run "
                "over the swept values, one panel per scheme.",
            )


STUDY = Study("stability", build, sweeps=(EXTREMES_SWEEP, FINE_SWEEP, TRADEOFF_SWEEP))
