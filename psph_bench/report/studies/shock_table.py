"""A shock-tube paper table (Tables 3-6): r² and the three feature widths of
one field (density or velocity) per scheme, beside the paper's values."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from psph_bench import figures as figs
from psph_bench.report.gathering import Gathered, pick, schemes_in
from psph_bench.report.model import Row, Table, fmt4
from psph_bench.report.panels import shock_panels
from psph_bench.report.provenance import run_settings
from psph_bench.report.study import Build
from psph_bench.report.verdicts import judge, make_cell

_SHOCK_ROWS = (
    ("r2", "r²", r"$r^2$", "larger", "r2_{f}", fmt4),
    ("w_rt", "W_rt (rarefaction tail)", r"$W_\mathrm{rt}$", "smaller", "w_rt_{f}", fmt4),
    ("w_cd", "W_cd (contact)", r"$W_\mathrm{cd}$", "smaller", "w_cd_{f}", fmt4),
    ("w_sw", "W_sw (shock)", r"$W_\mathrm{sw}$", "smaller", "w_sw_{f}", fmt4),
)

def _metric_getter(key: str) -> Callable[[dict], Any]:
    return lambda s: (s.get("metrics") or {}).get(key)

def shock_table(g: Gathered, paper: dict, name: str, role: str) -> Table:
    pv = paper[name]
    fld = pv["field"]
    schemes = schemes_in(g, role)
    picks = {s: pick(g, role, s) for s in schemes}
    what = "density" if fld == "rho" else "velocity"
    case = "Sod's shock tube" if role == "sod" else "blast wave"
    rows = []
    for key, label, tex, better, mkey, fmt in _SHOCK_ROWS:
        lab = label
        if key == "w_cd" and fld == "u":
            lab = "W_cd (contact; FWHM of the velocity blip)"
        cells = {
            s: make_cell(picks[s], _metric_getter(mkey.format(f=fld)), fmt, pv.get(key, {}).get(s))
            for s in schemes
        }
        rows.append(Row(key, lab, tex, better, cells))
    t = Table(
        name,
        f"Table {name[-1]}: {case}, {what}",
        pv["cite"],
        pv["caption"].strip(),
        schemes,
        rows,
        figure="fig3_sod.png" if role == "sod" else "fig4_blast.png",
    )
    judge(t, {k: f for k, *_, f in _SHOCK_ROWS})
    t.settings = run_settings(g, role)
    t.notes = [
        f"Widths in the case's length unit, fitted over the particles of each wave's interval "
        f"inside the evaluation window (docs/metrics.md): W = 2.563 σ of the Gaussian that, convolved "
        f"with the exact {what}, fits the particles."
    ]
    if role == "blast":
        # Said here, beside the numbers compared, and not only under Departures.
        t.notes.append(
            "The paper states t = 7.5e-4 for these values (with dt = 8e-5, 9.4 steps); the "
            "suite compares them with its runs at t = 7.5e-3, Puri & Ramachandran's (2014) "
            "time, from whom the paper takes its set-up, reading 7.5e-4 as a typo (Departures "
            "from the paper). At the literal time the waves have moved a tenth as far: "
            "'Extra: the blast wave at the paper's literal time' runs it "
            "(`configs/blast_paper_time.yaml`) and shows why its widths cannot be from then."
        )
    if fld == "u":
        t.notes.append(
            "The exact velocity is flat across the contact, so the velocity W_cd is "
            "the full width at half maximum of the velocity blip there (docs/metrics.md)."
        )
    return t


def build_tube(b: Build, role: str, names: tuple[str, str], figure: str, title: str,
               caption: str) -> None:
    """A shock tube's two tables (density, velocity) and its figure, where ``role`` is planned."""
    if role not in b.roles:
        return
    for name in names:
        b.table(shock_table(b.g, b.paper, name, role))
    panels, info = shock_panels(b.g, role)
    b.figure(figure, figs.fig_shock(panels, info, title), caption)
