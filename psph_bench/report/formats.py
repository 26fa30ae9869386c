"""The formats: GitHub markdown, long-form CSV and LaTeX (booktabs) for the paper
tables, markdown for the extra tables."""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import pandas as pd

from psph_bench.report.model import Extra, Table, extra_fmt, scheme_label


def md_escape(s: str) -> str:
    return str(s).replace("|", "\\|").replace("\n", " ")

def markdown_table(
    header: list[str], rows: Iterable[list[Any]], align: list[str] | None = None
) -> str:
    """A GitHub-flavoured markdown table (no dependency on tabulate)."""
    align = align or ["l"] + ["r"] * (len(header) - 1)
    sep = {"l": ":---", "r": "---:", "c": ":---:"}
    out = [
        "| " + " | ".join(md_escape(h) for h in header) + " |",
        "| " + " | ".join(sep[a] for a in align) + " |",
    ]
    for r in rows:
        out.append("| " + " | ".join(md_escape(cell_str(c)) for c in r) + " |")
    return "\n".join(out) + "\n"

def cell_str(c: Any) -> str:
    if c is None:
        return ""
    if isinstance(c, float):
        if not math.isfinite(c):
            return ""
        return f"{c:.4g}"
    return str(c)

_TEX_REPL = [
    ("\\", r"\textbackslash{}"),
    ("&", r"\&"),
    ("%", r"\%"),
    ("$", r"\$"),
    ("#", r"\#"),
    ("_", r"\_"),
    ("{", r"\{"),
    ("}", r"\}"),
    ("~", r"\textasciitilde{}"),
    ("^", r"\^{}"),
]

_TEX_UNICODE = {
    "–": "--",
    "—": "---",
    "×": r"$\times$",
    "≥": r"$\geq$",
    "≤": r"$\leq$",
    "ς": r"$\varsigma$",
    "ρ": r"$\rho$",
    "²": r"$^2$",
    "→": r"$\to$",
    "σ": r"$\sigma$",
    "δ": r"$\delta$",
    "ε": r"$\varepsilon$",
    "·": r"$\cdot$",
    "𝒩": r"$\mathcal{N}$",
}

def tex_escape(s: str) -> str:
    out = str(s)
    if out.startswith("$") and out.endswith("$"):
        return out  # already LaTeX
    for a, b in _TEX_REPL:
        out = out.replace(a, b) if a != "\\" else out.replace(a, "\x00")
    out = out.replace("\x00", r"\textbackslash{}")
    for a, b in _TEX_UNICODE.items():
        out = out.replace(a, b)
    return out

def latex_table(t: Table) -> str:
    cols = "l" + "rr" * len(t.schemes)
    lines = [
        f"% {t.cite}: measured by psph-bench beside the paper's value",
        "% needs \\usepackage{booktabs}",
        r"\begin{table}[ht]",
        r"\centering",
        rf"\begin{{tabular}}{{{cols}}}",
        r"\toprule",
    ]
    lines.append(
        " & "
        + " & ".join(rf"\multicolumn{{2}}{{c}}{{{tex_escape(scheme_label(s))}}}" for s in t.schemes)
        + r" \\"
    )
    lines.append(
        " ".join(rf"\cmidrule(lr){{{2 + 2 * i}-{3 + 2 * i}}}" for i in range(len(t.schemes)))
    )
    lines.append(" & " + " & ".join("measured & paper" for _ in t.schemes) + r" \\")
    lines.append(r"\midrule")
    for r in t.rows:
        cells = []
        for s in t.schemes:
            c = r.cells[s]
            cells += [tex_escape(c["text"]), tex_escape(c["paper_text"])]
        lines.append(f"{r.tex} & " + " & ".join(cells) + r" \\")
    lines += [
        r"\bottomrule",
        r"\end{tabular}",
        rf"\caption{{{tex_escape(t.title)}. {tex_escape(t.cite)}. {tex_escape(t.verdict)}}}",
        rf"\label{{tab:{t.name}}}",
        r"\end{table}",
        "",
    ]
    return "\n".join(lines)

def table_markdown(t: Table) -> str:
    header = ["quantity"]
    for s in t.schemes:
        header += [f"{scheme_label(s)} measured", f"{scheme_label(s)} paper"]
    body = []
    for r in t.rows:
        line: list[Any] = [r.label]
        for s in t.schemes:
            line += [r.cells[s]["text"], r.cells[s]["paper_text"]]
        body.append(line)
    return markdown_table(header, body)

def rel_run_dir(p: str, root: Path | None) -> str:
    if not p or root is None:
        return p or ""
    try:
        return Path(p).resolve().relative_to(Path(root).resolve()).as_posix()
    except ValueError:
        return p

def table_csv(t: Table, root: Path | None = None) -> str:
    """The table in long form: one row per cell, with the summary and run it came from.

    ``run_dir`` is relative to the results root ``root`` (given), like ``summary``.
    """
    recs = []
    for r in t.rows:
        for s in t.schemes:
            c = r.cells[s]
            recs.append(
                {
                    "table": t.name,
                    "quantity": r.key,
                    "scheme": s,
                    "measured": c.get("value"),
                    "paper": c.get("paper"),
                    "cell": c["text"],
                    "paper_cell": c.get("paper_text"),
                    "status": c.get("status"),
                    "stand_in": c.get("label") or "",
                    "summary": c.get("summary") or "",
                    "run_dir": rel_run_dir(c.get("run_dir") or "", root),
                    "code_version": c.get("code_version") or "",
                }
            )
    return pd.DataFrame.from_records(recs).to_csv(index=False, lineterminator="\n")

def table_file_markdown(t: Table) -> str:
    parts = [f"# {t.title}\n", f"{t.cite}: *{t.caption}*\n", table_markdown(t)]
    parts.append(f"\n**Verdict.** {t.verdict}\n")
    parts += [f"* {v}" for v in t.verdicts]
    if t.notes:
        parts.append("\nNotes:\n")
        parts += [f"* {n}" for n in t.notes]
    if t.settings:
        parts.append("\nRun settings:\n")
        parts += [f"* {s}" for s in t.settings]
    return "\n".join(parts) + "\n"


def extra_markdown(x: Extra, level: str = "#", figure_caption: str | None = None) -> str:
    """An extra table in markdown: its title at heading ``level``, its intro, the
    table, its figure (where ``figure_caption`` is given), its notes."""
    header = list(x.df.columns)
    align = ["r" if pd.api.types.is_numeric_dtype(x.df[c]) else "l" for c in header]
    body = [[extra_fmt(v) for v in row] for row in x.df.itertuples(index=False)]
    parts = [f"{level} {x.title}\n"]
    if x.intro:
        parts.append(f"{x.intro}\n")
    parts.append(markdown_table(header, body, align or None))
    if x.figure and figure_caption is not None:
        parts.append(f"![{x.figure}](figures/{x.figure})\n\n*{figure_caption}*")
    if x.notes:
        parts.append("")
        parts += [f"* {n}" for n in x.notes]
    return "\n".join(parts) + "\n"
