"""How far a scene's verdict against PySPH moves with h alone, in both codes (``--full``).

Issue #15 asks MPM with its best switch for L1(v_φ) ≤ 0.049 on Gresho 64²
and a Kelvin–Helmholtz growth rate ≥ 2.08 at 100²: PySPH's MPM at α ≥ 0.1
with its Gaussian at kernel_factor K = 1.2. A single run at a single h
cannot say whether a few percent between two codes is a difference of
schemes: on a lattice the kernel's edge crosses shells of neighbours as h
moves, and a flow's error moves with it. This study runs both codes at the
same five smoothing lengths around PySPH's (K = 1.18 to 1.22, h ±1.7 %; the
suite's neighbour count n V_d H^d with H = 3h is π(3K)² in 2D): the suite's
MPM with the Morris–Monaghan switch from α_min and PySPH's Gaussian (the
scene's variant ``MPM_MM_GAUSSIAN``, whose K = 1.2 run is this study's),
the same with the suite's Wendland C4 at the same counts, and PySPH's runs
from ``make peers`` (``<case>/<setting>_k<K>``; K = 1.2 is the anchor's own
run). Gresho starts both codes from the suite's 64² lattice; Kelvin–Helmholtz
runs each code's own set-up of McNally et al.'s problem (PySPH's example at
nx = 100).

Output: per scene (:data:`BANDS`), the extra table ``h_<scene>`` and
``figures/fig_h_<scene>.png`` (the metric against the neighbour count: the
three series and the value asked).
"""

from __future__ import annotations

import math
import statistics
from dataclasses import dataclass, replace

import matplotlib.pyplot as plt
import pandas as pd
from matplotlib.figure import Figure

from psph_bench.figures import EXACT_COLOUR, SCHEME_COLOURS, style
from psph_bench.peers.codes import (
    PYSPH_KERNEL_FACTOR,
    SCENE_KERNEL_FACTORS,
    kernel_factor_setting,
    pysph_gaussian_neighbours,
)
from psph_bench.report.gathering import path_under, summary_relpath
from psph_bench.report.model import Extra, extra_fmt
from psph_bench.report.plan import RunSpec
from psph_bench.report.scene_model import (
    MPM_MM_GAUSSIAN,
    MPM_MM_GAUSSIAN_ZERO,
    neighbours_text,
    value_of,
)
from psph_bench.report.scene_peers import peer_results
from psph_bench.report.studies.scenes import SCENES, scene_runs
from psph_bench.report.study import Build, Study

FACTORS = tuple(sorted((*SCENE_KERNEL_FACTORS, PYSPH_KERNEL_FACTOR)))
#: The suite's two series: PySPH's kernel, and the suite's default kernel.
KERNELS = {"gaussian": "Gaussian", "wendland_c4": "C4"}
SERIES = {"gaussian": "suite MPM, M–M switch, Gaussian (PySPH's kernel)",
          "wendland_c4": "suite MPM, M–M switch, Wendland C4 (the suite's kernel)"}
ROLE = "h_"  # role prefix of the study's runs (an id, never parsed)


@dataclass(frozen=True)
class Band:
    """One scene's question: a metric at one resolution against what issue #15 asks."""

    scene: str          # a key of SCENES
    n: int              # particles.n: the anchor's resolution
    metric: str         # the runs' metrics key
    label: str          # how the table names it
    peer: str           # PySPH's anchor run (case/setting); the band's add _k<K>
    asked: float        # the value issue #15 asks for
    better: str         # "lower" (asked: at most) or "higher" (at least)
    title: str

    @property
    def asked_text(self) -> str:
        return f"{'≤' if self.better == 'lower' else '≥'} {self.asked:g}"


BANDS = (
    Band("gresho", 4096, "l1_vphi", "L1 v_φ", "gresho/mpm_a0.1_64", 0.049, "lower", "Gresho 64²"),
    Band("kelvin_helmholtz", 10000, "growth_rate", "growth rate", "kh/mpm_a0.1_nx100", 2.08,
         "higher", "Kelvin–Helmholtz 100²"),
)


