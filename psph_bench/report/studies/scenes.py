"""The 2D scene battery (issue #15): one study per scene, each made from one entry of SCENES.

A scene is data (``report.scene_model.Scene``): its preset, the particle
counts of the default and the full build, the metrics it reads from its
runs' summaries (each with how it is judged), PySPH 1.0b2's anchors (quoted
from issue #15 and docs/scenes.md), the ``make peers`` runs of PySPH shown
beside them (``report.scene_peers``: PySPH's own example of the scene, or
for Gresho and the square, which it does not ship, its schemes on the
suite's start; the suite's runs are judged against those too) and,
optionally, a convergence ladder. :func:`study` turns an entry into a
:class:`~psph_bench.report.study.Study`: every scheme's default and its main
variants (``scene_model.VARIANTS``) at each count, one table of the metrics
beside the anchors with a verdict per metric, one figure (the scene's
drawing in ``scene_figures.SCENE_FIGURES``, the schemes' defaults at the
highest count run) and, for a ladder, its table, fitted slopes and figure.

A new scene joins with one ``Scene`` entry below, one line in
``report.studies.STUDIES`` and its drawing in ``scene_figures.SCENE_FIGURES``.
"""

from __future__ import annotations

import pandas as pd

from psph_bench import config as config_mod
from psph_bench import scene_figures
from psph_bench.report.gathering import Entry, Gathered, summary_relpath
from psph_bench.report.model import Extra, extra_fmt, scheme_label
from psph_bench.report.panels import scene_panel
from psph_bench.report.plan import NO_RESULT, RunSpec
from psph_bench.report.scene_ladder import build_ladder
from psph_bench.report.scene_model import (
    DEFAULTS,
    MPM_A1_GAUSSIAN_ZERO,
    MPM_BOX,
    MPM_BOX_PEC,
    MPM_GAUSSIAN,
    MPM_MM_GAUSSIAN,
    MPM_MM_GAUSSIAN_ZERO,
    MPM_NO_AV,
    VARIANT,
    VERDICT_WORDS,
    Anchor,
    Counterpart,
    Metric,
    PeerRow,
    Scene,
    SceneRun,
    anchors_for,
    exact_of,
    judge,
    lattice_label,
    metrics_of,
    scene_specs,
    value_of,
    verdict_text,
)
from psph_bench.report.scene_peers import peer_results, peer_rows, peer_verdict_lines
from psph_bench.report.study import Build, Study

GRESHO_L1 = "l1_vphi"

