"""The blast wave at the paper's literal time, t = 7.5e-4: the evidence for
comparing Tables 5-6 at 7.5e-3 instead.

The paper states its blast-wave values at t = 7.5e-4 (dt = 8e-5, 9.4 steps)
and its contact at x_cd = 0.1081; Puri & Ramachandran (2014), whose set-up it
takes, end the same blast at 7.5e-3, and the suite's Tables 5-6 compare
there (docs/design's reading, REPORT.md's Departures). This study runs every
scheme's default at the literal time (``configs/blast_paper_time.yaml``) and
sets, beside the paper's widths, what the exact solution says of that time:
how far the whole wave pattern (rarefaction head to shock) extends, and where
the contact is, at both times. A width the paper quotes that exceeds the
extent of all three waves together cannot be a fit at that time.

Output: ``extra_blast_paper_time``, with its verdict among the glance lines.
"""

from __future__ import annotations

import pandas as pd

from psph_bench import config as config_mod
from psph_bench.cases import shock_tube
from psph_bench.report.gathering import summary_relpath
from psph_bench.report.model import Extra, scheme_label
from psph_bench.report.plan import SCHEME_ORDER, RunSpec
from psph_bench.report.study import Build, Study

ROLE = "blast_literal"
CONFIG = "blast_paper_time.yaml"
#: The paper suite's blast config: the time the tables are compared at.
COMPARED = "blast.yaml"
WIDTHS = (("w_rt", "W_rt"), ("w_cd", "W_cd"), ("w_sw", "W_sw"))
#: Widths not shown as measured at this time: the rarefaction tail's fit has
#: a handful of particles between the fan's tail and the contact, and its
#: sigma reaches the fit's cap (a quarter of its interval) for every scheme
#: (W_rt = 0.0138 for all three), so it would measure the interval.
UNMEASURED = ("w_rt",)


def study_runs() -> list[RunSpec]:
    # a side study's runs (side set): not the paper suite's, whose tables
    # (extra_l1, extra_parity, ...) read every run with no side
    return [RunSpec(ROLE, CONFIG, s, side=ROLE) for s in SCHEME_ORDER]


def _waves(config: str) -> tuple[float, float, float]:
    """(t, extent of the wave pattern, contact position) of the exact solution."""
    cfg = config_mod.load(config_mod.CONFIG_DIR / config)
    waves = shock_tube.exact(cfg).wave_positions(cfg["t_end"], cfg["x0"])
    xs = [w[k] for w in waves for k in ("x_head", "x_tail")]
    contact = next(w["x_head"] for w in waves if w["kind"] == "contact")
    return float(cfg["t_end"]), max(xs) - min(xs), float(contact)


def extra(b: Build) -> Extra | None:
    if ROLE not in b.roles:
        return None
    t, extent, x_cd = _waves(CONFIG)
    t2, extent2, x_cd2 = _waves(COMPARED)
    paper = b.paper["table5"]
    recs = []
    for s in SCHEME_ORDER:
        e = b.g.entries.get(f"{ROLE}/{s}")
        summ = e.summary if e is not None else None
        m = (summ or {}).get("metrics") or {}
        rec = {"scheme": scheme_label(s), "status": (summ or {}).get("status", "not run")}
        for key, label in WIDTHS:
            if key not in UNMEASURED:
                rec[f"{label} ρ measured"] = m.get(f"{key}_rho")
            rec[f"{label} ρ paper"] = paper[key].get(s)
        rec["r² ρ measured"] = m.get("r2_rho")
        rec["summary"] = summary_relpath(summ) if summ else None
        recs.append(rec)
    df = pd.DataFrame.from_records(recs)
    quoted = [float(paper[k][s]) for k, _ in WIDTHS for s in SCHEME_ORDER if s in paper[k]]
    over = [w for w in quoted if w > extent]
    stated = b.paper.get("settings", {}).get("blast", {}).get("x_cd")
    verdict = (
        f"At the paper's literal t = {t:g} the exact rarefaction head, contact and shock span "
        f"{extent:.3g} in x together; {len(over)} of the paper's {len(quoted)} Table 5 widths "
        f"exceed that (up to {max(quoted):.3g}), so they cannot be fits at that time. At "
        f"t = {t2:g}, where the suite compares them, the waves span {extent2:.3g}. The exact "
        f"contact is at x = {x_cd:.3g} at {t:g} and {x_cd2:.3g} at {t2:g}"
        + (f" (the paper states {stated:g})" if stated is not None else "") + ".")
    notes = [
        f"Each scheme's default run at t = {t:g} (`configs/{CONFIG}`, the paper's time and "
        "states, 400 particles as Tables 5-6's runs); the widths are fitted as in Tables 5-6 "
        "(docs/metrics.md). A run below the r² gate is `inaccurate`: at the literal time the "
        "waves are a few smoothing lengths apart. W_rt is not shown as measured: the fan's "
        "tail has a handful of particles before the contact at this time, and its fit's σ "
        "sits at the fit's cap (a quarter of its interval) for every scheme, so it would "
        "measure the interval, not the scheme.",
        "The extent is max − min over the exact waves' positions (the rarefaction's head and "
        "tail, the contact, the shock) at t_end; a fitted width is the smearing of one wave, "
        "so the paper's widths larger than the whole pattern's extent rule that time out.",
    ]
    return Extra("blast_paper_time",
                 "Extra: the blast wave at the paper's literal time (t = 7.5e-4)",
                 df, notes, verdict=verdict)


def build(b: Build) -> None:
    b.extra(extra(b))


STUDY = Study("blast_paper_time", build, runs=tuple(study_runs()))
