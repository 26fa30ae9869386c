"""The shock tubes' errors beyond the paper's tables: L1 errors, entropy error
and precursor (extra_l1), and every fitted feature width (extra_features)."""

from __future__ import annotations

import pandas as pd

from psph_bench.report.gathering import Gathered, summary_relpath
from psph_bench.report.model import Extra, scheme_label
from psph_bench.report.plan import suite_runs
from psph_bench.report.provenance import suite_sources
from psph_bench.report.study import Build, Study


def _riemann(g: Gathered):
    """(spec, summary) of the paper suite's shock-tube runs with a summary."""
    return [(spec, e.summary) for spec, e in suite_sources(g) if e.summary.get("case") == "riemann"]


def extra_l1(g: Gathered) -> Extra:
    recs = []
    for spec, s in _riemann(g):
        m = s.get("metrics") or {}
        recs.append(
            {
                "case": s["config"],
                "scheme": scheme_label(spec.scheme),
                "status": s["status"],
                "N": s.get("n_particles"),
                "L1 ρ": m.get("l1_rho"),
                "L1 u": m.get("l1_u"),
                "L1 p": m.get("l1_p"),
                "L1 e": m.get("l1_e"),
                "entropy L1 (P/ρ^γ)": m.get("entropy_error"),
                "precursor": m.get("precursor"),
                "summary": summary_relpath(s),
            }
        )
    return Extra(
        "l1",
        "Extra: L1 errors, entropy error and precursor per case and scheme",
        pd.DataFrame.from_records(recs),
        [
            "L1(f) = mean |f_i − f_exact(x_i)| over the particles in the evaluation window; "
            "entropy: L1 of P/ρ^γ on the plateaus and the fan; precursor: distance from the "
            "exact shock to the farthest unshocked particle with |u − u_exact| > 1 % of the "
            "post-shock velocity (whole domain minus a strip H_max at each wall)."
        ],
    )

def extra_features(g: Gathered) -> Extra:
    recs = []
    for spec, s in _riemann(g):
        widths = (s.get("metrics") or {}).get("widths") or {}
        for fld in ("rho", "u"):
            for w in widths.get(fld) or []:
                recs.append(
                    {
                        "case": s["config"],
                        "scheme": scheme_label(spec.scheme),
                        "field": fld,
                        "wave": w.get("wave"),
                        "x": w.get("x"),
                        "W": w.get("width"),
                        "σ": w.get("sigma"),
                        "δ": w.get("delta"),
                        "δ (spacings)": w.get("delta_spacings"),
                        "method": w.get("method"),
                        "blip amplitude": w.get("blip_amplitude"),
                        "particles": w.get("n_points"),
                    }
                )
    return Extra(
        "features",
        "Extra: fitted feature widths and position errors",
        pd.DataFrame.from_records(recs),
        [
            "W = 2.563 σ; δ is the fitted shift of the feature (its position error), also "
            "in dense-side particle spacings; method `blip` marks a flat exact field "
            "(velocity at the contact): W is then the FWHM of the blip."
        ],
    )


def build(b: Build) -> None:
    if b.roles & {"sod", "blast"}:
        b.extra(extra_l1(b.g))
        b.extra(extra_features(b.g))


STUDY = Study("shock_errors", build, runs=(*suite_runs("sod"), *suite_runs("blast")))
