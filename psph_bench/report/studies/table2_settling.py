"""Table 2 (settling: the order parameter), Figure 2 (start and settled state,
also from the shared start), g(r), and every settling run (extra_settling)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from psph_bench import figures as figs
from psph_bench.analysis.order import hex_spacing, rdf
from psph_bench.figures import colour, pct, plt, style
from psph_bench.report.gathering import Gathered, pick, schemes_in, summary_relpath
from psph_bench.report.model import Extra, Row, Table, fmt2, fmt_num, scheme_label
from psph_bench.report.panels import settling_panels
from psph_bench.report.plan import TABLE1_SWEEP, settling_runs
from psph_bench.report.provenance import run_settings, suite_sources
from psph_bench.report.study import Build, Study
from psph_bench.report.verdicts import judge, make_cell


def settling_rows_table2(g: Gathered, paper: dict) -> Table:
    pv = paper["table2"]
    schemes = schemes_in(g, "settling")
    picks = {s: pick(g, "settling", s) for s in schemes}
    used = paper["table1"]["used"]

    def op(key):
        return lambda s: (s.get("order_parameter") or {}).get(key)

    rows = [
        Row(
            "order_parameter",
            "ς final (% of d_l)",
            r"$\varsigma$ final (\%)",
            "smaller",
            {
                s: make_cell(picks[s], op("final"), fmt2, pv["order_parameter"].get(s), fmt_num)
                for s in schemes
            },
        ),
        Row(
            "order_parameter_initial",
            "ς initial (% of d_l)",
            r"$\varsigma$ initial (\%)",
            None,
            {s: make_cell(picks[s], op("initial"), fmt2, tag=False) for s in schemes},
        ),
        Row(
            "floor",
            "lattice floor ς (best lattice in the box)",
            r"floor $\varsigma$ (\%)",
            None,
            {s: make_cell(picks[s], op("floor"), fmt2, tag=False) for s in schemes},
        ),
        Row(
            "floor_row_aligned",
            "floor ς, row-aligned hexagonal",
            r"floor, row-aligned (\%)",
            None,
            {s: make_cell(picks[s], op("floor_row_aligned"), fmt2, tag=False) for s in schemes},
        ),
    ]
    if "settling_shared" in {r.role for r in g.plan.runs}:
        shared = {
            s: pick(g, "settling_shared", s) if f"settling_shared/{s}" in g.entries else None
            for s in schemes
        }
        rows.append(
            Row(
                "order_parameter_shared",
                "ς final, shared start (P-SPH's pre-pass)",
                r"$\varsigma$ final, shared start (\%)",
                None,
                {
                    s: (
                        make_cell(shared[s], op("final"), fmt2)
                        if shared[s] is not None
                        else {"text": "—", "value": None, "paper": None, "paper_text": "—"}
                    )
                    for s in schemes
                },
            )
        )
    rows += [
        Row(
            "neighbours",
            "N_ngb (target)",
            r"$N_\mathrm{ngb}$",
            None,
            {
                s: make_cell(
                    picks[s], lambda x: x.get("neighbours_target"), fmt_num, used.get(s), tag=False
                )
                for s in schemes
            },
        ),
    ]
    t = Table(
        "table2",
        "Table 2: settling, order parameter ς",
        pv["cite"],
        pv["caption"].strip(),
        schemes,
        rows,
        figure="fig2_settling.png",
    )
    judge(t, {"order_parameter": fmt2})
    t.settings = run_settings(g, "settling") + run_settings(g, "settling_shared")
    t.notes = [
        "ς = 100/(s d_l) Σ_k |d_l − d_k| over the distinct 6-nearest-neighbour pairs (periodic "
        "images included), in percent of the hexagonal spacing d_l = sqrt(2A/(√3 N)); the paper "
        "does not state the unit of its values.",
        "The floor is the lowest ς any lattice of the same N reaches in the periodic box: no "
        "perfect hexagonal lattice of N sites fits the 5:3 box, so 0 is out of reach; the "
        "row-aligned hexagonal floor is the stretched lattice docs/metrics.md describes.",
    ]
    return t

def extra_settling(g: Gathered) -> Extra:
    recs = []
    for spec, e in suite_sources(g):
        s = e.summary
        if s.get("case") != "settling":
            continue
        op = s.get("order_parameter") or {}
        st = s.get("settling") or {}
        ratio = (
            st.get("ke_final") / st["ke_peak"]
            if st.get("ke_peak") and st.get("ke_final") is not None
            else None
        )
        start = "shared start" if e.cfg.get("shared_start") else "raw start"
        recs.append(
            {
                "scheme": scheme_label(spec.scheme),
                "setting": start + (f", {spec.label}" if spec.label else ""),
                "status": s["status"],
                "N_ngb": s.get("neighbours_target"),
                "ς raw (%)": op.get("raw"),
                "ς initial (%)": op.get("initial"),
                "ς final (%)": op.get("final"),
                "floor (%)": op.get("floor"),
                "floor row-aligned (%)": op.get("floor_row_aligned"),
                "KE final/peak": ratio,
                "reason": s.get("status_reason"),
                "summary": summary_relpath(s),
            }
        )
    return Extra(
        "settling",
        "Extra: every settling run, with its start and floor",
        pd.DataFrame.from_records(recs),
        [
            "ς raw: the seeded random positions; ς initial: the start the scheme ran from "
            "(after P-SPH's hard-core pre-pass with shared_start); floor: the most regular "
            "lattice of N sites that fits the periodic box."
        ],
    )


# --- the figure ---------------------------------------------------------------


def fig_gr(panels: list[dict]) -> Figure:
    """g(r) of the settled states, r in units of the hexagonal spacing d_l."""
    with style():
        fig, ax = plt.subplots(figsize=(7.5, 4.6))
        ref_drawn = False
        for p in panels:
            gr = p.get("gr")
            if not gr:
                continue
            box = p["box"]
            n = p.get("n") or 980
            d_l = hex_spacing(int(n), float(box[0] * box[1]))
            r = np.asarray(gr["r"], float) / d_l
            g = np.asarray(gr["g"], float)
            ax.plot(
                r, g, color=colour(p["scheme"]), label=f"{p['title']} (ς {pct(p.get('sig1'))})"
            )
            if not ref_drawn and p.get("x0") is not None:
                r0, g0 = rdf(np.asarray(p["x0"])[:, :2], box, nbins=len(r))
                ax.plot(
                    r0 / d_l,
                    g0,
                    color="#999999",
                    lw=1.0,
                    ls="--",
                    label=f"{p['title']} start (ς {pct(p.get('sig0'))})",
                )
                ref_drawn = True
        for k, shell in enumerate((1.0, math.sqrt(3), 2.0, math.sqrt(7), 3.0)):
            ax.axvline(
                shell,
                color="#777777",
                lw=0.7,
                ls=":",
                label="hexagonal lattice shells" if k == 0 else None,
            )
        ax.axhline(1.0, color="#555555", lw=0.7)
        ax.set_xlabel("r / d_l  (d_l: hexagonal spacing at the same density)")
        ax.set_ylabel("g(r)")
        ax.set_xlim(0, 5.0)
        ax.set_ylim(0, None)
        ax.legend(loc="lower right")
        ax.set_title("Radial distribution function of the settled states")
    return fig


def build(b: Build) -> None:
    if "settling" not in b.roles:
        return
    b.table(settling_rows_table2(b.g, b.paper))
    panels = settling_panels(b.g)
    b.figure(
        "fig2_settling.png",
        figs.fig_settling(panels),
        "Settling: the start (top) and the settled state (bottom) of each scheme in the "
        "periodic box, ς in the titles (Figure 2 of the paper).",
    )
    if "settling_shared" in b.roles:
        shared = settling_panels(b.g, "settling_shared")
        if any(p.get("x1") is not None for p in shared):
            b.figure(
                "fig2_settling_shared.png",
                figs.fig_settling(
                    shared, "Settling from the shared start (P-SPH's pre-passed positions)"
                ),
                "Settling from the shared start (every scheme from P-SPH's pre-passed "
                "positions, shared_start: true), drawn as Figure 2.",
            )
        else:
            b.note(
                "Figure 2 for the shared start not drawn: no shared-start run "
                "finished ("
                + "; ".join(
                    f"{scheme_label(p['scheme'])}: {p['status']} ({p['reason']})"
                    for p in shared
                )
                + ")."
            )
    if any(p.get("gr") for p in panels):
        b.figure(
            "fig_gr.png",
            fig_gr(panels),
            "Radial distribution function g(r) of the settled states, r in units of the "
            "hexagonal spacing d_l; the shells of a perfect hexagonal lattice are marked.",
        )
    b.extra(extra_settling(b.g))


# The Table-1 sweep supplies the nearest stable count where a run has no result.
STUDY = Study("table2_settling", build, runs=tuple(settling_runs()), sweeps=(TABLE1_SWEEP,))
