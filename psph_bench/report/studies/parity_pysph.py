"""Parity with PySPH 1.0b2 on its own set-ups (gamma 1.4): L1(rho) of every
scheme against PySPH's, and MPM beside its default with each setting that
separates it from PySPH's MPM (extra_parity)."""

from __future__ import annotations

import statistics
from dataclasses import dataclass

import pandas as pd

from psph_bench import config as config_mod
from psph_bench import peers
from psph_bench.report.analysis import median_interval
from psph_bench.report.gathering import Entry, Gathered, path_under, summary_relpath
from psph_bench.report.model import Extra, scheme_label
from psph_bench.report.plan import SCHEME_ORDER, RunSpec
from psph_bench.report.provenance import suite_sources
from psph_bench.report.study import Build, Study

PARITY = "pysph_"  # role prefix of the runs on PySPH's own set-ups
PARITY_SETTINGS = {
    "switch": ("Morris-Monaghan switch", ("mpm.switch=morris_monaghan",)),
    "cullen_dehnen": ("Cullen-Dehnen switch", ("mpm.switch=cullen_dehnen",)),
    "price2008": ("Price 2008's α_u = 1", ("mpm.alpha_u=1.0",)),
    "gaussian": ("PySPH's kernel (Gaussian, h = 1.2 dx)",
                 ("kernel=gaussian", "neighbours.mpm=7.2")),
    # PySPH's discretisation whole: its kernel and its dissipation kernel average.
    "pysph_form": ("PySPH's kernel and dissipation average (hbar)",
                   ("kernel=gaussian", "neighbours.mpm=7.2", "mpm.dissipation_kernel=hbar")),
}


@dataclass(frozen=True)
class ParityRun:
    """A run on PySPH's set-up of ``case``: ``key`` names its PARITY_SETTINGS entry
    ("" for the scheme's default)."""

    case: str
    key: str = ""


def parity_runs() -> list[RunSpec]:
    """Every scheme on PySPH's set-ups, and MPM with each of PARITY_SETTINGS."""
    runs: list[RunSpec] = []
    for case in ("sod", "blast"):
        runs += [RunSpec(f"{PARITY}{case}", f"{case}.yaml", s, ("gamma=1.4",),
                         side=ParityRun(case)) for s in SCHEME_ORDER]
        runs += [RunSpec(f"{PARITY}{case}_{key}", f"{case}.yaml", "mpm", ("gamma=1.4", *sets),
                         label=label, side=ParityRun(case, key))
                 for key, (label, sets) in PARITY_SETTINGS.items()]
    return runs


def _sources(g: Gathered, parity: bool) -> list[tuple[RunSpec, Entry]]:
    """The runs on PySPH's set-ups (parity) or the paper suite's, with a summary."""
    if not parity:
        return suite_sources(g)
    return [(spec, g.entries[spec.id]) for spec in g.plan.runs
            if g.entries[spec.id].summary is not None and isinstance(spec.side, ParityRun)]


#: ``make peers`` settings behind the measured PySPH columns: (scheme, dt label) -> setting.
PEER_COLUMNS = {("mpm", "its dt"): "mpm", ("mpm", "dt/4"): "mpm_dt2.5e-5",
                ("mpm", "dt/10"): "mpm_dt1e-5", ("gsph", "its dt"): "gsph"}
PEERS_COMMAND = "make peers"


def _peer_runs(root) -> dict[tuple[str, str], dict]:
    """(case, setting) -> the scored ``make peers`` run (status done) under ``root``."""
    return {(r["case"], r["setting"]): r for r in peers.results(root) if r["status"] == "done"}