SCENES: dict[str, Scene] = {s.name: s for s in (
    Scene(
        "gresho", "Gresho–Chan vortex", "gresho.yaml",
        "A steady vortex in pressure balance, run to t = 1 on a square lattice: the error is "
        "L1 of v_φ against the initial (exact) profile over all particles and inside r < 0.4, "
        "and the largest radial speed (0 exactly).",
        (Metric("l1_vphi", "L1 v_φ"), Metric("l1_vphi_core", "L1 v_φ (r < 0.4)"),
         Metric("max_vr", "max |v_r|")),
        default_n=1024, full_n=(4096,),
        switch_start="min",
        extra_variants=(MPM_MM_GAUSSIAN, MPM_GAUSSIAN, MPM_MM_GAUSSIAN_ZERO,
                        MPM_A1_GAUSSIAN_ZERO),
        anchors=(
            Anchor("PySPH MPM (α ≥ 1)", ("mpm", "mpm_gauss", "mpm_a1_gauss0"),
                   1024, {"l1_vphi": 0.167},
                   peer="gresho/mpm_32"),
            Anchor("PySPH MPM (α ≥ 1)", ("mpm", "mpm_gauss", "mpm_a1_gauss0"),
                   4096, {"l1_vphi": 0.118},
                   peer="gresho/mpm_64"),
            Anchor("PySPH MPM (α ≥ 1)", ("mpm", "mpm_gauss", "mpm_a1_gauss0"),
                   16384, {"l1_vphi": 0.074},
                   peer="gresho/mpm_128"),
            Anchor("PySPH MPM (α ≥ 0.1)",
                   ("mpm_mm", "mpm_cd", "mpm_mm_gauss", "mpm_mm_gauss0"), 4096,
                   {"l1_vphi": 0.049}, peer="gresho/mpm_a0.1_64"),
            Anchor("PySPH GSPH", ("gsph", "gsph_hllc"), 1024, {"l1_vphi": 0.144},
                   peer="gresho/gsph_32"),
            Anchor("PySPH GSPH", ("gsph", "gsph_hllc"), 4096, {"l1_vphi": 0.077},
                   peer="gresho/gsph_64"),
        ),
        # PySPH ships no Gresho example: its KH example's box and schemes, the
        # suite's 64^2 start (peers/pysph_example.py --ic).
        peers=(PeerRow("gresho/mpm_32", "PySPH MPM (α ≥ 1), its KH example's scheme on the "
                                        "suite's 32² start, make peers"),
               PeerRow("gresho/mpm_64", "PySPH MPM (α ≥ 1), the same at 64², make peers"),
               PeerRow("gresho/mpm_128", "PySPH MPM (α ≥ 1), the same at 128², make peers"),
               PeerRow("gresho/mpm_a0.1_64", "PySPH MPM (α ≥ 0.1), the same at 64², "
                                             "make peers"),
               PeerRow("gresho/gsph_32", "PySPH GSPH (its KH example's), the same at 32², "
                                         "make peers"),
               PeerRow("gresho/gsph_64", "PySPH GSPH (its KH example's), the same at 64², "
                                         "make peers")),
        ladder=(1024, 4096, 16384), ladder_metric=GRESHO_L1,
        ladder_anchors={"PySPH MPM (α ≥ 1)": {1024: 0.167, 4096: 0.118, 16384: 0.074},
                        "PySPH MPM (α ≥ 0.1)": {4096: 0.049},
                        "PySPH GSPH": {1024: 0.144, 4096: 0.077}},
    ),
    Scene(
        "square", "Pressure-equilibrium square", "square.yaml",
        "A ρ = 4 square in ρ = 1 at one pressure, at rest, to t = 3: nothing should move. The "
        "errors are the rms speed, L1 of P − 2.5 and the dense particles found a dense spacing "
        "outside the square (and, as the anchors count them, strictly outside it). Issue "
        "#15's quoted square anchors are PySPH's hydrostatic box's (the next scene), so this set-up is judged against PySPH's schemes run on the "
        "suite's own start.",
        (Metric("v_rms", "v_rms"), Metric("l1_p", "L1 (P − 2.5)"),
         Metric("escaped", "escaped (a spacing out)"),
         Metric("escaped_strict", "escaped (outside)")),
        default_n=448, full_n=(7168,),
        switch_start="min",
        counts_note="Equal masses on two lattices: N = (7/4) n_out², so N = 448 is 16² outside "
                    "and 7168 is 64² outside (the anchors').",
        # PySPH's hydrostatic box is another set-up (γ 1.5, P = 1, unequal
        # masses): its schemes start from the suite's square (peers/pysph_example.py
        # --ic), and the suite is judged against them. Issue #15's quoted square
        # anchors are the box's own (the hydrostatic_box scene below).
        peers=(PeerRow("square/mpm_7168", "PySPH MPM (its hydrostatic box's, α = 0) on the "
                                          "suite's start, make peers"),
               PeerRow("square/gsph_7168", "PySPH GSPH (its hydrostatic box's) on the suite's "
                                           "start, make peers")),
        counterparts=(Counterpart("square/mpm_7168", "MPM (α = 0)", ("mpm", "mpm_mm", "mpm_cd"),
                                  7168, ("v_rms", "l1_p", "escaped", "escaped_strict")),
                      Counterpart("square/gsph_7168", "GSPH", ("gsph", "gsph_hllc"), 7168,
                                  ("v_rms", "l1_p", "escaped", "escaped_strict"))),
    ),
    Scene(
        "hydrostatic_box", "PySPH's hydrostatic box (the square as PySPH sets it up)",
        "hydrostatic_box.yaml",
        "The pressure-equilibrium square as PySPH 1.0b2's hydrostatic_box example sets it up, "
        "where issue #15's quoted square anchors reproduce: one 50² lattice over the box, "
        "heavier particles in the square (ρ 4 in 1), P = 1, γ = 1.5, at rest, to t = 3. The "
        "errors are the rms speed, L1 of P − 1 and the dense particles outside the square "
        "(strictly, as the anchors count them, and a dense spacing out). MPM also runs at "
        "PySPH's own settings, with the suite's leapfrog and with PySPH's predictor–corrector "
        "(time.integrator: pec), which damps the oscillation the mass jump starts: PySPH's "
        "own runs at smaller fixed steps show how much of its quietness that is.",
        (Metric("v_rms", "v_rms"), Metric("l1_p", "L1 (P − 1)"),
         Metric("escaped_strict", "escaped (outside)"),
         Metric("escaped", "escaped (a spacing out)")),
        default_n=2500, full_n=(),
        switch_start="min",
        extra_variants=(MPM_BOX, MPM_BOX_PEC),
        counts_note="One lattice over the box: N = 2500 is PySPH's 50² (576 dense).",
        anchors=(
            Anchor("PySPH MPM (its hydrostatic box: α = 0)", ("mpm", "mpm_mm", "mpm_cd",
                                                              "mpm_box", "mpm_box_pec"),
                   2500, {"v_rms": 0.022, "l1_p": 0.037, "escaped_strict": 48}, peer="box/mpm"),
            Anchor("PySPH GSPH (its hydrostatic box)", ("gsph", "gsph_hllc"), 2500,
                   {"v_rms": 0.016, "l1_p": 0.052, "escaped_strict": 0}, peer="box/gsph"),
        ),
        peers=(PeerRow("box/mpm", "PySPH MPM (its hydrostatic box as it ships: α = 0), 50², "
                                  "make peers"),
               PeerRow("box/gsph", "PySPH GSPH (its hydrostatic box as it ships), 50², "
                                   "make peers"),
               PeerRow("box/mpm_dt1e-3", "PySPH MPM (its hydrostatic box, α = 0) at a fixed "
                                         "dt = 1e-3 (a quarter of its adaptive step), make "
                                         "peers"),
               PeerRow("box/mpm_dt2.5e-4", "PySPH MPM (its hydrostatic box, α = 0) at a fixed "
                                           "dt = 2.5e-4 (a sixteenth), make peers")),
    ),
    Scene(
        "kelvin_helmholtz", "Kelvin–Helmholtz (McNally et al. 2012)", "kelvin_helmholtz.yaml",
        "McNally et al.'s smoothed shear layers seeded with one mode, to t = 1.5: the growth "
        "rate is the slope of ln M (their mode amplitude) over the linear phase, against the "
        "linear theory of the set-up (2.83); nearer it is more accurate.",
        (Metric("growth_rate", "growth rate", "closer", "growth_rate_linear"),
         Metric("growth_rate_ratio", "rate / linear theory", "closer", 1.0)),
        default_n=1024, full_n=(10000,),
        switch_start="min",
        extra_variants=(MPM_MM_GAUSSIAN, MPM_GAUSSIAN, MPM_MM_GAUSSIAN_ZERO,
                        MPM_A1_GAUSSIAN_ZERO),
        anchors=(
            Anchor("PySPH MPM (α ≥ 1)", ("mpm", "mpm_gauss", "mpm_a1_gauss0"),
                   10000, {"growth_rate": 0.40},
                   peer="kh/mpm_nx100"),
            Anchor("PySPH MPM (α ≥ 0.1)",
                   ("mpm_mm", "mpm_cd", "mpm_mm_gauss", "mpm_mm_gauss0"), 10000,
                   {"growth_rate": 2.08}, peer="kh/mpm_a0.1_nx100"),
        ),
        peers=(PeerRow("kh/mpm_nx100", "PySPH MPM (α ≥ 1), 100², make peers"),
               PeerRow("kh/mpm_a0.1_nx100", "PySPH MPM (α ≥ 0.1), 100², make peers"),
               PeerRow("kh/gsph_nx100", "PySPH GSPH (as it ships, no anchor), 100², "
                                        "make peers")),
        counterparts=(Counterpart("kh/gsph_nx100", "GSPH", ("gsph", "gsph_hllc"), 10000,
                                  ("growth_rate",)),),
    ),
    Scene(
        "noh", "Noh implosion (2D)", "noh.yaml",
        "Cold gas streaming inwards at unit speed, to t = 0.6, against the closed form (a "
        "shock at r_s = t/3 = 0.2 with ρ = 16 behind it, ρ = 1 + t/r ahead): the mean density "
        "of the plateau (r_s/4 < r < 3r_s/4), the central minimum (wall heating), L1 of ρ ahead "
        "of the shock and the shock radius; nearer the exact values is more accurate.",
        (Metric("plateau_rho", "plateau ρ", "closer", "plateau_rho_exact"),
         Metric("centre_min_rho", "centre min ρ", "closer", "plateau_rho_exact"),
         Metric("l1_rho_preshock", "pre-shock L1 ρ"),
         Metric("shock_radius", "shock radius", "closer", "shock_radius_exact")),
        default_n=4418, full_n=(17671,),
        counts_note="A lattice of [−1.5, 1.5]² cut to the disc r < 1.5: N = 4418 has spacing "
                    "0.04 (50² on [−1, 1]²) and 17671 spacing 0.02 (the anchor's 100² on "
                    "[−1, 1]²).",
        anchors=(
            Anchor("PySPH MPM (α ≥ 1, fixed dt 1e-3)", ("mpm",), 17671,
                   {"plateau_rho": 14.6, "centre_min_rho": 7.7, "l1_rho_preshock": 0.007},
                   "plateau 14.6, centre minimum 7.7, pre-shock L1 0.7 % (its windows unstated)",
                   peer="noh/mpm_dt1e-3"),
        ),
        peers=(PeerRow("noh/mpm_dt1e-3", "PySPH MPM (α ≥ 1, fixed dt 1e-3), make peers"),
               PeerRow("noh/gsph", "PySPH GSPH (as it ships, dt 1e-3), make peers")),
    ),
    Scene(
        "taylor_green", "Taylor–Green vortex (viscous, weakly compressible)", "taylor_green.yaml",
        "A decaying viscous vortex (Re = 100, weakly compressible: P = c0²(ρ − ρ0), c0 = 10 U), "
        "to t = 2, against the exact decay e^{bt}, b = −8π²/Re: the fitted decay rate of the "
        "vortex's amplitude (nearer b is more accurate), L1 of u against the exact field "
        "(relative to its amplitude) and the largest |ρ/ρ0 − 1|. GSPH's HLLC solver is for an "
        "ideal gas (infeasible here); MPM also runs with α = 0, the physical viscosity alone.",
        (Metric("decay_rate", "decay rate", "closer", "decay_rate_exact"),
         Metric("decay_rate_error", "decay-rate error"),
         Metric("l1_u", "L1 u (relative)"),
         Metric("max_density_error", "max |ρ/ρ0 − 1|")),
        default_n=1024, full_n=(2500,), extra_variants=(MPM_NO_AV,),
        switch_start="min",
        anchors=(
            Anchor("PySPH EDAC (another scheme: no suite counterpart)",
                   ("mpm", "mpm_a0", "mpm_mm", "mpm_cd", "gsph", "gsph_hllc", "psph"), 2500,
                   {"decay_rate_error": 0.0175, "l1_u": 0.020},
                   "decay error 1.75 %, L1(u) 2.0 %", peer="tg/edac"),
        ),
        peers=(PeerRow("tg/edac", "PySPH EDAC (its own Taylor–Green example), 50², "
                                  "make peers"),
               PeerRow("tg/wcsph", "PySPH WCSPH (the same example: Tait, α = 0, physical "
                                   "viscosity only), 50², make peers"),
               PeerRow("tg/tvf", "PySPH TVF (the same example's default: transport "
                                 "velocity), 50², make peers")),
        # PySPH's standard weakly compressible SPH: the class of MPM at alpha = 0.
        counterparts=(Counterpart("tg/wcsph", "WCSPH", ("mpm_a0",), 2500,
                                  ("decay_rate_error", "l1_u", "max_density_error")),),
    ),
    Scene(
        "sedov", "Sedov–Taylor blast (2D)", "sedov.yaml",
        "Energy 1 deposited in the centre of a cold gas, to t = 0.1, against the self-similar "
        "solution (r_s = 0.365, post-shock ρ = 4): the radius of the peak of the azimuthally "
        "binned density, the peak over 4 and the binned L1 of ρ inside 1.2 r_s.",
        (Metric("shock_radius", "shock radius", "closer", "shock_radius_exact"),
         Metric("peak_rho_ratio", "peak ρ / 4", "closer", 1.0),
         Metric("l1_rho", "binned L1 ρ")),
        default_n=1024, full_n=(10816,),
        # Does GSPH's peak radius, 3.4 % short of r_s at the anchor's 104²,
        # close with resolution? The ladder answers it (L1 of rho, and each
        # default's radius error against issue #15's 3 %).
        ladder=(1024, 4096, 10816, 16384, 25600), ladder_metric="l1_rho",
        ladder_bars={"shock_radius": 0.03},
        anchors=(
            Anchor("PySPH MPM (α ≥ 1; its ndspmhd start)", ("mpm",), 10816,
                   {"shock_radius": 0.355, "peak_rho_ratio": 2.85 / 4.0, "l1_rho": 0.26},
                   "peak 2.85 at r = 0.355, L1 0.26", peer="sedov/mpm",
                   peer_setting="the example ships, with α ≥ 10 and α_u ≥ 1 (not the "
                                "quoted α ≥ 1)"),
        ),
        peers=(PeerRow("sedov/mpm", "PySPH MPM (as it ships: α ≥ 10, α_u ≥ 1; ndspmhd's "
                                    "start), make peers"),),
    ),
)}


