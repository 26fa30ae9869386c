"""The dissipation studies behind the defaults (extra_dissipation): each
parameter of PARAMETERS at each of its values on both shock tubes at the
paper's gamma, everything else at its default, and whether the default keeps
docs/schemes.md's value."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import pandas as pd

from psph_bench import config as config_mod
from psph_bench.report.gathering import Gathered, summary_relpath
from psph_bench.report.model import Extra, extra_fmt, scheme_label
from psph_bench.report.plan import RunSpec
from psph_bench.report.study import Build, Study


class Parameter(NamedTuple):
    """One dissipation parameter run at each of its values on both shock tubes
    at the paper's gamma, everything else at its default: a default's evidence."""

    label: str                  # the parameter as the table names it
    keys: dict[str, str]        # scheme -> its config key
    values: tuple               # the values run
    design: Any = None          # docs/schemes.md's value (the same for every scheme)


#: The parameters behind the dissipation defaults: the conductivity
#: coefficient (mpm.alpha_u 0.1, psph.alpha_u 1) and MPM's kernel average in
#: the dissipation terms (mpm.dissipation_kernel mean).
PARAMETERS = (
    Parameter("α_u", {"mpm": "mpm.alpha_u", "psph": "psph.alpha_u"}, (0.1, 0.3, 1.0), 1.0),
    Parameter("dissipation kernel", {"mpm": "mpm.dissipation_kernel"}, ("mean", "hbar"), "mean"),
)
#: A default leaves docs/schemes.md's value only for one that lowers L1(rho) by more
#: than this fraction on both shock tubes, stable on both: the bar that keeps
#: a one-percent difference from rewriting the design.
STUDY_DEPART = 0.05

#: A metric whose values over the study differ by at most this fraction is a tie.
STUDY_TIE = 0.001

#: The metrics the study compares (lower is better for each) and their labels.
STUDY_METRICS = {
    "l1_rho": "L1 ρ", "l1_u": "L1 u", "l1_p": "L1 P", "l1_e": "L1 e",
    "entropy_error": "entropy", "w_rt_rho": "W_rt ρ", "w_cd_rho": "W_cd ρ",
    "w_sw_rho": "W_sw ρ", "precursor": "precursor",
}

ROLE = "dissipation_"  # role prefix of the studies' runs (an id, never parsed)


@dataclass(frozen=True)
class StudyRun:
    """A run of a dissipation study: the tube, the parameter, its key and value."""

    case: str
    param: Parameter = field(compare=False)  # (holds a dict: not hashed; key says which)
    key: str = ""
    value: Any = None


def value_text(v):
    return f"{v:g}" if isinstance(v, float) else str(v)


def study_runs() -> list[RunSpec]:
    """Each parameter at each value on both tubes, for every scheme that has it."""
    return [RunSpec(f"{ROLE}{case}_{key}={v}", f"{case}.yaml", s, (f"{key}={v}",),
                    label=f"{p.label} = {value_text(v)}", side=StudyRun(case, p, key, v))
            for case in ("sod", "blast")
            for p in PARAMETERS for s, key in p.keys.items() for v in p.values]


def _finite(v: Any) -> float | None:
    """``v`` as a float, None where undefined (None, NaN, infinite)."""
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def study_verdict(grp: pd.DataFrame, scheme: str, key: str) -> str:
    """Whether the default keeps docs/schemes.md's value or leaves it, against STUDY_DEPART."""
    st = next(st for st in PARAMETERS if key in st.keys.values())
    design = value_text(st.design)
    default = grp.loc[grp["default"] == "yes", "value"]
    default = default.iloc[0] if len(default) else None

    def gain(v: str) -> dict[str, float] | None:
        """Per case, the fractional L1(rho) drop from the design value to v (None: unusable)."""
        out = {}
        for case, c in grp.groupby("case", sort=False):
            a, b = c[c["value"] == design], c[c["value"] == v]
            if a.empty or b.empty or (b["status"] != "stable").any():
                return None
            la, lb = _finite(a["L1 ρ"].iloc[0]), _finite(b["L1 ρ"].iloc[0])
            if la is None or lb is None or la == 0:
                return None  # an undefined L1 compares with nothing
            out[case] = 1.0 - lb / la
        return out

    def said(d: dict[str, float]) -> str:
        return " and ".join(f"{-x:+.1%} on {case}" for case, x in d.items())

    gains = {v: gain(v) for v in grp["value"].unique() if v != design}
    clears = {v: d for v, d in gains.items() if d and min(d.values()) > STUDY_DEPART}
    head = f"{scheme}, {key}: the default {default}"
    if default != design:
        d = gains.get(default)
        why = (f"changes L1 ρ by {said(d)} against docs/schemes.md's {design}" if d else
               "has no stable comparison on both tubes")
        ok = default in clears
        return (f"{head} leaves docs/schemes.md's {design}: it {why}"
                + ("" if ok else f", short of the {STUDY_DEPART:.0%} bar on both tubes") + ".")
    if clears:
        v, d = max(clears.items(), key=lambda kv: min(kv[1].values()))
        return (f"{head} is docs/schemes.md's, but {v} changes L1 ρ by {said(d)}, past the "
                f"{STUDY_DEPART:.0%} bar on both tubes: the default should move.")
    best = {v: d for v, d in gains.items() if d}
    tail = ""
    if best:
        v, d = max(best.items(), key=lambda kv: min(kv[1].values()))
        tail = f" (the best, {v}: {said(d)})"
    return (f"{head} keeps docs/schemes.md's value: no other value stable on both tubes lowers "
            f"L1 ρ by more than {STUDY_DEPART:.0%} on both{tail}.")