def extra_parity(g: Gathered, paper: dict) -> Extra | None:
    """L1(rho) on PySPH's set-ups against PySPH 1.0b2, and at the paper's gamma.

    The PySPH columns marked "make peers" come from PySPH's own runs on disk
    (scored by ``psph score``, each with its score file); the columns marked
    "recorded" are the values typed into paper_values.yaml from runs made
    outside the project, kept as the record of what was measured before.
    """
    ref = paper.get("pysph_parity")
    peer = _peer_runs(g.root)
    recs = []
    for parity in (True, False):
        for spec, e in _sources(g, parity):
            s = e.summary
            if s.get("case") != "riemann":
                continue
            case, key = (spec.side.case, spec.side.key) if parity else (spec.role, "")
            l1 = (s.get("metrics") or {}).get("l1_rho")
            pysph = target = verdict = None
            same, own = {}, {}
            if parity and ref:
                # PySPH 1.0b2 itself run with this row's setting, at up to four time steps.
                measured = ref.get("measured", {}).get(case, {}).get(spec.scheme, {})
                same = measured.get(key or "default", {})
                if not spec.label:  # PySPH's own scheme at a refined step
                    own = measured.get("own", {})
            if parity and ref and not spec.label:
                pysph = ref["l1_rho"].get(case, {}).get(spec.scheme)
                target = ref["target"].get(case, {}).get(spec.scheme)
                if target is not None:
                    verdict = ("no result" if l1 is None
                               else "met" if l1 <= target else "missed")
            measured_cols = {}
            score_files = []
            if parity and not spec.label:
                for (scheme, dt_label), setting in PEER_COLUMNS.items():
                    if scheme != spec.scheme:
                        continue
                    r = peer.get((case, setting))
                    measured_cols[f"PySPH 1.0b2 (make peers), {dt_label}"] = (
                        r["l1_rho"] if r else None)
                    if r:
                        score_files.append(path_under(r["score_file"], g.root))
            recs.append({
                "case": case,
                "γ": float(config_mod.load(spec.path(), list(spec.overrides))["gamma"]),
                "scheme": scheme_label(spec.scheme),
                "setting": spec.label or "default",
                "status": s["status"],
                "L1 ρ": l1,
                **measured_cols,
                "PySPH score files": ", ".join(score_files) or None,
                "PySPH 1.0b2 (recorded)": pysph,
                "PySPH 1.0b2, its dt/40 (recorded)": own.get("dt_fortieth"),
                "target (≤)": target,
                "verdict": verdict,
                "PySPH, same setting, its dt (recorded)": same.get("dt_default"),
                "PySPH, same setting, dt/4 (recorded)": same.get("dt_quarter"),
                "PySPH, same setting, dt/10 (recorded)": same.get("dt_tenth"),
                "PySPH, same setting, dt/40 (recorded)": same.get("dt_fortieth"),
                "summary": summary_relpath(s),
            })
    if not recs:
        return None
    return Extra(
        "parity",
        "Extra: accuracy against PySPH 1.0b2 on its own set-ups (and at the paper's γ)",
        pd.DataFrame.from_records(recs),
        [f"{ref['cite']}: Sod 640 + 80 equal-mass particles at t = 0.15, blast wave 400 "
         "particles at t = 0.0075, L1(ρ) over [−0.4, 0.4]; PySPH's GSPH figure is without its "
         "hybrid blend and with ADKE conduction, which the suite's default GSPH lacks."
         if ref else "No PySPH reference values in paper_values.yaml.",
         (f"Columns marked 'make peers' are PySPH 1.0b2's own examples run by `{PEERS_COMMAND}` "
          "in this results tree (results/peers/), scored by `psph score` against the same "
          "exact solution and window; their score files are listed per row. PySPH's Sod GSPH "
          "example ships with its hybrid blend, a different setting from the recorded figure."
          if peer else
          f"No PySPH runs in this results tree: `{PEERS_COMMAND}` runs PySPH's examples and "
          "fills the 'make peers' columns; they are left empty rather than filled from the "
          "recorded values."),
         "Columns marked 'recorded' are values measured before `make peers` existed, typed "
         "into configs/paper_values.yaml; they are the record of that measurement, not a run "
         "in this tree.",
         "Rows at γ = 1.46 are the paper-suite runs of Tables 3-6 (no PySPH figure exists).",
         "The switch rows are MPM with mpm.switch = morris_monaghan or cullen_dehnen (α "
         "between 0.1 and 1); the default keeps α = 1 (docs/schemes.md).",
         *(ref.get("measured", {}).get("notes", []) if ref else [])],
    )