def _preset_n(sc: Scene) -> int:
    return int(config_mod.load(config_mod.CONFIG_DIR / sc.config)["particles"]["n"])


#: The wall-clock guard (run.max_wall_s) of the full build's scene runs: the
#: default 900 s would stop GSPH at 128² (about 45 min alone on a quiet core)
#: as a timeout; four hours leaves a loaded machine room, and a run that still
#: exceeds it is reported as a timeout.
FULL_WALL_S = 14400


def scene_runs(sc: Scene) -> list[RunSpec]:
    """Every variant at the default count, then at the full build's counts (ladder included).

    The run at the preset's own count carries no ``particles.n`` override, so
    its command is the plain ``psph run configs/<scene>.yaml``; the full
    build's carry the wall-clock guard FULL_WALL_S.
    """
    preset = _preset_n(sc)
    counts = [sc.default_n] + sorted(n for n in set((*sc.full_n, *sc.ladder))
                                     if n != sc.default_n)
    out = []
    for n in counts:
        sets = () if n == preset else (f"particles.n={n}",)
        if n != sc.default_n:
            sets += (f"run.max_wall_s={FULL_WALL_S}",)
        for v in sc.variants:
            # Only a start other than the config's default (max) is spelt out:
            # naming the default would re-key runs that already use it. A
            # variant that names its own start keeps it.
            start = (f"mpm.switch_start={sc.switch_start}",) if (
                sc.switch_start != "max" and any(o.startswith("mpm.switch=") for o in v.overrides)
                and not any(o.startswith("mpm.switch_start=") for o in v.overrides)
            ) else ()
            out.append(RunSpec(f"scene_{sc.name}_{v.key}_{n}", sc.config, v.scheme,
                               sets + v.overrides + start, label=v.label,
                               side=SceneRun(sc.name, v.key, n),
                               full_only=n != sc.default_n))
    return out


