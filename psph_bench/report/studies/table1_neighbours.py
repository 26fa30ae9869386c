"""Table 1 (settling: the stable neighbour range per scheme, from the
neighbour sweep) and its figure (every sweep run's status)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from psph_bench.figures import STATUS_COLOURS, STATUS_ORDER, colour, label, plt, status_of, style
from psph_bench.report.analysis import stable_range
from psph_bench.report.gathering import Gathered, main_variant, pick, schemes_in, sweep_groups
from psph_bench.report.model import Row, Table, fmt_num, scheme_label
from psph_bench.report.plan import SCHEME_ORDER, TABLE1_SWEEP, settling_runs
from psph_bench.report.provenance import run_settings, sweep_scheme_versions, sweep_versions
from psph_bench.report.study import Build, Study
from psph_bench.report.verdicts import judge, make_cell


def _table1_sweep_cells(g: Gathered, schemes: list[str]) -> tuple[dict, dict]:
    """Per scheme: {variant: (lo, hi, best)} from the Table-1 sweep (empty if none)."""
    out: dict[str, dict] = {s: {} for s in schemes}
    refs: dict[str, dict] = {s: {} for s in schemes}
    sw = g.sweeps.get("table1")
    if sw is None:
        return out, refs
    for (s, variant), rows in sweep_groups(sw, schemes):
        out[s][variant] = stable_range(rows)
        refs[s][variant] = rows
    return out, refs

def _best_text(r: tuple) -> str:
    return fmt_num(r[2]) if r[2] is not None else "none"


def _range_text(r: tuple) -> str:
    lo, hi, _ = r
    if lo is None:
        return "none stable"
    return f"{fmt_num(lo)}–{fmt_num(hi)}"

def table1(g: Gathered, paper: dict) -> Table:
    pv = paper["table1"]
    schemes = [
        s
        for s in SCHEME_ORDER
        if s in set(schemes_in(g, "settling"))
        or ("table1" in g.sweeps and s in set(g.sweeps["table1"].rows["scheme"]))
    ]
    ranges, _ = _table1_sweep_cells(g, schemes)
    has_sweep = "table1" in g.sweeps
    rng_cells: dict[str, dict] = {}
    best_cells: dict[str, dict] = {}
    width_cells: dict[str, dict] = {}
    ref = g.sweeps["table1"].index if has_sweep else None
    for s in schemes:
        p_lo, p_hi = pv["stable_range"].get(s, [None, None])
        variants = ranges.get(s, {})
        if not has_sweep:
            txt = best = "no sweep"
            main = (None, None, None)
        elif not variants:
            txt = best = "not swept"
            main = (None, None, None)
        else:
            main_key = main_variant(list(variants))
            main = variants[main_key]
            variants = {main_key: main, **{k: v for k, v in variants.items() if k != main_key}}
            if len(variants) == 1:
                txt = _range_text(main)
                best = fmt_num(main[2]) if main[2] is not None else "—"
            else:
                txt = "; ".join(f"{_range_text(r)} ({v or 'default'})" for v, r in variants.items())
                best = "; ".join(
                    f"{fmt_num(r[2]) if r[2] is not None else '—'} ({v or 'default'})"
                    for v, r in variants.items()
                )
        width = (float(main[1]) - float(main[0])) if main[0] is not None else None
        common = {
            "status": "stable" if main[0] is not None else "none",
            "summary": str(ref.relative_to(g.root)) if ref is not None else "",
            "run_dir": "",
            # The versions of the scheme's sweep runs, not this report's code.
            "code_version": sweep_scheme_versions(g.sweeps["table1"], s) if has_sweep else "",
        }
        rng_cells[s] = {
            **common,
            "text": txt,
            "value": None,
            "paper": None,
            "paper_text": f"{p_lo}–{p_hi}",
            "lo": main[0],
            "hi": main[1],
        }
        best_cells[s] = {**common, "text": best, "value": main[2], "paper": None, "paper_text": "—"}
        width_cells[s] = {
            **common,
            "text": fmt_num(width) if width is not None else "—",
            "value": width,
            "paper": p_hi - p_lo,
            "paper_text": str(p_hi - p_lo),
        }
    rows = [
        Row("stable_range", "stable range N_i", r"$N_i$", None, rng_cells),
        Row("range_width", "range width (max − min)", r"width", "wider", width_cells),
        Row("best", "best count (lowest ς final)", r"best", None, best_cells),
    ]
    if "settling" in {s.role for s in g.plan.runs}:
        used_cells = {}
        for s in schemes:
            if f"settling/{s}" not in g.entries:
                used_cells[s] = {
                    "text": "—",
                    "value": None,
                    "paper": pv["used"].get(s),
                    "paper_text": fmt_num(pv["used"].get(s)),
                }
                continue
            p = pick(g, "settling", s)
            c = make_cell(
                p, lambda x: x.get("neighbours_target"), fmt_num, pv["used"].get(s), tag=False
            )
            st = p.primary.status
            if not p.substituted and p.used is not None:
                c["text"] = f"{c['text']} ({st})"
            elif p.used is None:
                c["text"] = f"{fmt_num(p.primary.cfg['neighbours'][s])} ({st})"
            used_cells[s] = c
        rows.append(Row("used", "count used 𝒩_i (status)", r"$\mathcal{N}_i$", None, used_cells))
    t = Table(
        "table1",
        "Table 1: settling, stable neighbour range",
        pv["cite"],
        pv["caption"].strip(),
        schemes,
        rows,
        figure="fig_table1.png" if has_sweep else None,
    )
    judge(t, {"range_width": fmt_num})
    covers = []
    for s in schemes:
        p_lo, p_hi = pv["stable_range"].get(s, [None, None])
        variants = ranges.get(s, {})
        if not variants:
            covers.append(
                f"{scheme_label(s)}: not measured ({rng_cells[s]['text']}); the paper "
                f"claims {p_lo}–{p_hi}."
            )
            continue
        for v, r in variants.items():
            name = scheme_label(s) + (f" ({v})" if len(variants) > 1 else "")
            if r[0] is None:
                covers.append(f"{name}: no stable count measured; the paper claims {p_lo}–{p_hi}.")
                continue
            word = "covers" if float(r[0]) <= p_lo and float(r[1]) >= p_hi else "does not cover"
            covers.append(
                f"{name}: the measured range {_range_text(r)} {word} the paper's {p_lo}–{p_hi}."
            )
    t.verdicts += covers
    if has_sweep:
        sw = g.sweeps["table1"]
        counts = (
            sorted({float(v) for v in sw.rows["neighbours"]}) if "neighbours" in sw.rows else []
        )
        t.settings = [
            f"sweep `{sw.spec.command()}`: {len(sw.rows)} runs, neighbour counts "
            f"{', '.join(fmt_num(c) for c in counts)}; index "
            f"`{sw.index.relative_to(g.root)}`"
        ] + sweep_versions(sw)
    t.settings += run_settings(g, "settling")
    t.notes = [
        "The range is the contiguous run of `stable` counts around the best count "
        "(lowest final ς); `stable` means settled (a settling run stops once its kinetic "
        "energy is down to 1e-3 of its peak, t_end being only the cap), not unstable, and "
        "ordered (ς final < ς initial); `inaccurate` includes a run that reached the cap "
        "unsettled; docs/metrics.md.",
        "The ranking row compares range widths (max − min count).",
        *_edge_notes(g, ranges),
        *_fine_sweep_notes(g, ranges),
    ]
    return t


def _edge_notes(g: Gathered, ranges: dict) -> list[str]:
    """A range that reaches an end of the counts swept is bounded by the
    sweep, not by the scheme: its width is a lower bound."""
    if "table1" not in g.sweeps or "neighbours" not in g.sweeps["table1"].rows:
        return []
    counts = [float(v) for v in g.sweeps["table1"].rows["neighbours"]]
    lo_sw, hi_sw = min(counts), max(counts)
    at = [scheme_label(s) + (f" ({v})" if len(vs) > 1 else "")
          for s, vs in ranges.items() for v, r in vs.items()
          if r[0] is not None and (float(r[1]) >= hi_sw or float(r[0]) <= lo_sw)]
    if not at:
        return []
    return [f"{', '.join(at)}: the range reaches an end of the counts swept "
            f"({fmt_num(lo_sw)}–{fmt_num(hi_sw)}), so it and its width are lower bounds "
            "(the scheme may be stable beyond it)."]


def _fine_sweep_notes(g: Gathered, ranges: dict) -> list[str]:
    """Where the fine sweep (``neighbours_fine``, where this build has it)
    gives another range or best count than the table's sweep: the
    contiguous-range rule follows the counts each sweep ran, so a count the
    coarse sweep skipped (P-SPH's 18) can move both."""
    if "fine" not in g.sweeps:
        return []
    out = []
    for (scheme, variant), fine in sweep_ranges(g, "fine").items():
        coarse = ranges.get(scheme, {}).get(variant)
        if coarse is None or tuple(coarse) == tuple(fine):
            continue
        name = scheme_label(scheme) + (f" ({variant})" if variant else "")
        out.append(f"The fine sweep (`{g.sweeps['fine'].spec.command()}`) gives {name} "
                   f"{_range_text(fine)} (best {_best_text(fine)}) where this table's sweep "
                   f"gives {_range_text(coarse)} (best {_best_text(coarse)}): each range is "
                   "the contiguous run of stable counts among the counts that sweep ran, "
                   "and the two run different counts.")
    return out


def sweep_ranges(g: Gathered, role: str) -> dict[tuple[str, str], tuple]:
    """(scheme, variant) -> the stable range of a neighbour sweep (its figure's bars)."""
    sw = g.sweeps[role]
    schemes = list(dict.fromkeys(list(SCHEME_ORDER) + list(sw.rows["scheme"].unique())))
    return {k: stable_range(rows) for k, rows in sweep_groups(sw, schemes)}


# --- the figure ---------------------------------------------------------------


def fig_neighbour_sweep(rows, paper_ranges: dict, ranges: dict, title: str) -> Figure:
    """Status per neighbour count per scheme (and variant), with the stable ranges."""
    df = rows
    var = "variant" in df.columns
    keys = list(ranges)
    with style():
        fig, ax = plt.subplots(figsize=(9.0, 1.2 + 0.75 * max(len(keys), 1) + 0.9))
        ylabels = []
        for k, (scheme, variant) in enumerate(keys):
            y = len(keys) - 1 - k
            sub = df[df["scheme"] == scheme]
            if var:
                sub = sub[sub["variant"].fillna("").astype(str) == variant]
            xs = sub["neighbours"].astype(float).to_numpy()
            st = [status_of(s) for s in sub["status"]]
            lo, hi, best = ranges[(scheme, variant)]
            if lo is not None:
                ax.plot(
                    [lo, hi],
                    [y + 0.18, y + 0.18],
                    color=colour(scheme),
                    lw=5,
                    alpha=0.55,
                    solid_capstyle="butt",
                )
                if best is not None:
                    ax.plot(
                        [best],
                        [y + 0.18],
                        marker="*",
                        ms=11,
                        color=colour(scheme),
                        mec="k",
                        mew=0.5,
                        zorder=5,
                    )
            pr = paper_ranges.get(scheme)
            if pr:
                ax.plot(pr, [y - 0.2, y - 0.2], color="#999999", lw=3, solid_capstyle="butt")
            ax.scatter(
                xs,
                np.full(xs.shape, y),
                c=[STATUS_COLOURS[s] for s in st],
                s=46,
                edgecolors="#333333",
                linewidths=0.6,
                zorder=4,
            )
            ylabels.append(
                label(scheme) + (f"\n{variant}" if variant not in ("", "default") else "")
            )
        ax.set_yticks(range(len(keys)))
        ax.set_yticklabels(ylabels[::-1])
        ax.set_ylim(-0.7, len(keys) - 0.3)
        ax.set_xscale("log")
        ax.set_xlabel("target neighbour count N_ngb")
        ax.grid(axis="y", visible=False)
        present = [s for s in STATUS_ORDER if s in {status_of(x) for x in df["status"]}]
        handles = [
            Line2D(
                [], [], ls="none", marker="o", ms=7, mfc=STATUS_COLOURS[s], mec="#333333", label=s
            )
            for s in present
        ]
        handles += [
            Line2D([], [], color="#777777", lw=5, alpha=0.55, label="measured stable range"),
            Line2D(
                [],
                [],
                ls="none",
                marker="*",
                ms=10,
                color="#777777",
                mec="k",
                label="best count (lowest ς)",
            ),
            Line2D([], [], color="#999999", lw=3, label="paper's range (Table 1)"),
        ]
        ax.legend(
            handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=4, fontsize=8.5
        )
        ax.set_title(title)
    return fig


def build(b: Build) -> None:
    if "settling" in b.roles or "table1" in b.g.sweeps:
        b.table(table1(b.g, b.paper))
    sweep_figure(
        b, "table1", "fig_table1.png", "Neighbour sweep (Table 1)",
        "Status of every settling run of the neighbour sweep, per scheme and neighbour "
        "count; the measured stable range (bar) and the paper's (grey) beside it.",
    )


def sweep_figure(b: Build, role: str, name: str, title: str, caption: str) -> None:
    """A neighbour sweep's figure (statuses, measured and paper ranges), where it was gathered."""
    sw = b.g.sweeps.get(role)
    if sw is not None:
        fig = fig_neighbour_sweep(sw.rows, b.paper["table1"]["stable_range"],
                                  sweep_ranges(b.g, role), title)
        b.figure(name, fig, caption)


STUDY = Study("table1_neighbours", build, runs=tuple(settling_runs()), sweeps=(TABLE1_SWEEP,))
