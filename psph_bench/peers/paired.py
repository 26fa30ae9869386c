"""Paired timings: the suite and PySPH on one set-up, one after the other.

``make peers`` measures the suite's speed against PySPH's as pairs on the
same machine, so the ratio does not depend on that machine: Sod (1D, MPM,
``run_throughput``, ``<results>/peers/throughput/``) and PySPH's
Kelvin--Helmholtz example at 200^2 (MPM and GSPH, ``run_throughput_2d``,
``<results>/peers/throughput_2d/<scheme>/``). Each quotes the median of
its per-pair ratios and is cached by its spec (the source hash included),
so a second ``make peers`` reuses it. ``throughput`` and ``throughput_2d``
read them back for the report.
"""

from __future__ import annotations

import json
import shutil
import statistics
import subprocess
from pathlib import Path

from psph_bench import config as config_mod
from psph_bench import io, neighbours
from psph_bench.config import CONFIG_DIR
from psph_bench.kernels import V_D
from psph_bench.peers.codes import (
    PEERS_DIR,
    Env,
    PeerRun,
    peers_dir,
    pysph_final_output,
    pysph_shipped_command,
    pysph_steps_and_n,
    pysph_wall,
)
from psph_bench.peers.readers import read
from psph_bench.runner import run_one as suite_run

#: The suite's MPM on PySPH's Sod as PySPH runs it: gamma 1.4, 640 + 80
#: particles, PySPH's Gaussian kernel at h = 1.2 dx (N_ngb 7.2), its fixed dt.
SUITE_SET = ("gamma=1.4", "kernel=gaussian", "neighbours.mpm=7.2", "time.dt=1e-4")
#: Pairs per timing. Each pair's ratio scatters by about +-30 % with this
#: shared machine's load; the report judges the 5x bar on the order-statistic
#: interval of the median, and 11 pairs give it 93 % coverage between the
#: 3rd and 9th ratios (3 pairs only reach 75 %, over their whole range).
PAIRS = 11


def throughput(root: str | Path | None = None) -> dict | None:
    """The paired measurement (``<root>/peers/throughput/throughput.json``), or None.

    Keys: ``pairs`` (list of {"suite_updates_per_s", "pysph_updates_per_s",
    "ratio"}), ``median_ratio`` (suite / PySPH), ``suite_set`` (the suite's
    overrides of configs/sod.yaml), ``pysph_command``, ``version``, ``n_particles``,
    ``steps`` {"suite", "pysph"}, ``threads`` (the suite's numba threads).
    """
    base = peers_dir(root) / "throughput"
    if not (base / "DONE").exists():
        return None
    return json.loads((base / "throughput.json").read_text())


def _cached_or_fresh(base: Path, spec: dict) -> dict | None:
    """A paired measurement's throughput.json if its DONE holds ``spec``;
    else None, with ``base`` emptied for a fresh measurement."""
    if (base / "DONE").exists():
        try:
            if json.loads((base / "DONE").read_text()).get("spec") == spec:
                return json.loads((base / "throughput.json").read_text())
        except (OSError, ValueError):
            pass
    if base.exists():
        shutil.rmtree(base)
    base.mkdir(parents=True)
    return None


def run_throughput(env: Env, root: Path, pairs: int = PAIRS, log=print) -> dict:

    base = root / PEERS_DIR / "throughput"
    spec = {"suite_set": list(SUITE_SET), "pairs": pairs, "pysph_version": env.version,
            "source": io.source_hash()}
    cached = _cached_or_fresh(base, spec)
    if cached is not None:
        return cached
    cfg = config_mod.load(CONFIG_DIR / "sod.yaml", list(SUITE_SET))
    run = PeerRun("sod", "mpm", "throughput", 1e-4)
    rows = []
    suite_steps = pysph_steps = n = None
    suite_run(cfg, "mpm", base / "suite", force=True)  # compiles (not counted)
    for k in range(pairs):
        s = suite_run(cfg, "mpm", base / "suite", force=True)
        out_dir = base / f"pysph_{k}"
        wall, steps, n, _ = pysph_timed(run, env, out_dir)
        p_ups = steps * n / wall
        suite_steps, pysph_steps = s["steps"], steps
        rows.append({"suite_updates_per_s": s["particle_updates_per_s"],
                     "pysph_updates_per_s": p_ups,
                     "ratio": s["particle_updates_per_s"] / p_ups,
                     "suite_wall_s": s["wall_s"], "pysph_wall_s": wall})
        log(f"[peers] throughput pair {k + 1}/{pairs}: suite {s['particle_updates_per_s']:.3g}"
            f" /s, PySPH {p_ups:.3g} /s, ratio {rows[-1]['ratio']:.3g}")
        shutil.rmtree(out_dir)
    out = {"pairs": rows, "median_ratio": statistics.median(r["ratio"] for r in rows),
           "suite_set": list(SUITE_SET), "suite_config": "configs/sod.yaml",
           "pysph_command": " ".join(["python", *pysph_shipped_command(run, env, Path("OUT"))[1:]]),
           "version": env.version, "n_particles": n,
           "steps": {"suite": suite_steps, "pysph": pysph_steps},
           "threads": s.get("threads")}
    io.atomic_write_text(base / "throughput.json", json.dumps(out, indent=1))
    io.atomic_write_text(base / "DONE", json.dumps({"spec": spec}) + "\n")
    return out