def extra_peer_throughput(g: Gathered) -> Extra:
    """PySPH's particle updates per second beside the suite's, from alternating
    runs of one Sod set-up in the same ``make peers`` session."""
    t = peers.throughput(g.root)
    if t is None:
        df = pd.DataFrame.from_records([{"pair": None, "suite updates/s": None,
                                         "PySPH updates/s": None, "ratio (suite / PySPH)": None}])
        return Extra("peer_throughput", "Extra: throughput beside PySPH 1.0b2 (make peers)", df,
                     [f"Not measured in this results tree: `{PEERS_COMMAND}` runs the suite and "
                      "PySPH alternately on PySPH's Sod set-up and fills this table."])
    recs = [{"pair": i + 1, "suite updates/s": p["suite_updates_per_s"],
             "PySPH updates/s": p["pysph_updates_per_s"], "ratio (suite / PySPH)": p["ratio"],
             "suite wall s": p["suite_wall_s"], "PySPH wall s": p["pysph_wall_s"]}
            for i, p in enumerate(t["pairs"])]
    return Extra(
        "peer_throughput", "Extra: throughput beside PySPH 1.0b2 (make peers)",
        pd.DataFrame.from_records(recs),
        [f"Median ratio {t['median_ratio']:.3g} (suite / PySPH, serial, {len(recs)} pair(s); "
         f"{_interval_text([p['ratio'] for p in t['pairs']])}). "
         f"Suite: {t['suite_config']} with {' '.join(t['suite_set'])}; PySPH {t['version']}: "
         f"`{t['pysph_command']}`; {t['n_particles']} particles, {t['steps']['suite']} and "
         f"{t['steps']['pysph']} steps. Each pair runs the two codes one after the other, so "
         "both see the same machine load; the ratio is the comparable number "
         "(results/peers/throughput/throughput.json)."])


#: Issue #15's speed bar: the suite's updates per second per core at least
#: this many times PySPH's, at a matched neighbour count.
SPEED_BAR = 5.0

#: The coverage the throughput verdict asks of the median's interval.
MEDIAN_COVERAGE = 0.9


def _interval_text(ratios) -> str:
    lo, hi, cover = median_interval(ratios, MEDIAN_COVERAGE)
    return f"the median's order-statistic interval [{lo:.3g}, {hi:.3g}], coverage {100 * cover:.0f} %"


def speed_verdict(median: float, lo: float, hi: float, bar: float = SPEED_BAR) -> str:
    """'met' / 'missed' when the median's whole interval [lo, hi] is on one side
    of the bar; 'not resolved' (saying where the median fell) when it spans it."""
    if lo >= bar:
        return "met"
    if hi < bar:
        return "missed"
    side = "met" if median >= bar else "missed"
    return f"not resolved (the median {side}; the interval spans {bar:g}x)"


_VARIANT_LABELS = {"default": "suite default (Wendland C4)",
                   "gaussian": "PySPH's kernel (Gaussian, cut at 3h)",
                   "pysph_support": "PySPH's force support (gsph.sqrt2_kernel = false)"}