def _scene_run(band: Band, variant: str = MPM_MM_GAUSSIAN.key) -> RunSpec:
    """The scene's own run of a variant (MPM_MM_GAUSSIAN) at the band's count."""
    (spec,) = [r for r in scene_runs(SCENES[band.scene])
               if r.side.variant == variant and r.side.n == band.n]
    return spec


def _zero_start_value(b: Build, band: Band) -> float | None:
    """The band's metric from PySPH's start of the switch (alpha_i from 0):
    the scene's run of MPM_MM_GAUSSIAN_ZERO at the band's count, at PySPH's K."""
    e = b.g.entries.get(_scene_run(band, MPM_MM_GAUSSIAN_ZERO.key).id)
    s = e.summary if e else None  # absent outside the full build
    return value_of((s.get("metrics") or {}).get(band.metric)) if s else None


#: The two starts of the switch the note compares, as it names them.
FROM_FLOOR, FROM_ZERO = "from the floor", "from α = 0 (PySPH's start)"


def starts_note(b: Build, frames: dict[str, pd.DataFrame]) -> str:
    """Which start of the switch meets issue #15's bar on each band, at PySPH's
    K: from the floor (the band's K = 1.2 run) and from 0 (PySPH's start).
    "MPM with its best switch setting" asks one setting of both scenes."""
    per = {}
    for band in BANDS:
        df = frames.get(band.scene)
        floor = (value_of(df.loc[df["K"] == PYSPH_KERNEL_FACTOR,
                                 f"suite Gaussian {band.label}"].iloc[0])
                 if df is not None else None)
        per[band] = {FROM_FLOOR: floor, FROM_ZERO: _zero_start_value(b, band)}
    if any(v is None for vals in per.values() for v in vals.values()):
        return ""
    parts, both = [], []
    for start in (FROM_FLOOR, FROM_ZERO):
        parts.append(f"{start}: " + ", ".join(
            f"{band.title} {extra_fmt(vals[start])} "
            f"{'meets' if _meets(band, vals[start]) else 'misses'} {band.asked_text}"
            for band, vals in per.items()))
        if all(_meets(band, vals[start]) for band, vals in per.items()):
            both.append(start)
    return ("MPM's Morris–Monaghan switch with PySPH's Gaussian at its h, started two ways: "
            + "; ".join(parts) + ". " +
            (f"The setting that meets both bars: {', '.join(both)}." if both else
             "No one start meets both bars."))


def study_runs() -> list[RunSpec]:
    """The scene's Gaussian-switch run with its kernel and count replaced:
    everything else (the count, the wall-clock guard, the switch and where it
    starts) as the scene runs it, so that the Gaussian at K = 1.2 is that run."""
    out = []
    for band in BANDS:
        base = _scene_run(band)
        keep = tuple(o for o in base.overrides if not o.startswith(("kernel=", "neighbours.")))
        for kernel in KERNELS:
            for k in FACTORS:
                count = neighbours_text(pysph_gaussian_neighbours(k, 2))
                out.append(replace(
                    base, role=f"{ROLE}{band.scene}_{kernel}_k{k}",
                    overrides=(*keep, f"kernel={kernel}", f"neighbours.mpm={count}"),
                    label=f"{SERIES[kernel]}, K = {k}", side=(band.scene, kernel, k)))
    return out


def _peer_setting(band: Band, k: float) -> str:
    return kernel_factor_setting(band.peer, k)


