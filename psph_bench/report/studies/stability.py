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
    """Status maps over the swept values: one figure per config (and part).

    Two swept values that vary give a heat map per scheme (x: the first, y:
    the second), stacked. One gives a single grid, a row per scheme (and per
    variant where a scheme has several), over the union of the swept values,
    so the schemes' stable ranges read off one column scale; a value a row's
    sweep did not hold is left pale. Several runs in one cell (a third swept
    value) show the worst status.
    """
    out: list[tuple[str, Figure]] = []
    if df.empty:
        return out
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
        schemes = [s for s in ("mpm", "gsph", "psph") if s in set(sub["scheme"])]
        schemes += [s for s in sub["scheme"].unique() if s not in schemes]
        fig = (_fig_strips(sub, xcol, schemes, sweep_name, key) if ycol is None
               else _fig_heat_maps(sub, xcol, ycol, schemes, sweep_name, key))
        out.append((_name(sweep_name, key), fig))
    return out


#: Status codes (indices into STATUS_ORDER) to their colours.
STATUS_CMAP = ListedColormap([STATUS_COLOURS[s] for s in STATUS_ORDER])


def _fig_heat_maps(sub, xcol: str, ycol: str, schemes: list[str], sweep_name: str,
                   key) -> Figure:
    """Two swept values: a heat map per scheme, stacked."""
    nx = max(len(_sorted_values(sub[xcol].dropna())), 1)
    ny = max(len(_sorted_values(sub[ycol].dropna())), 1)
    with style():
        # One row per scheme, stacked: a long swept axis stays readable
        # (side by side, a 19-count sweep made a figure 3400 px wide).
        fig, axes = plt.subplots(len(schemes), 1,
                                 figsize=(max(5.0, 0.42 * nx + 1.6),
                                          (1.9 + 0.42 * ny) * len(schemes) + 0.6),
                                 squeeze=False)
        for j, s in enumerate(schemes):
            ax = axes[j, 0]
            ss = sub[sub["scheme"] == s]
            xv = _sorted_values(ss[xcol].dropna())
            yv = _sorted_values(ss[ycol].dropna())
            grid = np.full((len(yv), len(xv)), np.nan)
            for _, r in ss.iterrows():
                if str(r[xcol]) in xv and str(r[ycol]) in yv:
                    _worst(grid, yv.index(str(r[ycol])), xv.index(str(r[xcol])), r["status"])
            grid[np.isnan(grid)] = STATUS_ORDER.index("missing")  # a cell no run reached
            ax.imshow(grid, cmap=STATUS_CMAP, vmin=-0.5, vmax=len(STATUS_ORDER) - 0.5,
                      aspect="auto", origin="lower", interpolation="nearest")
            _cell_grid(ax, xv, len(yv))
            ax.set_yticks(range(len(yv)))
            ax.set_yticklabels([short(v) for v in yv])
            ax.set_xlabel(xcol)
            ax.set_ylabel(ycol)
            ax.set_title(label(s))
        _legend_and_title(fig, sub, sweep_name, key)
    return fig


#: A cell the row's sweep did not hold (another scheme's or variant's value).
NOT_SWEPT = "#EEEEEE"


def _fig_strips(sub, xcol: str, schemes: list[str], sweep_name: str, key) -> Figure:
    """One swept value: a row per scheme (and variant), a column per value."""
    rows = []  # (label, that row's runs)
    for s in schemes:
        ss = sub[sub["scheme"] == s]
        variants = (_sorted_values(ss["variant"].dropna()) if "variant" in ss.columns else [])
        if len(variants) > 1:
            rows += [(f"{label(s)} ({short(v)})", ss[ss["variant"].astype(str) == v])
                     for v in variants]
        else:
            rows.append((label(s), ss))
    xv = _sorted_values(sub[xcol].dropna())
    grid = np.full((len(rows), len(xv)), np.nan)
    for iy, (_, rs) in enumerate(rows):
        for _, r in rs.iterrows():
            if str(r[xcol]) in xv:
                _worst(grid, iy, xv.index(str(r[xcol])), r["status"])
    with style():
        fig, ax = plt.subplots(figsize=(max(5.0, 0.42 * len(xv) + 2.4), 0.5 * len(rows) + 2.0))
        ax.set_facecolor(NOT_SWEPT)
        ax.imshow(np.ma.masked_invalid(grid), cmap=STATUS_CMAP, vmin=-0.5,
                  vmax=len(STATUS_ORDER) - 0.5, aspect="auto", origin="upper",
                  interpolation="nearest")
        _cell_grid(ax, xv, len(rows))
        ax.set_yticks(range(len(rows)))
        ax.set_yticklabels([r[0] for r in rows])
        ax.set_xlabel(xcol)
        _legend_and_title(fig, sub, sweep_name, key,
                          extra=[Patch(fc=NOT_SWEPT, ec="#333333", label="not in that sweep")]
                          if np.isnan(grid).any() else [])
    return fig


def _worst(grid: np.ndarray, iy: int, ix: int, status: str) -> None:
    """Cell (iy, ix) takes a run's status code, or keeps the worse of it and
    what an earlier run there gave (NaN: no run yet)."""
    code = STATUS_ORDER.index(status_of(status))
    grid[iy, ix] = code if np.isnan(grid[iy, ix]) else max(grid[iy, ix], code)


def _cell_grid(ax, xv: list[str], ny: int) -> None:
    """White lines between the cells, no tick marks or frame, the columns
    labelled by their values (slanted when there are many)."""
    nx = len(xv)
    ax.set_xticks(np.arange(nx + 1) - 0.5, minor=True)
    ax.set_yticks(np.arange(ny + 1) - 0.5, minor=True)
    ax.grid(which="minor", color="white", lw=1.5)
    ax.grid(which="major", visible=False)
    ax.tick_params(which="minor", length=0)
    rot = nx > 5
    ax.set_xticks(range(nx))
    ax.set_xticklabels([short(v) for v in xv], rotation=45 if rot else 0,
                       ha="right" if rot else "center")
    for sp in ax.spines.values():
        sp.set_visible(False)


def _legend_and_title(fig: Figure, sub, sweep_name: str, key, extra=()) -> None:
    present = [s for s in STATUS_ORDER if s in {status_of(x) for x in sub["status"]}]
    handles = [Patch(fc=STATUS_COLOURS[s], ec="#333333", label=s) for s in present]
    handles += list(extra)
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles))
    where = ", ".join(str(k) for k in key if isinstance(k, str) and k)
    fig.suptitle(f"Stability map: sweep {sweep_name} ({where})")


def _name(sweep_name: str, key) -> str:
    tag = "_".join(_slug(str(k)) for k in key if isinstance(k, str) and k)
    return f"stability_{_slug(sweep_name)}_{tag}.png"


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
                "over the swept values, per scheme (one swept value: a row each, in "
                "one grid; two: a panel each).",
            )


STUDY = Study("stability", build, sweeps=(EXTREMES_SWEEP, FINE_SWEEP, TRADEOFF_SWEEP))