def extra_peer_throughput_2d(g: Gathered) -> Extra:
    """The 2D pairs: PySPH's Kelvin-Helmholtz example and the suite's
    preset at PySPH's own neighbour count, alternating (``make peers``)."""
    title = "Extra: 2D throughput beside PySPH 1.0b2 (Kelvin-Helmholtz, make peers)"
    t2 = peers.throughput_2d(g.root)
    if not t2:
        df = pd.DataFrame.from_records([{"scheme": None, "suite setting": None,
                                         "ratio (suite / PySPH)": None}])
        return Extra("peer_throughput_2d", title, df,
                     [f"Not measured in this results tree: `{PEERS_COMMAND}` runs PySPH's "
                      "Kelvin-Helmholtz example and the suite's preset alternately and fills "
                      "this table."])
    recs, notes, glance = [], [], []
    for scheme, t in t2.items():
        ngb = t["neighbours"]
        for k, ratio in t["median_ratio"].items():
            each = [r["ratio"][k] for r in t["pairs"]]
            lo, hi, cover = median_interval(each, MEDIAN_COVERAGE)
            verdict = speed_verdict(ratio, lo, hi)
            # The same pairs as wall time to the same simulated time: the two
            # codes take different numbers of steps for it (their time-step
            # criteria differ), which the per-update ratio leaves out.
            solve = [r_["ratio"][k] * t["n_particles"]["pysph"]
                     * r_.get("pysph_steps", t["steps"]["pysph"])
                     / (t["n_particles"]["suite"] * t["steps"]["suite"][k]) for r_ in t["pairs"]]
            s_med = statistics.median(solve)
            s_lo, s_hi, _ = median_interval(solve, MEDIAN_COVERAGE)
            if k == "default":
                glance.append(
                    f"{scheme_label(scheme)} {ratio:.3g}x [{lo:.3g}, {hi:.3g}]: {verdict}; "
                    f"in wall time to the same simulated time, where the suite takes "
                    f"{t['steps']['suite'][k]} steps to PySPH's {t['steps']['pysph']}, "
                    f"{s_med:.3g}x [{s_lo:.3g}, {s_hi:.3g}]")
            recs.append({
                "scheme": scheme_label(scheme), "suite setting": _VARIANT_LABELS.get(k, k),
                "PySPH us/particle-step": t["us_per_particle_step"]["pysph"],
                "suite us/particle-step": t["us_per_particle_step"]["suite"][k],
                "ratio (suite / PySPH)": ratio,
                # Every pair's ratio, so the median's spread shows beside it.
                "each pair's ratio": ", ".join(f"{r:.3g}" for r in each),
                "median's interval (coverage)": f"[{lo:.3g}, {hi:.3g}] ({100 * cover:.0f} %)",
                f"ratio >= {SPEED_BAR:g}": verdict,
                "wall-time ratio to the same t (median, interval)":
                    f"{s_med:.3g} [{s_lo:.3g}, {s_hi:.3g}]",
                "PySPH neighbours (n V H^d)": ngb["pysph"]["volume"],
                "PySPH neighbours inside H": ngb["pysph"]["within"],
                "suite neighbours inside H": ngb["suite"][k],
                "suite list entries per particle": t["list_entries_per_particle"][k]})
        notes.append(
            f"{scheme_label(scheme)}: median of {len(t['pairs'])} pair(s); PySPH {t['version']} "
            f"`{t['pysph_command']}` ({t['n_particles']['pysph']} particles, "
            f"{t['steps']['pysph']} steps), the suite {t['suite_config']} with "
            f"{' '.join(t['suite_set']['default'])} ({t['n_particles']['suite']} particles, "
            f"{t['steps']['suite']['default']} steps, {t['threads']} thread).")
    notes += [
        "Each pair runs PySPH, then each suite setting, one after the other, on one core: "
        "the ratio is the comparable number, the microseconds are this machine's. The "
        "suite's neighbour count is set to PySPH's n V_d H^d (its Gaussian support 3h); the "
        "measured counts inside the support are shown for both codes. The suite's GSPH "
        "default uses eq. 11's sqrt(2) H force support, so it interacts about twice the "
        "pairs PySPH's GSPH does at the same neighbour count.",
        f"Issue #15 asks for at least {SPEED_BAR:g}x at a matched neighbour count "
        "(results/peers/throughput_2d/<scheme>/throughput.json). Each pair's ratio scatters "
        "with this shared machine's load, so the verdict reads an interval, not the median "
        "alone: the order-statistic interval for the median of the pairs (distribution-free: "
        f"[x_(k), x_(n+1-k)], its coverage at least {100 * MEDIAN_COVERAGE:.0f} % where the "
        "pair count allows, shown beside it). 'met' when all of it is at or above the bar, "
        "'missed' when all of it is below, 'not resolved' when it spans the bar: more pairs, "
        "or a quieter machine, would then decide.",
        "The wall-time ratio reads the same pairs as time to the same simulated time: each "
        "pair's ratio times (PySPH's particles x steps) / (the suite's particles x steps). The "
        "codes' time-step criteria differ, and where the suite takes more steps for the same "
        "time (the counts are in the notes above) this ratio is the lower one. Issue #15's "
        "bar is stated per particle update, and the verdict reads that one.",
        "Each scheme's pairs run the simulated time shown in its command (peers.paired.KH_TF), "
        "long enough for the suite's run to last seconds. The ratio depends on it: both codes' "
        "steps get dearer as the flow leaves its lattice, PySPH's more, so MPM's ratio over the "
        "first 0.01 alone (the protocol until 2026-12-25) is lower: its pairs are kept in "
        "results/peers/throughput_2d/mpm_tf0.01_pairs.log (docs/scenes.md, 'Speed beside "
        "PySPH in 2D')."]
    return Extra("peer_throughput_2d", title, pd.DataFrame.from_records(recs), notes,
                 verdict=(f"Suite / PySPH particle updates per second per core, median of the "
                          f"pairs and its interval, against the {SPEED_BAR:g}x asked: "
                          + "; ".join(glance) + "."))


def build(b: Build) -> None:
    b.extra(extra_parity(b.g, b.paper))
    b.extra(extra_peer_throughput(b.g))
    b.extra(extra_peer_throughput_2d(b.g))


STUDY = Study("parity_pysph", build, runs=tuple(parity_runs()))