# ---------------------------------------------------------------------------
# Throughput in 2D: PySPH's Kelvin-Helmholtz example beside the suite's
# ---------------------------------------------------------------------------

#: PySPH's 2D figures of issue #15 ("MPM 9-12 us per particle-step at ~41
#: neighbours, GSPH 37-49 us at ~64") are its Kelvin-Helmholtz example: 200^2
#: particles, its Gaussian kernel (support 3h) at h = 1.2 dx (GasDScheme) and
#: 1.5 dx (GSPHScheme), so 40.7 and 63.6 neighbours. Each pair runs that
#: example for KH_TF[scheme] of simulated time and the suite's
#: Kelvin-Helmholtz preset for the same time, at the same particle count and
#: the neighbour count PySPH's own output shows, serially, one after the other.
#: The time is long enough for the suite's run to last several seconds, so
#: that its start (the first list builds: buffers allocated and first touched)
#: is a small share: at 0.01 its MPM run took 16 steps in about 1.4 s, and six
#: runs alternated with six at 0.04 (61 steps, about 5 s; 2026-12-25) took
#: 2.13-3.59 us per particle-step (median 2.31) against 1.94-2.33 (2.19).
#: GSPH's 0.01 is 13 steps, about 6 s.
KH_TF = {"mpm": 0.04, "gsph": 0.01}
KH_N = 40000
KH_SCHEMES = ("mpm", "gsph")
#: The suite's settings in each pair, by name: its default; PySPH's Gaussian
#: kernel (the same kernel, so the same arithmetic per pair, as the Sod pairs
#: use); for GSPH also PySPH's force support (eq. 11's sqrt(2) H kernel
#: doubles the pairs of the suite's default, docs/schemes.md; PySPH omits it).
KH_VARIANTS = {
    "mpm": {"default": (), "gaussian": ("kernel=gaussian",)},
    "gsph": {"default": (), "gaussian": ("kernel=gaussian",),
             "pysph_support": ("gsph.sqrt2_kernel=false",)},
}


def pysph_neighbours(final: Path) -> dict:
    """PySPH's neighbour count in one of its outputs, two ways.

    ``volume``: the mean of n V_d (gamma_K h)^d, n = rho/m the number density,
    which is what the suite's ``neighbours.<scheme>`` sets; ``within``: the
    mean number of other particles inside each particle's support gamma_K h
    (the suite's ``neighbours_mean``), counted on the periodic unit box of the
    example.
    """
    import numpy as np

    snap = read(final)
    H = snap.H
    rho = snap.rho if snap.rho is not None else np.full(snap.n, np.nan)
    volume = float(np.mean(V_D[snap.dim] * H ** snap.dim * rho / snap.m))
    lo, hi = (snap.box if snap.box is not None
              else (np.zeros(snap.dim), np.ones(snap.dim)))
    nl = neighbours.build(snap.pos, H, 1.0, lo, hi, (True,) * snap.dim)
    within, _ = neighbours.count_inside(nl, H, snap.n)
    return {"volume": volume, "within": within, "kernel_gamma": snap.kernel_gamma}


def throughput_2d(root: str | Path | None = None) -> dict:
    """The 2D paired measurements, by scheme (``<root>/peers/throughput_2d/<scheme>/``).

    Each value: ``pairs`` (list of {"pysph_updates_per_s", "suite": {variant:
    updates/s}, "ratio": {variant: suite / PySPH}}), ``median_ratio``
    {variant: median}, ``neighbours`` {"pysph": pysph_neighbours(...),
    "suite": {variant: the suite run's measured neighbours_mean}},
    ``list_entries_per_particle`` {variant: the suite run's list entries (pairs in
    its loops, with the Verlet skin's) per particle},
    ``suite_set`` {variant: overrides of configs/kelvin_helmholtz.yaml},
    ``pysph_command``, ``version``, ``n_particles`` {"suite", "pysph"},
    ``steps`` {"suite": {variant: steps}, "pysph"}, ``us_per_particle_step``
    {"pysph", "suite": {variant: ...}} (medians over the pairs). Variants are
    ``KH_VARIANTS[scheme]``; schemes not measured are absent.
    """
    base = peers_dir(root) / "throughput_2d"
    out = {}
    for scheme in KH_SCHEMES:
        if (base / scheme / "DONE").exists():
            out[scheme] = json.loads((base / scheme / "throughput.json").read_text())
    return out


