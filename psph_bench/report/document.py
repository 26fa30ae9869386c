"""REPORT.md: the contents, the verdicts, the paper tables with their figures,
the figures, the extra tables, the findings, the departures from the paper and
the metric definitions (the fixed prose is data: ``report.prose``)."""

from __future__ import annotations

import re

from psph_bench.report.formats import extra_markdown, markdown_table, table_markdown
from psph_bench.report.gathering import Gathered
from psph_bench.report.model import Extra, Table, fmt_num, scheme_label
from psph_bench.report.plan import NO_RESULT
from psph_bench.report.prose import METRIC_NOTES, MISSION_DEPARTURES, SUITE_DEPARTURES
from psph_bench.report.provenance import suite_sources


def departures(g: Gathered, tables: dict[str, Table]) -> list[tuple[str, str, str]]:
    """The mission's list plus what this suite's runs found."""
    out = list(MISSION_DEPARTURES) + list(SUITE_DEPARTURES)
    floors = []
    for _spec, e in suite_sources(g):
        s = e.summary
        op = s.get("order_parameter") or {}
        if op.get("floor") is not None:
            floors.append(
                (
                    op.get("floor"),
                    op.get("floor_lattice"),
                    op.get("floor_row_aligned"),
                    op.get("floor_row_aligned_lattice"),
                    s.get("n_particles"),
                )
            )
    if floors:
        f, fl, fr, frl, n = floors[0]
        out.append(
            (
                "lattice floor of ς",
                f"ς = 0 assumed reachable for a perfect lattice of {n} particles",
                f"no perfect lattice of {n} sites fits the periodic box: the floor is "
                f"{fmt_num(fr, '.2f')} % for row-aligned hexagonal lattices ({frl}) and "
                f"{fmt_num(f, '.2f')} % for the best tilted lattice ({fl}); printed beside Table 2",
            )
        )
    groups: dict[tuple[str, str, str], list[str]] = {}
    for spec, e in suite_sources(g):
        s = e.summary
        if spec.fallback_for is None and s.get("status") in NO_RESULT:
            subs = [
                (x.spec.label, x.status, (x.summary or {}).get("status_reason", ""))
                for x in g.entries.values()
                if x.spec.fallback_for == spec.id and x.summary is not None
            ]
            alt = (
                "; ".join(
                    f"stand-in {lab}: {st}" + ("" if st not in NO_RESULT else f" ({why})")
                    for lab, st, why in subs
                )
                or "no stand-in in the plan"
            )
            where = spec.role.replace("_", ", ").replace("shared", "shared start")
            key = (
                f"{where} (N_ngb {fmt_num(s.get('neighbours_target'))})"
                if spec.role.startswith("settling")
                else where,
                s["status"],
                f"{s.get('status_reason')}; {alt}",
            )
            groups.setdefault(key, []).append(scheme_label(spec.scheme))
    for (where, status, why), names in groups.items():
        paper = (
            "no shared start (the suite's controlled comparison)"
            if "shared" in where
            else "the paper runs it"
        )
        out.append((f"{where} / {', '.join(names)}", paper, f"{status} here: {why}"))
    t1 = tables.get("table1")
    if t1 is not None:
        for r in t1.rows:
            if r.key == "stable_range":
                for sch, c in r.cells.items():
                    if c.get("lo") is not None and (c.get("paper_text") != c.get("text")):
                        out.append(
                            (
                                f"Table 1 range, {scheme_label(sch)}",
                                f"{c['paper_text']}",
                                f"measured {c['text']}",
                            )
                        )
    return out


def findings(tables: dict[str, Table]) -> list[str]:
    """Plain statements where a measured value differs much from the paper's."""
    out = []
    for t in tables.values():
        out.append(f"**{t.title}.** {t.verdict}")
        for r in t.rows:
            if r.better is None and r.key not in ("stable_range",):
                continue
            for s in t.schemes:
                c = r.cells[s]
                v, pv = c.get("value"), c.get("paper")
                if v is None or pv is None or r.key == "stable_range":
                    continue
                v, pv = float(v), float(pv)
                # a stand-in (another setting run where the planned one could not
                # be) is named, so its number is not read as the planned run's
                tag = (f" (from the stand-in run [{c['label']}]; the planned run is "
                       f"{c.get('primary_status')})" if c.get("label") else "")
                if r.key == "r2":
                    a, b = 1 - v, 1 - pv
                    if b > 0 and a >= 0 and (a > 2 * b or a < b / 2):
                        out.append(
                            f"{t.name}, {r.label}, {scheme_label(s)}: measured {v:.4f} "
                            f"(1 − r² = {a:.2g}) against the paper's {pv:.4f} "
                            f"(1 − r² = {b:.2g}){tag}."
                        )
                elif pv > 0 and v > 0 and (v > 1.5 * pv or v < pv / 1.5):
                    ratio = v / pv
                    big, small = (
                        ("wider", "narrower") if r.key.startswith("w_") else ("larger", "smaller")
                    )
                    word = f"{ratio:.2g} × {big}" if ratio >= 1 else f"{1 / ratio:.2g} × {small}"
                    out.append(
                        f"{t.name}, {r.label}, {scheme_label(s)}: measured "
                        f"{fmt_num(v, '.4g')} against the paper's "
                        f"{fmt_num(pv, '.4g')} ({word}){tag}."
                    )
    return out