def frame(b: Build, band: Band, done: dict) -> pd.DataFrame | None:
    """One row per kernel factor: each series' value and status, and where it is on disk."""
    runs = {spec.side[1:]: b.g.entries[spec.id].summary for spec in b.g.plan.runs
            if spec.id.startswith(ROLE) and spec.side[0] == band.scene}
    if not any(runs.values()):
        return None
    recs = []
    for k in FACTORS:
        rec = {"K": k, "N_ngb": pysph_gaussian_neighbours(k, 2)}
        for kernel, name in KERNELS.items():
            s = runs.get((kernel, k))
            rec[f"suite {name} {band.label}"] = (
                value_of((s.get("metrics") or {}).get(band.metric)) if s else None)
            rec[f"suite {name} status"] = s["status"] if s else "not run"
        r = done.get(_peer_setting(band, k))
        ok = r is not None and r["status"] == "done"
        rec[f"PySPH {band.label}"] = value_of((r.get("metrics") or {}).get(band.metric)) if ok else None
        rec["PySPH status"] = ("peer run" if ok else
                               "not run (make peers)" if r is None else f"peer run {r['status']}")
        g, p = rec[f"suite Gaussian {band.label}"], rec[f"PySPH {band.label}"]
        rec["suite Gaussian / PySPH"] = g / p if g is not None and p else None
        s = runs.get(("gaussian", k))
        rec["suite Gaussian summary"] = summary_relpath(s) if s else None
        rec["PySPH score"] = path_under(r["score_file"], b.g.root) if ok else None
        recs.append(rec)
    return pd.DataFrame.from_records(recs)


def _span(col: pd.Series) -> tuple[float, float, float] | None:
    vals = [v for v in map(value_of, col) if v is not None]
    if len(vals) < 2:
        return None
    return min(vals), statistics.median(vals), max(vals)


def _span_text(name: str, span) -> str:
    lo, med, hi = span
    return (f"{name}: {extra_fmt(lo)} to {extra_fmt(hi)} (median {extra_fmt(med)}; the "
            f"span is {(hi - lo) / med:.0%} of the median)")


def _meets(band: Band, v: float) -> bool:
    return v <= band.asked if band.better == "lower" else v >= band.asked


def notes_and_verdict(band: Band, df: pd.DataFrame) -> tuple[list[str], str]:
    m = band.label
    cols = {"the suite's Gaussian": f"suite Gaussian {m}", "the suite's C4": f"suite C4 {m}",
            "PySPH": f"PySPH {m}"}
    spans = {name: _span(df[col]) for name, col in cols.items()}
    half = (FACTORS[-1] / FACTORS[0] - 1) / 2
    asked = band.asked_text
    notes = [f"K is PySPH's kernel_factor (h = K Δx, its Gaussian cut at 3h); N_ngb the suite's "
             f"count n π H² for H = 3h, π (3K)², at which the suite's runs are made (the C4 "
             f"series at the same counts). Over K = {FACTORS[0]}–{FACTORS[-1]} (h ±{half:.1%}), "
             f"{m} spans: " + "; ".join(_span_text(n, s) for n, s in spans.items() if s) + "."]
    best = {}
    for name in ("the suite's Gaussian", "PySPH"):
        col = df[cols[name]].map(value_of).astype(float)
        if col.notna().any():
            best[name] = df.loc[col.idxmin() if band.better == "lower" else col.idxmax(), "K"]
    if len(best) == 2 and len(set(best.values())) == 1:
        notes.append(f"Both codes' best {m} in the band is at the same K = {best['PySPH']:g}: "
                     "a feature of that h (the lattice against the kernel's edge), which the two codes "
                     "share, not of either scheme.")
    at = df[df["K"] == PYSPH_KERNEL_FACTOR].iloc[0]
    g, p = value_of(at[cols["the suite's Gaussian"]]), value_of(at[cols["PySPH"]])
    verdict = ""
    if g is not None:
        verdict = (f"{band.title}, MPM with PySPH's kernel at PySPH's own h (K = "
                   f"{PYSPH_KERNEL_FACTOR:g}): {m} {extra_fmt(g)} "
                   f"{'meets' if _meets(band, g) else 'misses'} the {asked} asked")
        if p is not None:
            verdict += f" (PySPH here: {extra_fmt(p)})"
        sg, sp = spans["the suite's Gaussian"], spans["PySPH"]
        if sg and sp:
            ahead = sg[1] <= sp[1] if band.better == "lower" else sg[1] >= sp[1]
            verdict += (f"; over h ±{half:.1%} the suite's median is {extra_fmt(sg[1])} and "
                        f"PySPH's {extra_fmt(sp[1])}, so " +
                        ("the suite is as accurate or more at the median" if ahead else
                         f"the suite's is {abs(sg[1] / sp[1] - 1):.0%} "
                         f"{'above' if band.better == 'lower' else 'below'} PySPH's"))
        verdict += "."
        notes.append(verdict)
    sg = spans["the suite's Gaussian"]
    if sg:
        lo, _, hi = sg
        if _meets(band, lo) != _meets(band, hi):
            notes.append(f"The suite's Gaussian is on both sides of the {asked} asked within "
                         "this band: whether it is met turns on a 1 % change of h, so the "
                         "verdict at PySPH's K is a fact about that h, not about the scheme.")
        else:
            notes.append(f"The suite's Gaussian {'meets' if _meets(band, lo) else 'misses'} the "
                         f"{asked} asked at every K of the band: the verdict does not turn on "
                         "the choice of h within it.")
    return notes, verdict


