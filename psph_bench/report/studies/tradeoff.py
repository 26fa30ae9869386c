"""The speed-accuracy trade-off (``--full``): L1(rho) against loop wall time
with its Pareto front, convergence slopes, time to accuracy, and
results/tables/tradeoff.csv."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from psph_bench.figures import (
    SCHEME_MARKERS,
    colour,
    declutter,
    label,
    num_key,
    plain_log_ticks,
    plt,
    short,
    style,
    tag_point,
)
from psph_bench.report.analysis import pareto_mask, sweep_frame
from psph_bench.report.gathering import SweepData
from psph_bench.report.model import Extra
from psph_bench.report.plan import TRADEOFF_SWEEP
from psph_bench.report.study import Build, Study


def extra_tradeoff(sw: SweepData) -> tuple[Extra, Extra, pd.DataFrame]:
    df = sweep_frame(sw)
    ran = df[df["status"].isin(["stable", "inaccurate"])].copy()
    ran["pareto"] = False
    for _cfg, sub in ran.groupby("config"):
        ran.loc[sub.index, "pareto"] = pareto_mask(
            sub["wall_s"].to_numpy(float), sub["l1_rho"].to_numpy(float)
        )
    cols = [c for c in sw.swept if c not in ("config", "scheme")]
    trade = ran[
        cols
        + [
            "config",
            "scheme",
            "status",
            "N",
            "steps",
            "wall_s",
            "l1_rho",
            "l1_u",
            "r2_rho",
            "r2_u",
            "compile_s",
            "pareto",
            "summary",
        ]
    ]
    # Convergence: slope of log L1 against log N within each group of the other swept values.
    n_like = [c for c in cols if _is_resolution(c)]
    keys = ["config", "scheme"] + [c for c in cols if c not in n_like]
    recs = []
    for k, sub in ran.groupby(keys, dropna=False):
        sub = sub[np.isfinite(sub["N"].astype(float))]
        if sub["N"].nunique() < 2:
            continue
        rec = dict(zip(keys, k if isinstance(k, tuple) else (k,), strict=True))
        rec["N range"] = f"{int(sub['N'].min())}–{int(sub['N'].max())}"
        rec["points"] = len(sub)
        for f in ("l1_rho", "l1_u", "l1_p", "l1_e"):
            y = sub[f].astype(float).to_numpy()
            x = sub["N"].astype(float).to_numpy()
            ok = np.isfinite(y) & (y > 0)
            rec[f"slope {f}"] = (
                float(np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)[0])
                if np.unique(x[ok]).size >= 2
                else None
            )
        recs.append(rec)
    conv = Extra(
        "convergence",
        "Extra: convergence slopes d log L1 / d log N",
        pd.DataFrame.from_records(recs),
        [
            "Least-squares slope of log L1 against log N over the runs that finished "
            "(stable or inaccurate) within each group of the other swept values; "
            "first order gives −1."
        ],
    )
    tr = Extra(
        "tradeoff",
        "Extra: speed–accuracy trade-off (L1 ρ against loop wall time)",
        trade.reset_index(drop=True),
        ["pareto: no other run of the same case is both faster and more accurate."],
    )
    return tr, conv, ran

def _is_resolution(c: str) -> bool:
    c = c.lower()
    return c in ("n", "particles.n", "particles", "resolution", "n_particles") or c.endswith(".n")

#: L1(rho) levels of the time-to-accuracy table, per case (Sod's errors are
#: ~10x smaller than the blast wave's at the same N).
L1_LEVELS = {"sod": (1e-2, 5e-3, 2e-3, 1e-3), "blast": (1e-1, 5e-2, 3e-2, 2e-2)}

def extra_time_to_accuracy(ran: pd.DataFrame) -> Extra:
    """Loop wall time each scheme needs to reach given L1(rho) levels.

    Per case and scheme, over every neighbour count of the trade-off sweep,
    the cheapest run at or below each level; an interpolated time (log-log
    between the two runs of one neighbour count that bracket the level) is
    given beside it. "not reached" means no run got there.
    """
    recs = []
    for (cfg, scheme), sub in ran.groupby(["config", "scheme"]):
        for lev in L1_LEVELS.get(str(cfg), (1e-2, 5e-3, 2e-3)):
            ok = sub[sub["l1_rho"].astype(float) <= lev]
            interp = None
            for _k, grp in sub.groupby([c for c in sub.columns if c == "neighbours"] or
                                       ["config"]):
                g = grp.sort_values("N")
                e = g["l1_rho"].astype(float).to_numpy()
                w = g["wall_s"].astype(float).to_numpy()
                for a in range(len(g) - 1):
                    if e[a] > lev >= e[a + 1] and e[a + 1] > 0 and w[a] > 0:
                        f = np.log(lev / e[a]) / np.log(e[a + 1] / e[a])
                        t = float(np.exp(np.log(w[a]) + f * np.log(w[a + 1] / w[a])))
                        interp = t if interp is None else min(interp, t)
            if len(ok):
                best = ok.loc[ok["wall_s"].astype(float).idxmin()]
                fastest = float(best["wall_s"])
                how = f"N {int(best['N'])}" + (
                    f", N_ngb {best['neighbours']:g}" if "neighbours" in best else "")
            else:
                fastest, how = None, "not reached"
            recs.append({"config": cfg, "scheme": scheme, "L1 ρ level": lev,
                         "fastest run (s)": fastest, "that run": how,
                         "interpolated (s)": interp})
    return Extra(
        "time_to_accuracy",
        "Extra: loop wall time to reach an L1(ρ) level (trade-off sweep)",
        pd.DataFrame.from_records(recs),
        ["Fastest run of any neighbour count with L1(ρ) at or below the level, and the "
         "time interpolated log-log between the two resolutions of one neighbour count "
         "that bracket it (the smaller over neighbour counts). Compile time excluded."],
    )

def tradeoff_csv(trade: pd.DataFrame) -> pd.DataFrame:
    """results/tables/tradeoff.csv: case, scheme, n_particles, neighbours, steps,
    wall_s, compile_s, l1_rho, l1_u, r2_rho, r2_u, pareto, summary."""
    df = pd.DataFrame({
        "case": trade["config"], "scheme": trade["scheme"], "n_particles": trade["N"],
        "neighbours": trade["neighbours"] if "neighbours" in trade else None,
        "steps": trade["steps"], "wall_s": trade["wall_s"], "compile_s": trade["compile_s"],
        "l1_rho": trade["l1_rho"], "l1_u": trade["l1_u"], "r2_rho": trade["r2_rho"],
        "r2_u": trade["r2_u"], "pareto": trade["pareto"], "summary": trade["summary"]})
    return df.sort_values(["case", "scheme", "neighbours", "n_particles"]).reset_index(drop=True)


# --- the figure ---------------------------------------------------------------


def fig_tradeoff(df, case: str) -> Figure:
    """L1(ρ) against loop wall time, log-log, one line per scheme, Pareto front marked.

    An undefined L1 or time (None) is NaN here: the point is not drawn."""
    df = df.assign(**{c: pd.to_numeric(df[c], errors="coerce")
                      for c in ("wall_s", "l1_rho") if c in df.columns})
    with style():
        fig, ax = plt.subplots(figsize=(7.6, 6.2))
        tags = []
        groups = [
            c
            for c in ("variant", "neighbours")
            if c in df.columns and df[c].astype(str).nunique() > 1
        ]
        for keys, sub in df.groupby(["scheme"] + groups):
            keys = keys if isinstance(keys, tuple) else (keys,)
            scheme = keys[0]
            extra = ", ".join(
                f"{c} {short(str(v))}" for c, v in zip(groups, keys[1:], strict=True)
            )
            sub = sub.sort_values("wall_s")
            mine = df[df["scheme"] == scheme]
            rank = 0
            if groups:
                vals = sorted(mine[groups[0]].astype(str).unique(), key=num_key)
                rank = vals.index(str(keys[1]))
            ax.plot(
                sub["wall_s"],
                sub["l1_rho"],
                marker=SCHEME_MARKERS.get(scheme, "o"),
                ms=6,
                ls=["-", "--", "-.", ":"][rank % 4],
                color=colour(scheme),
                label=label(scheme) + (f" ({extra})" if extra else ""),
            )
            if "N" in sub.columns:
                for _, r in sub.iterrows():
                    if np.isfinite(r["wall_s"]) and np.isfinite(r["l1_rho"]):
                        tags.append(tag_point(ax, f"{int(r['N'])}", (r["wall_s"], r["l1_rho"]),
                                              colour(scheme)))
        front = df[df["pareto"]].sort_values("wall_s")
        if not front.empty:
            ax.step(
                front["wall_s"],
                front["l1_rho"],
                where="post",
                color="k",
                lw=1.0,
                ls=":",
                label="Pareto front (no run both faster and more accurate)",
            )
            ax.scatter(
                front["wall_s"],
                front["l1_rho"],
                s=140,
                facecolors="none",
                edgecolors="k",
                lw=1.0,
                zorder=5,
            )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.autoscale_view()
        plain_log_ticks(ax)
        ax.set_xlabel("solver loop wall time (s)")
        ax.set_ylabel("L1(ρ) in the evaluation window")
        ax.set_title(f"Speed–accuracy trade-off: {case} (labels: particle count N)")
        # Below the axes: inside, every corner holds a curve on one case or the
        # other ("best" put it over blast's slow P-SPH runs, lower left over
        # its Pareto front); constrained layout makes room for it.
        ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2,
                  frameon=False)
        declutter(fig, tags)
    return fig


def build(b: Build) -> None:
    if "tradeoff" not in b.g.sweeps:
        return
    tr, conv, trade = extra_tradeoff(b.g.sweeps["tradeoff"])
    for x in (tr, conv, extra_time_to_accuracy(trade)):
        b.extra(x)
    for case, sub in trade.groupby("config"):
        b.figure(
            f"tradeoff_{case}.png",
            fig_tradeoff(sub, str(case)),
            f"Speed–accuracy trade-off on {case}: L1(ρ) against the solver loop's wall "
            "time, one line per scheme; the Pareto front (runs no other run beats on both) "
            "is marked.",
        )
    # The trade-off front in the columns users script against (issue contract).
    b.csv("tables/tradeoff.csv", tradeoff_csv(trade))


STUDY = Study("tradeoff", build, sweeps=(TRADEOFF_SWEEP,))