def report_markdown(
    g: Gathered,
    tables: dict[str, Table],
    extras: list[Extra],
    figures: dict[str, str],
    notes: list[str],
) -> str:
    versions = sorted(
        {str(e.summary.get("code_version")) for e in g.entries.values() if e.summary}
        | {str(s.get("code_version")) for sw in g.sweeps.values() for s in sw.rows["_summary"] if s}
    )
    L = [
        "# psph-bench report: MPM, GSPH and P-SPH against the paper",
        "",
        "Regenerated by `psph report` from the completed runs under `results/runs/` "
        f"({_build_kind(g)}). Every measured cell "
        "traces to a run summary copied to `results/summaries/<config>/<scheme>/<hash>.json` "
        "(named in each table's CSV), which records its code version. "
        f"Code version(s): {', '.join(versions) or 'none'}.",
        "",
        'Paper: Perea & Cordero, "A Stable Hybrid Potential–SPH Technique to Enforce the Fluid '
        'Incompressibility"; its values are in `configs/paper_values.yaml`, cited by table.',
        "",
    ]
    L += ["## Verdicts at a glance", ""]
    for t in tables.values():
        L.append(f"* **{t.title}** — {t.verdict}")
    for x in extras:
        if x.verdict:
            L.append(f"* **{x.title}** — {x.verdict}")
    L.append("")
    if notes:
        L += ["## Notes on this build", ""] + [f"* {n}" for n in notes] + [""]
    L += [
        "## Paper tables",
        "",
        "Each cell: the measured value beside the paper's. A run without a result shows its "
        "status; where a stand-in setting was run instead its value follows, labelled in "
        "brackets.",
        "",
    ]
    embedded: set[str] = set()
    for t in tables.values():
        L += [
            f"### {t.title}",
            "",
            f"{t.cite}: *{t.caption}*",
            "",
            table_markdown(t),
            f"**Verdict.** {t.verdict}",
            "",
        ]
        L += [f"* {v}" for v in t.verdicts] + [""]
        if t.notes:
            L += [f"* *Note:* {n}" for n in t.notes] + [""]
        if t.settings:
            L += ["Run settings:", ""] + [f"* {s}" for s in t.settings] + [""]
        if t.figure and t.figure in figures and t.figure not in embedded:
            embedded.add(t.figure)
            L += [f"![{t.figure}](figures/{t.figure})", "", f"*{figures[t.figure]}*", ""]
        elif t.figure and t.figure in figures:
            L += [f"Figure: `figures/{t.figure}` (above).", ""]
        L += [f"Files: `tables/{t.name}.md`, `tables/{t.name}.csv`, `tables/{t.name}.tex`.", ""]
    shown = {t.figure for t in tables.values() if t.figure}
    with_extra = {x.figure for x in extras if x.figure and x.figure in figures}
    L += ["## Figures", ""]
    for name, caption in figures.items():
        if name in shown:
            L += [f"* `figures/{name}` (with its table above): {caption}"]
        elif name in with_extra:
            L += [f"* `figures/{name}` (with its table below): {caption}"]
    L.append("")
    for name, caption in figures.items():
        if name not in shown and name not in with_extra:
            L += [f"### {name}", "", caption, "", f"![{name}](figures/{name})", ""]
    L += ["## Beyond the paper", ""]
    for x in extras:
        L.append(extra_markdown(x, "###", figures.get(x.figure) if x.figure in with_extra
                                else None))
        L.append(f"File: `tables/extra_{x.name}.md`, `tables/extra_{x.name}.csv`.\n")
    L += ["## Findings: where the measurement disagrees with the paper", "",
          "Each table's verdict, then every cell where the measurement and the paper's "
          "value differ by more than a factor of 1.5 either way (widths, ς) or, for r², by "
          "more than a factor of 2 in 1 − r². Smaller differences, and the stable ranges, "
          "are in the tables and their verdicts, not listed here.", ""]
    L += [f"* {f}" for f in findings(tables)] + [""]
    L += [
        "## Departures from the paper",
        "",
        markdown_table(["item", "the paper", "this suite"], departures(g, tables), ["l", "l", "l"]),
        "",
    ]
    L += ["## Metric definitions (docs/metrics.md)", ""]
    L += [f"* **{k}**: {v}" for k, v in METRIC_NOTES] + [""]
    at = L.index("## Verdicts at a glance")
    L[at:at] = contents(L) + [""]
    return "\n".join(L)


def _build_kind(g: Gathered) -> str:
    if g.full:
        return "with the full studies"
    if any(sw.committed for sw in g.sweeps.values()):
        return "default suite, the full studies' sweeps from their committed summaries"
    return "default suite"


def anchor(heading: str, seen: dict[str, int]) -> str:
    """The anchor GitHub gives a heading: lower case, only word characters,
    spaces and hyphens kept, spaces to hyphens, repeats numbered."""
    slug = re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")
    n = seen.get(slug, 0)
    seen[slug] = n + 1
    return slug if n == 0 else f"{slug}-{n}"

def contents(lines: list[str]) -> list[str]:
    """A linked contents list of the report's ## and ### headings."""
    out = ["## Contents", ""]
    seen: dict[str, int] = {"contents": 1}
    for line in "\n".join(lines).splitlines():  # entries may hold several lines
        m = re.match(r"^(##|###) (.+)$", line)
        if m:
            text = m.group(2)
            indent = "" if m.group(1) == "##" else "  "
            out.append(f"{indent}* [{text.replace('`', '')}](#{anchor(text, seen)})")
    return out