def fig_band(band: Band, df: pd.DataFrame) -> Figure:
    m = band.label
    with style():
        fig, ax = plt.subplots(figsize=(6.4, 4.4))
        ax.plot(df["N_ngb"], df[f"suite Gaussian {m}"].astype(float), "o-",
                color=SCHEME_COLOURS["mpm"], label=SERIES["gaussian"])
        ax.plot(df["N_ngb"], df[f"suite C4 {m}"].astype(float), "s--",
                color=SCHEME_COLOURS["mpm"], mfc="white", label=SERIES["wendland_c4"])
        ax.plot(df["N_ngb"], df[f"PySPH {m}"].astype(float), "D-", color=EXACT_COLOUR,
                label="PySPH 1.0b2 MPM, α ≥ 0.1 (make peers)")
        ax.axhline(band.asked, color="#999999", lw=1.2, ls=":",
                   label=f"asked: {band.asked_text}")
        ax.axvline(pysph_gaussian_neighbours(PYSPH_KERNEL_FACTOR, 2), color="#bbbbbb", lw=0.8)
        ax.set_xlabel("neighbour count n π H² (PySPH's kernel_factor K: π (3K)²)")
        ax.set_ylabel(m)
        ax.set_title(f"{band.title}: {m} against h, the suite and PySPH", pad=12)
        top = ax.secondary_xaxis("top", functions=(lambda n: (n / math.pi) ** 0.5 / 3,
                                                  lambda k: pysph_gaussian_neighbours(k, 2)))
        top.set_xlabel("K = h / Δx")
        ax.legend(fontsize=8, loc="best")
    return fig


def build(b: Build) -> None:
    done = peer_results(b.g.root)
    frames = {band.scene: frame(b, band, done) for band in BANDS}
    starts = starts_note(b, frames)
    for band in BANDS:
        df = frames[band.scene]
        if df is None:
            continue
        notes, verdict = notes_and_verdict(band, df)
        if starts:
            notes.append(starts)
            if band is BANDS[-1]:  # at a glance once, after both bands' own verdicts
                verdict = f"{verdict} {starts}".strip()
        name = f"fig_h_{band.scene}.png"
        b.figure(name, fig_band(band, df),
                 f"{band.title}, {band.label} against the smoothing length near PySPH's own: "
                 "the suite's MPM (Morris–Monaghan switch from α_min) with PySPH's Gaussian and "
                 "with Wendland C4, and PySPH's MPM at α ≥ 0.1; "
                 f"dotted: what issue #15 asks, grey line: PySPH's K = {PYSPH_KERNEL_FACTOR:g}.")
        b.extra(Extra(f"h_{band.scene}",
                      f"Extra: {band.title}, {band.label} against h near PySPH's (both codes)",
                      df, notes, figure=name, intro=" ".join(__doc__.split("\n\n")[1].split()),
                      verdict=verdict))


STUDY = Study("pysph_h", build, runs=tuple(study_runs()))