def scene_rows(sc: Scene, g: Gathered) -> tuple[list[dict], list[str]]:
    """The table's records (one per planned run, anchors beside), the verdict
    lines and the tally of the verdicts in them ({"met": n, "tied": n,
    "missed": n}, counted from ``judge`` as each is given)."""
    recs, lines = [], []
    tally = dict.fromkeys(VERDICT_WORDS, 0)
    for spec in scene_specs(sc, g):
        side = spec.side
        e = g.entries[spec.id]
        s = e.summary
        if s is None and spec.full_only and not g.full:
            continue  # the full build's run, not made: the notes name its counts
        m = metrics_of(e)
        n_used = (s or {}).get("n_particles") or side.n
        status = (s or {}).get("status") or ("not run (full build)" if spec.full_only
                                             and not g.full else "missing")
        rec = {"setting": spec.label, "N": n_used, "status": status}
        for mt in sc.metrics:
            rec[mt.label] = value_of(m.get(mt.key)) if s and s["status"] not in NO_RESULT else None
        rec["wall s"] = (s or {}).get("wall_s")
        # Matched by the count asked for (the plan's particles.n, which the scene
        # sets to the anchor's): a lattice cut to a disc (Noh) uses a few more.
        here = anchors_for(sc, side.variant, side.n)
        quoted, said, words = [], [], []
        for a in here:
            quoted.append(f"{a.setting}: " + (a.quoted or ", ".join(
                f"{mt.label} {extra_fmt(a.values[mt.key])}" for mt in sc.metrics
                if mt.key in a.values)))
            for mt in sc.metrics:
                if mt.key in a.values and s is not None:
                    said.append(verdict_text(mt, rec[mt.label], a.values[mt.key],
                                             exact_of(mt, m), a.setting))
                    words.append(judge(mt, rec[mt.label], a.values[mt.key], exact_of(mt, m)))
        if not here:
            elsewhere = sorted({lattice_label(a.n) for a in sc.anchors if side.variant in a.variants})
            why = (f"anchor at {', '.join(elsewhere)} only" if elsewhere else
                   "no PySPH anchor for this setting")
            rec["PySPH anchor (quoted)"] = None
            rec["verdict"] = f"not compared ({why})"
        else:
            rec["PySPH anchor (quoted)"] = "; ".join(quoted)
            rec["verdict"] = "; ".join(said) if said else "not run"
        if s is not None and s["status"] in NO_RESULT:
            rec["verdict"] = f"{s['status']}: {s.get('status_reason', '')}"
        rec["summary"] = summary_relpath(s) if s else None
        recs.append(rec)
        if here and said and s is not None:
            lines.append(f"{spec.label} at {lattice_label(n_used)}: " + "; ".join(said) + ".")
            for w in words:
                if w in tally:  # "no value" is not counted
                    tally[w] += 1
    return recs, lines, tally