def extra_dissipation(g: Gathered) -> Extra | None:
    """The dissipation studies: each parameter of PARAMETERS at each of its values
    on both shock tubes, per scheme.

    The notes count, per case, scheme and parameter, at which value each metric
    is lowest: the evidence for the defaults (mpm.alpha_u, psph.alpha_u,
    mpm.dissipation_kernel), read from the runs rather than typed in."""
    recs = []
    for spec in g.plan.runs:
        e = g.entries[spec.id]
        if not isinstance(spec.side, StudyRun) or e.summary is None:
            continue
        s = e.summary
        key, value = spec.side.key, spec.side.value
        default = config_mod.get(config_mod.load(spec.path()), key)
        m = s.get("metrics") or {}
        recs.append({
            "case": spec.side.case,
            "scheme": scheme_label(spec.scheme),
            "parameter": key,
            "value": value_text(value),
            "default": "yes" if value == default else "",
            "status": s["status"],
            "r² ρ": m.get("r2_rho"),
            **{label: m.get(k) for k, label in STUDY_METRICS.items()},
            "summary": summary_relpath(s),
        })
    if not recs:
        return None
    df = pd.DataFrame.from_records(recs)
    notes = [
        "Each parameter at each value on the paper-suite configs (γ = 1.46), everything else "
        "at its default: " + "; ".join(
            f"{', '.join(st.keys.values())} at {', '.join(map(value_text, st.values))}"
            for st in PARAMETERS)
        + ". Every metric here is an error (lower is better) except r², which is better "
        "nearer 1. mpm.dissipation_kernel: the "
        "kernel gradient of the viscosity and conductivity terms, mean = ½(F_i(H_i)/Ω_i + "
        "F_j(H_j)/Ω_j) (docs/schemes.md, Phantom), hbar = F(r, (H_i + H_j)/2) without Ω (PySPH).",
    ]
    for (case, scheme, key), grp in df.groupby(["case", "scheme", "parameter"], sort=False):
        best: dict[str, list[str]] = {}
        same = []
        for label in STUDY_METRICS.values():
            col = grp[label].astype(float)
            if not col.notna().any():
                continue
            lo, hi = col.min(), col.max()
            if hi - lo <= STUDY_TIE * max(abs(hi), abs(lo)):
                same.append(label)  # no dependence on the parameter worth the name
            else:
                best.setdefault(grp.loc[col.idxmin(), "value"], []).append(label)
        n = sum(len(v) for v in best.values())
        parts = [f"{v} on {len(ls)} ({', '.join(ls)})" for v, ls in
                 sorted(best.items(), key=lambda kv: -len(kv[1]))]
        if same:
            parts.append(f"within {STUDY_TIE:.1%} at every value: {', '.join(same)}")
        weak = grp[grp["status"] != "stable"]
        tail = ("" if weak.empty else "; not stable at " + ", ".join(
            f"{r['value']} ({r['status']}, r² ρ = {extra_fmt(r['r² ρ'])})"
            for _, r in weak.iterrows()))
        spread = ""
        if "L1 ρ" in grp and grp["L1 ρ"].notna().sum() > 1:
            l1 = grp["L1 ρ"].astype(float)
            spread = f" L1 ρ spans {l1.min():.4g}-{l1.max():.4g} ({l1.max() / l1.min() - 1:.1%})."
        notes.append(f"{case}, {scheme}, {key}: of the {n} metrics that it moves, the lowest at "
                     + "; ".join(parts) + tail + "." + spread)
    notes += [study_verdict(grp, scheme, key) for (scheme, key), grp in
              df.groupby(["scheme", "parameter"], sort=False)]
    return Extra(
        "dissipation",
        "Extra: the dissipation studies behind the defaults (α_u, MPM's kernel average)",
        df,
        notes,
    )


def build(b: Build) -> None:
    b.extra(extra_dissipation(b.g))


STUDY = Study("dissipation", build, runs=tuple(study_runs()))