def pysph_timed(run: PeerRun, env: Env, out_dir: Path) -> tuple[float, int, int, Path]:
    """One PySPH run: (its solver seconds, steps, particles, final output)."""
    proc = subprocess.run(pysph_shipped_command(run, env, out_dir), cwd=out_dir.parent, capture_output=True,
                          text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"PySPH failed in a throughput run: {proc.stderr[-300:]}")
    final = pysph_final_output(out_dir)
    steps, n = pysph_steps_and_n(final)
    return pysph_wall(out_dir), steps, n, final


def run_throughput_2d(env: Env, root: Path, scheme: str, pairs: int = PAIRS,
                      log=print) -> dict:
    """Pair PySPH's Kelvin-Helmholtz example with the suite's at PySPH's own
    neighbour count; cached by its spec, as the Sod pairs are."""
    base = root / PEERS_DIR / "throughput_2d" / scheme
    run = PeerRun("kh", scheme, f"throughput_{scheme}", None, ("--tf", str(KH_TF[scheme])))
    variants = KH_VARIANTS[scheme]
    spec = {"scheme": scheme, "tf": KH_TF[scheme], "n": KH_N,
            "variants": {k: list(v) for k, v in variants.items()},
            "pairs": pairs, "pysph_version": env.version, "source": io.source_hash()}
    cached = _cached_or_fresh(base, spec)
    if cached is not None:
        return cached
    # A first PySPH run builds its generated code (not timed) and shows the
    # neighbour count the suite is then set to.
    _, _, n_pysph, final = pysph_timed(run, env, base / "pysph_probe")
    ngb = pysph_neighbours(final)
    shutil.rmtree(base / "pysph_probe")
    sets = {k: (f"particles.n={KH_N}", f"neighbours.{scheme}={ngb['volume']:.4g}",
                f"t_end={KH_TF[scheme]}", "run.threads=1", "output.snapshots=2", *v)
            for k, v in variants.items()}
    cfgs = {k: config_mod.load(CONFIG_DIR / "kelvin_helmholtz.yaml", list(v))
            for k, v in sets.items()}
    for k in variants:  # compiles (not counted)
        suite_run(cfgs[k], scheme, base / "suite", force=True)
    rows, last = [], {}
    for p in range(pairs):
        wall, steps, n, _ = pysph_timed(run, env, base / f"pysph_{p}")
        shutil.rmtree(base / f"pysph_{p}")
        p_ups = steps * n / wall
        row = {"pysph_updates_per_s": p_ups, "pysph_wall_s": wall, "pysph_steps": steps,
               "suite": {}, "ratio": {}}
        for k in variants:
            srun = suite_run(cfgs[k], scheme, base / "suite", force=True)
            last[k] = srun
            row["suite"][k] = srun["particle_updates_per_s"]
            row["ratio"][k] = srun["particle_updates_per_s"] / p_ups
        rows.append(row)
        log(f"[peers] throughput 2D {scheme} pair {p + 1}/{pairs}: PySPH {p_ups:.3g} /s, "
            + ", ".join(f"suite ({k}) {row['suite'][k]:.3g} /s = {row['ratio'][k]:.3g}x"
                        for k in variants))
    med = statistics.median
    first = next(iter(variants))
    out = {"scheme": scheme, "pairs": rows,
           "median_ratio": {k: med(r["ratio"][k] for r in rows) for k in variants},
           "us_per_particle_step": {
               "pysph": med(1e6 / r["pysph_updates_per_s"] for r in rows),
               "suite": {k: med(1e6 / r["suite"][k] for r in rows) for k in variants}},
           "neighbours": {"pysph": ngb,
                          "suite": {k: last[k]["neighbours_mean"] for k in variants}},
           "list_entries_per_particle": {k: last[k]["pairs_per_step"] / last[k]["n_particles"]
                           for k in variants},
           "suite_config": "configs/kelvin_helmholtz.yaml",
           "suite_set": {k: list(v) for k, v in sets.items()},
           "pysph_command": " ".join(["python", *pysph_shipped_command(run, env, Path("OUT"))[1:]]),
           "version": env.version,
           "n_particles": {"suite": last[first]["n_particles"], "pysph": n_pysph},
           "steps": {"suite": {k: last[k]["steps"] for k in variants},
                     "pysph": rows[-1]["pysph_steps"]},
           "threads": last[first].get("threads")}
    shutil.rmtree(base / "suite", ignore_errors=True)
    io.atomic_write_text(base / "throughput.json", json.dumps(out, indent=1))
    io.atomic_write_text(base / "DONE", json.dumps({"spec": spec}) + "\n")
    return out


#: Configurations of a single-threaded code run at once (the 2-core machine's cores).