def psph_line(sc: Scene, g: Gathered) -> str:
    """P-SPH's classification in this scene, from its runs (PySPH has no P-SPH anchor)."""
    parts = []
    for spec in scene_specs(sc, g):
        side = spec.side
        if side.variant == "psph":
            s = g.entries[spec.id].summary
            if s is None:
                continue
            why = s.get("status_reason") or ""
            ngb = s.get("neighbours_target")
            parts.append(f"{lattice_label(s.get('n_particles') or side.n)}, N_ngb "
                         f"{extra_fmt(ngb)}: **{s['status']}**" + (f" ({why})" if why else ""))
    if not parts:
        return "P-SPH: not run in this build."
    return "P-SPH (no PySPH anchor exists for it): " + "; ".join(parts) + "."


def _figure_source(sc: Scene, g: Gathered, variant: str) -> tuple[RunSpec, Entry] | None:
    """The run of ``variant`` drawn in the figure: the highest count with a summary."""
    best = None
    for spec in scene_specs(sc, g):
        side = spec.side
        if (side.variant == variant
                and g.entries[spec.id].summary is not None
                and (best is None or side.n > best[0].side.n)):
            best = (spec, g.entries[spec.id])
    return best


def scene_figure(sc: Scene, g: Gathered):
    """The scene's figure: each scheme's default, at the highest count that ran,
    and the scene's own extra variants (drawn dotted, under their labels)."""
    panels, cfg = [], None
    drawn = tuple(v.key for v in sc.drawn_extras)
    for key in (*DEFAULTS, *drawn):
        got = _figure_source(sc, g, key)
        if got is None:
            continue
        spec, e = got
        cfg = cfg or e.cfg
        title = (VARIANT[key].short or VARIANT[key].label) if key in drawn else scheme_label(
            spec.scheme)
        panel = scene_panel(e.summary, e.run_dir, e.cfg, title,
                            lattice_label(e.summary.get("n_particles") or spec.side.n),
                            snapshots=not e.committed)
        if key in drawn:
            panel["linestyle"] = ":"
        panels.append(panel)
    if not panels:
        return None
    case = cfg["case"]
    return scene_figures.SCENE_FIGURES[case](panels, scene_figures.scene_info(cfg), sc.title)


