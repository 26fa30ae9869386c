"""Cells, rankings and verdicts: a cell's measured text (its status and any
stand-in labelled), whether the paper's ranking of the schemes holds per row,
and the table's verdict."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from psph_bench.report.gathering import Pick, summary_relpath
from psph_bench.report.model import Table, fmt_num, scheme_label


def make_cell(
    p: Pick,
    getter: Callable[[dict], Any],
    fmt: Callable[[Any], str],
    paper: Any = None,
    paper_fmt: Callable[[Any], str] | None = None,
    tag: bool = True,
) -> dict:
    """One table cell: the measured text (status / stand-in labelled), its value and trace."""
    paper_fmt = paper_fmt or fmt
    base = {"paper": paper, "paper_text": paper_fmt(paper) if paper is not None else "—"}
    prim = p.primary
    pstatus = prim.status or "missing"
    if p.used is None:
        reason = (prim.summary or {}).get("status_reason", "")
        return {
            **base,
            "text": pstatus,
            "value": None,
            "status": pstatus,
            "reason": reason,
            "summary": summary_relpath(prim.summary) if prim.summary else "",
            "run_dir": str(prim.run_dir),
            "code_version": (prim.summary or {}).get("code_version"),
        }
    s = p.used.summary
    try:
        value = getter(s)
    except (KeyError, TypeError, IndexError):
        value = None
    if isinstance(value, float) and not math.isfinite(value):
        value = None
    text = fmt(value) if value is not None else "n/a"
    if tag and p.used.status == "inaccurate":
        text += " (inaccurate)"
    if p.substituted:
        text = f"{pstatus}; {text} [{p.used.label}]"
    return {
        **base,
        "text": text,
        "value": value,
        "status": p.used.status,
        "label": p.used.label,
        "summary": p.used.summary_ref,
        "run_dir": str(p.used.run_dir),
        "code_version": s.get("code_version"),
        "primary_status": pstatus,
    }

def ranking(values: dict[str, float | None], better: str) -> list[str]:
    """Schemes with a value, best first."""
    have = {k: v for k, v in values.items() if v is not None}
    sign = -1.0 if better in ("larger", "wider") else 1.0
    return sorted(have, key=lambda k: sign * float(have[k]))

def order_text(order: list[str], values: dict[str, float | None], fmt) -> str:
    """"A (1), then B (2)"; schemes whose values print alike are one tied
    group, "A and B (382, tied)", not an order the numbers do not give."""
    groups: list[tuple[list[str], str]] = []
    for s in order:
        text = fmt(values[s])
        if groups and groups[-1][1] == text:
            groups[-1][0].append(s)
        else:
            groups.append(([s], text))
    return ", then ".join(
        f"{' and '.join(scheme_label(s) for s in g)} ({text}{', tied' if len(g) > 1 else ''})"
        for g, text in groups)

def judge(t: Table, fmts: dict[str, Callable[[Any], str]]) -> None:
    """Per-row and per-table verdicts: does the paper's ranking of the schemes hold?"""
    holds = judged = psph_best = 0
    lines = []
    for r in t.rows:
        if r.better is None:
            continue
        fmt = fmts.get(r.key, fmt_num)
        paper = {s: r.cells[s].get("paper") for s in t.schemes}
        meas = {s: r.cells[s].get("value") for s in t.schemes}
        p_order = ranking(paper, r.better)
        m_order = ranking(meas, r.better)
        word = {
            "larger": "larger is better",
            "smaller": "smaller is better",
            "wider": "wider is better",
        }[r.better]
        lacking = [s for s in t.schemes if meas[s] is None]
        stand = [s for s in t.schemes if r.cells[s].get("label")]
        tag = f" (stand-in values for {', '.join(scheme_label(s) for s in stand)})" if stand else ""
        if not lacking:
            judged += 1
            if m_order == p_order:
                holds += 1
                lines.append(
                    f"{r.label} ({word}): the paper's ranking holds — measured "
                    f"{order_text(m_order, meas, fmt)}{tag}."
                )
            else:
                lines.append(
                    f"{r.label} ({word}): the paper's ranking does **not** hold — paper "
                    f"{order_text(p_order, paper, fmt)}; measured "
                    f"{order_text(m_order, meas, fmt)}{tag}."
                )
            if m_order and m_order[0] == "psph":
                psph_best += 1
        else:
            why = ", ".join(f"{scheme_label(s)} {r.cells[s]['text']}" for s in lacking)
            sub_p = [s for s in p_order if s in m_order]
            if len(m_order) >= 2:
                agree = "agrees" if m_order == sub_p else "disagrees"
                lines.append(
                    f"{r.label} ({word}): cannot be judged in full ({why}); among the "
                    f"measured schemes the order {agree} with the paper — measured "
                    f"{order_text(m_order, meas, fmt)}{tag}."
                )
            else:
                lines.append(f"{r.label} ({word}): cannot be judged ({why}).")
    ranked = [r for r in t.rows if r.better is not None]
    p_order = (
        ranking({s: ranked[0].cells[s].get("paper") for s in t.schemes}, ranked[0].better)
        if ranked
        else []
    )
    paper_rank = ", then ".join(scheme_label(s) for s in p_order)
    if judged == 0:
        verdict = (
            f"The paper's ranking ({paper_rank}) cannot be checked: not every scheme has "
            "a measured value (see the cells)."
        )
    elif holds == judged == len(ranked):
        verdict = f"The paper's ranking ({paper_rank}) holds in every row."
    elif judged == 1:
        verdict = (
            f"The paper's ranking ({paper_rank}) {'holds' if holds else 'does not hold'}"
            f" in the one row that can be judged"
            f"{'' if holds else '; P-SPH is ' + ('best there' if psph_best else 'not best there')}."
        )
    elif holds == 0:
        verdict = (
            f"The paper's ranking ({paper_rank}) holds in none of the {judged} rows "
            f"that can be judged; P-SPH is best in {psph_best} of them."
        )
    else:
        verdict = (
            f"The paper's ranking ({paper_rank}) holds in {holds} of the {judged} rows "
            f"that can be judged; P-SPH is best in {psph_best} of them."
        )
    if judged < len(ranked) and judged:
        verdict += f" {len(ranked) - judged} row(s) cannot be judged."
    t.verdict = verdict
    t.verdicts = lines