def build_scene(sc: Scene, b: Build) -> None:
    g = b.g
    if next(scene_specs(sc, g), None) is None:
        return
    recs, lines, tally = scene_rows(sc, g)
    if not recs:
        return
    done = peer_results(g.root)
    p_recs, p_lines = peer_rows(sc, done, g.root)
    recs += p_recs
    fig_name = f"scene_{sc.name}.png"
    fig = scene_figure(sc, g)
    if fig is not None:
        also = "".join(f"; also {v.label} (dotted where runs are drawn as lines)"
                       for v in sc.drawn_extras)
        b.figure(fig_name, fig, f"{sc.title}: each scheme's default at the highest particle "
                 f"count this build ran{also} (particles as points; exact answer as the "
                 "black line).")
    full_counts = ", ".join(_count_text(sc, g, n) for n in sorted(set((*sc.full_n, *sc.ladder)))
                            if n != sc.default_n)
    met, tied, missed = tally["met"], tally["tied"], tally["missed"]
    verdict = (f"Against PySPH's quoted anchors: {met} metric(s) as accurate or more, "
               + (f"{tied} the same at the anchor's quoted precision, " if tied else "")
               + f"{missed} less accurate, judged only where the run's resolution is the "
               "anchor's (its particle count, or for Noh's disc its spacing)."
               if met + tied + missed else
               "No PySPH value is quoted for this set-up." if not sc.anchors else
               "No run of this build is at an anchor's particle count: no verdict against "
               f"PySPH (the full build runs {full_counts}).")
    m_lines, m_tally = peer_verdict_lines(sc, g, done)
    if sum(m_tally.values()):
        verdict += (f" Against PySPH run here (`make peers`): {m_tally['met']} as accurate "
                    "or more, " + (f"{m_tally['tied']} the same, " if m_tally["tied"] else "")
                    + f"{m_tally['missed']} less accurate.")
    notes = [f"**Verdict.** {verdict}",
             *lines,
             *p_lines,
             *m_lines,
             psph_line(sc, g),
             f"Default build: {_count_text(sc, g, sc.default_n)}; "
             + (f"the full build (`make report-full`) adds {full_counts}. " if full_counts else
                "the full build runs the same count. ")
             + "The PySPH anchors are quoted from "
             "issue #15 (PySPH 1.0b2 runs made outside this project, one thread), not suite "
             "runs; a verdict is given only at the anchor's particle count. Rows marked "
             "'make peers' are PySPH 1.0b2 run in this results tree (results/peers/pysph/: its "
             "own example of the scene, or for Gresho and the square, which it does not ship, "
             "the schemes of its KH or hydrostatic-box example on the suite's start) and "
             "scored by `psph score` with the "
             "case's analysis; "
             "their `wall s` is PySPH's own solver time. `wall s` is the "
             "solver loop of the run (compile excluded)." + (f" {sc.counts_note}"
                                                             if sc.counts_note else ""),
             "Settings: MPM's switches vary α between mpm.alpha_min and mpm.alpha "
             f"({_alpha_range()}), starting at "
             + ("α_min (a smooth start; PySPH's runs start theirs at 0)"
                if sc.switch_start == "min" else "α_max (a shock at t = 0)")
             + "; GSPH's solvers are gsph.riemann = exact | hllc; P-SPH at its "
             "preset neighbour count (the preset's `neighbours`)."]
    b.extra(Extra(f"scene_{sc.name}", f"Scene: {sc.title}", pd.DataFrame.from_records(recs),
                  notes, figure=fig_name if fig is not None else None, intro=sc.measured,
                  verdict=f"{verdict} {psph_line(sc, g)}"))
    if sc.ladder:
        build_ladder(sc, b, done)


def _count_text(sc: Scene, g: Gathered, n: int) -> str:
    """A count asked, and the count its runs used where that differs (the
    table's N: a lattice cut to Noh's disc holds a few more than asked)."""
    used = {s["n_particles"] for spec in scene_specs(sc, g) if spec.side.n == n
            for s in [g.entries[spec.id].summary] if s and s.get("n_particles")}
    if len(used) == 1 and used != {n}:
        return f"{lattice_label(n)} asked ({used.pop()} used)"
    return lattice_label(n)


def _alpha_range() -> str:
    d = config_mod.defaults()["mpm"]
    return f"{d['alpha_min']:g}–{d['alpha']:g}; the default fixes α = {d['alpha']:g}"


def study(name: str) -> Study:
    """The study of ``SCENES[name]``: its runs and how it renders."""
    sc = SCENES[name]
    return Study(f"scene_{name}", lambda b: build_scene(sc, b), runs=tuple(scene_runs(sc)))
