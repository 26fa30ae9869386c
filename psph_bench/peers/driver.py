"""``make peers``: other SPH codes' own set-ups, run, timed and scored.

    python -m psph_bench.peers [--results DIR] [--python PY] [--jaxsph-python PY]
                               [--code NAME ...] [--only NAME ...] [--jobs N]
                               [--no-throughput]

The codes (``CODES``): PySPH 1.0b2's gas-dynamics examples (Sod, the blast
wave, and the scene battery's 2D Noh implosion, Sedov blast,
Kelvin--Helmholtz instability and Taylor--Green vortex; the Gresho vortex
and the pressure-equilibrium square, which PySPH does not ship, as the
schemes of its KH and hydrostatic-box examples from the suite's own start,
``ic.npz``, and the hydrostatic box as it ships, where issue #15's quoted
square anchors come from) and JAX-SPH 0.1.0's weakly compressible SPH on the suite's
Taylor--Green vortex (``psph_bench/peers/jaxsph_tgv.py``). A code whose
interpreter is missing is skipped with a message; the others still run.
``make peers`` runs PySPH's (``--code pysph``), ``make peers-jaxsph``
JAX-SPH's (its two runs take about as long as all of PySPH's, install
included). A code that runs single-threaded (PySPH) runs ``--jobs`` of its
configurations at once (default 2, one per core of the machine it was
built for); JAX-SPH's runs, which thread themselves, run one at a time.

Each configuration runs in a directory of its own,

    <results>/peers/<code>/<case>/<setting>/
      ic.npz          the suite's start, for a run that begins from one (git-ignored)
      out/            PySPH's output (git-ignored)
      log.txt         PySPH's stdout and stderr
      score.json      the run (version, command, steps, wall time, updates/s)
                      and its ``psph score`` of the final output
      DONE            written last, holding the run's spec

and a directory whose DONE holds the same spec is not run again, so a
second ``make peers`` does nothing. A run from the suite's start has the
start's digest in its spec (``start_sha256``, of the values, not of the npz
file), so a change to the lattice or the case reruns it. ``--python`` is the interpreter that has
PySPH (``make peers`` installs it into ``.venv-peers``), ``--jaxsph-python``
the one with JAX-SPH (``.venv-peers-jaxsph``). The throughput pairs
(``<results>/peers/throughput/``) alternate a suite run and a PySPH run of
the same Sod set-up and quote the median of the per-pair ratios; the 2D
pairs (``<results>/peers/throughput_2d/<scheme>/``) do the same with
PySPH's Kelvin--Helmholtz example (MPM and GSPH, 200^2 particles) and the
suite's Kelvin--Helmholtz preset at the neighbour count PySPH's output shows.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import shutil
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict
from pathlib import Path

import numpy as np

from psph_bench import config as config_mod
from psph_bench import io
from psph_bench.cases import CASES
from psph_bench.config import CONFIG_DIR, REPO_ROOT
from psph_bench.peers.codes import (
    CODES,
    PEERS_DIR,
    SCENE_KERNEL_FACTORS,
    Env,
    PeerRun,
    command,
    kernel_factor_setting,
    peers_dir,
)
from psph_bench.peers.paired import (
    KH_SCHEMES,
    PAIRS,
    run_throughput,
    run_throughput_2d,
    throughput,
    throughput_2d,
)
from psph_bench.peers.score import score_files
from psph_bench.runner import default_results_root

#: The cases the peer runs are scored against (PySPH's set-ups: gamma 1.4;
#: JAX-SPH's Taylor--Green set-up is the suite's preset).
CASE_FILES = {"sod": CONFIG_DIR / "peers" / "pysph_sod.yaml",
              "blast": CONFIG_DIR / "peers" / "pysph_blast.yaml",
              "noh": CONFIG_DIR / "noh.yaml",
              "sedov": CONFIG_DIR / "sedov.yaml",
              "kh": CONFIG_DIR / "kelvin_helmholtz.yaml",
              "gresho": CONFIG_DIR / "gresho.yaml",
              "square": CONFIG_DIR / "square.yaml",
              "box": CONFIG_DIR / "hydrostatic_box.yaml",
              "tg": CONFIG_DIR / "taylor_green.yaml"}
#: The metric a run's log line quotes, by case.
HEADLINE = {"sod": "l1_rho", "blast": "l1_rho", "noh": "plateau_rho",
            "sedov": "shock_radius_front", "kh": "growth_rate", "gresho": "l1_vphi",
            "square": "v_rms", "box": "v_rms", "tg": "l1_u"}
#: The cases scored from a run's whole series of outputs (the growth rate is
#: a fit over time), not from its final output.
SERIES = {"kh"}
#: The runs of ``make peers``: PySPH's MPM and GSPH as they ship (Sod's fixed
#: dt = 1e-4), MPM at the parity table's refined steps, and the blast wave's
#: GSPH as the example ships it; JAX-SPH's standard and transport-velocity
#: SPH on the Taylor--Green vortex at 50^2 (its README's 2D TGV runs).
RUNS = (
    PeerRun("sod", "mpm", "mpm", 1e-4, label="MPM as it ships (dt = 1e-4)"),
    PeerRun("sod", "mpm", "mpm_dt2.5e-5", 2.5e-5, ("--timestep", "2.5e-5"),
            label="MPM at dt = 2.5e-5"),
    PeerRun("sod", "mpm", "mpm_dt1e-5", 1e-5, ("--timestep", "1e-5"), label="MPM at dt = 1e-5"),
    PeerRun("sod", "gsph", "gsph", 1e-4, label="GSPH as it ships (dt = 1e-4)"),
    # PySPH 1.0b2's blastwave example offers adke, gsph, psph, tsph and
    # magma2: no MPM (its GasDScheme is commented out there).
    PeerRun("blast", "gsph", "gsph", 1e-6, label="GSPH as it ships (dt = 1e-6)"),
    # The 2D scenes PySPH ships (issue #15's anchors; it has no Gresho vortex
    # and its hydrostatic box is another set-up than the suite's square). Noh's
    # MPM asks for an adaptive step, which at its P = 1e-12 start takes
    # t = 0.6 in one step (its signal speed omits the approach speed), so it
    # runs at the dt = 1e-3 the example fixes for its other schemes.
    PeerRun("noh", "mpm", "mpm_dt1e-3", 1e-3, ("--no-adaptive-timestep", "--timestep", "1e-3"),
            label="MPM (alpha1 = 1, alpha2 = 0.1), fixed dt = 1e-3"),
    PeerRun("noh", "gsph", "gsph", 1e-3, label="GSPH as it ships (dt = 1e-3)"),
    PeerRun("sedov", "mpm", "mpm", 1e-4,
            label="MPM as it ships (alpha1 = 10, alpha2 = 1, dt = 1e-4, ndspmhd's start)"),
    # Kelvin-Helmholtz at issue #15's 100^2 (PySPH's example fixes 200^2:
    # peers/pysph_example.py is the example at --nx), MPM with its switches'
    # floors as it ships (alpha1 = 1) and at alpha1 = 0.1, to the suite's
    # t_end = 1.5, an output every 10 steps for the mode's series.
    PeerRun("kh", "mpm", "mpm_nx100", None, ("--nx", "100", "--tf", "1.5", "--pfreq", "10"),
            label="MPM as it ships (alpha1 >= 1, alpha2 >= 0.1), 100^2"),
    PeerRun("kh", "gsph", "gsph_nx100", 1e-3, ("--nx", "100", "--tf", "1.5", "--pfreq", "10"),
            label="GSPH as it ships (dt = 1e-3), 100^2"),
    PeerRun("kh", "mpm", "mpm_a0.1_nx100", None,
            ("--nx", "100", "--tf", "1.5", "--pfreq", "10", "--alpha1", "0.1"),
            label="MPM at alpha1 >= 0.1, 100^2"),
    # ... and at kernel factors around the example's 1.2 (the scenes' h
    # study: how much the growth rate moves with h alone).
    *(PeerRun("kh", "mpm", kernel_factor_setting("mpm_a0.1_nx100", k), None,
              ("--nx", "100", "--tf", "1.5", "--pfreq", "10", "--alpha1", "0.1"),
              label=f"MPM at alpha1 >= 0.1, 100^2, kernel_factor {k}", kernel_factor=k)
      for k in SCENE_KERNEL_FACTORS),
    # Gresho: PySPH ships no example, so its KH example's periodic box and
    # schemes (their constants as they ship) start from the suite's own
    # lattice (ic.npz) at the anchors' counts (the ladder's 32^2, 64^2,
    # 128^2), to t = 1; MPM's switch floors alpha1 = 1 and 0.1.
    PeerRun("gresho", "mpm", "mpm_32", None, ("--ic", "ic.npz", "--tf", "1"),
            label="MPM (alpha1 >= 1, alpha2 >= 0.1), 32^2", start=("particles.n=1024",)),
    PeerRun("gresho", "mpm", "mpm_64", None, ("--ic", "ic.npz", "--tf", "1"),
            label="MPM (alpha1 >= 1, alpha2 >= 0.1), 64^2", start=("particles.n=4096",)),
    PeerRun("gresho", "mpm", "mpm_128", None, ("--ic", "ic.npz", "--tf", "1"),
            label="MPM (alpha1 >= 1, alpha2 >= 0.1), 128^2", start=("particles.n=16384",)),
    PeerRun("gresho", "gsph", "gsph_32", 1e-3, ("--ic", "ic.npz", "--tf", "1"),
            label="GSPH (the KH example's, dt = 1e-3), 32^2", start=("particles.n=1024",)),
    PeerRun("gresho", "mpm", "mpm_a0.1_64", None, ("--ic", "ic.npz", "--tf", "1",
                                                   "--alpha1", "0.1"),
            label="MPM at alpha1 >= 0.1, 64^2", start=("particles.n=4096",)),
    PeerRun("gresho", "gsph", "gsph_64", 1e-3, ("--ic", "ic.npz", "--tf", "1"),
            label="GSPH (the KH example's, dt = 1e-3), 64^2", start=("particles.n=4096",)),
    # ... and MPM at alpha1 >= 0.1, 64^2, at kernel factors around the
    # example's 1.2 (neighbour counts pi (3K)^2 = 39.4 to 42.1): how much L1
    # moves with h alone, beside the suite's runs at the same counts.
    *(PeerRun("gresho", "mpm", kernel_factor_setting("mpm_a0.1_64", k), None,
              ("--ic", "ic.npz", "--tf", "1", "--alpha1", "0.1"),
              label=f"MPM at alpha1 >= 0.1, 64^2, kernel_factor {k}",
              start=("particles.n=4096",), kernel_factor=k)
      for k in SCENE_KERNEL_FACTORS),
    # The pressure-equilibrium square: PySPH's hydrostatic box is another
    # set-up (gamma 1.5, P = 1, unequal masses), so its schemes (MPM without
    # viscosity, GSPH) start from the suite's own 7168-particle square, to t = 3.
    PeerRun("square", "mpm", "mpm_7168", None, ("--ic", "ic.npz", "--tf", "3"),
            label="MPM of the hydrostatic-box example (alpha = 0), 7168",
            start=("particles.n=7168",)),
    PeerRun("square", "gsph", "gsph_7168", None, ("--ic", "ic.npz", "--tf", "3"),
            label="GSPH of the hydrostatic-box example, 7168", start=("particles.n=7168",)),
    # ... and that example as it ships (50^2, gamma 1.5, P = 1, unequal masses),
    # to the anchors' t = 3: where issue #15's quoted square anchors reproduce.
    PeerRun("box", "mpm", "mpm", None, ("--tf", "3"),
            label="MPM as its hydrostatic box ships (alpha = 0, adaptive dt), 50^2"),
    PeerRun("box", "gsph", "gsph", None, ("--tf", "3"),
            label="GSPH as its hydrostatic box ships (adaptive dt), 50^2"),
    # ... and its MPM at a fixed dt = 1e-3, a quarter of its adaptive step:
    # how far PySPH's own numbers move with its integrator's step.
    PeerRun("box", "mpm", "mpm_dt1e-3", 1e-3,
            ("--tf", "3", "--no-adaptive-timestep", "--timestep", "1e-3"),
            label="MPM of its hydrostatic box (alpha = 0) at a fixed dt = 1e-3, 50^2"),
    # ... and at a sixteenth of it, 2.5e-4: whether PySPH's numbers converge
    # as its step shrinks, and to what (its corrector's position update,
    # x0 + dt v_new, is first order in dt).
    PeerRun("box", "mpm", "mpm_dt2.5e-4", 2.5e-4,
            ("--tf", "3", "--no-adaptive-timestep", "--timestep", "2.5e-4"),
            label="MPM of its hydrostatic box (alpha = 0) at a fixed dt = 2.5e-4, 50^2"),
    # PySPH's own Taylor-Green example is the suite's set-up (Re = 100,
    # c0 = 10 U, the unit box, t = 2): its EDAC scheme at 50^2, issue #15's anchor.
    PeerRun("tg", "edac", "edac", None, ("--nx", "50"), label="EDAC as it ships, 50^2"),
    # ... and its WCSPH (Tait gamma = 7 about rho0, no background pressure, no
    # artificial viscosity, the physical viscosity only): standard
    # weakly-compressible SPH, the class of the suite's MPM at alpha = 0.
    PeerRun("tg", "wcsph", "wcsph", None, ("--nx", "50"), label="WCSPH as it ships, 50^2"),
    # ... and its default, the transport-velocity formulation (Adami et al.
    # 2013: background pressure p0 on the particles' transport velocity only).
    PeerRun("tg", "tvf", "tvf", None, ("--nx", "50"), label="TVF as it ships, 50^2"),
    PeerRun("tg", "SPH", "sph", None, ("--solver", "SPH", "--tvf", "0", "--dx", "0.02"),
            label="standard SPH, 50^2 (Adami et al. 2012)", code="jaxsph"),
    PeerRun("tg", "SPH", "tvf", None, ("--solver", "SPH", "--tvf", "1", "--dx", "0.02"),
            label="transport-velocity SPH, 50^2 (Adami et al. 2013)", code="jaxsph"),
)


def _spec(run: PeerRun, env: Env, start: dict | None = None) -> dict:
    """What makes ``run``'s cached result current; ``start``: its
    ``start_arrays`` where it begins from the suite's start (made here if
    not given)."""
    fields = asdict(run)
    if fields["kernel_factor"] is None:  # the example's own: as specs were before the field
        del fields["kernel_factor"]
    spec = {**fields, **CODES[run.code].spec(run, env),
            "case_file": str(CASE_FILES[run.case].relative_to(REPO_ROOT))}
    if run.start:  # the start's values, not only the overrides that made it
        spec["start_sha256"] = start_sha256(start if start is not None else start_arrays(run))
    return json.loads(json.dumps(spec))  # as DONE reads it back (tuples are lists)


def run_one(run: PeerRun, env: Env, root: Path, log=print) -> dict:
    """Run one peer configuration (or return its score.json if done with the same spec)."""

    code = CODES[run.code]
    rd = root / PEERS_DIR / run.code / run.case / run.setting
    start = start_arrays(run) if run.start else None
    spec = _spec(run, env, start)
    done = rd / "DONE"
    if done.exists():
        try:
            if json.loads(done.read_text()).get("spec") == spec:
                return json.loads((rd / "score.json").read_text())
        except (OSError, ValueError):
            pass
    if rd.exists():
        shutil.rmtree(rd)
    out_dir = rd / "out"
    out_dir.mkdir(parents=True)
    if start is not None:
        write_start(start, rd / "ic.npz")
    cmd = command(run, env, out_dir)
    log(f"[peers] {run.name}: {' '.join(cmd[1:])}")
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=rd, capture_output=True, text=True)
    total_s = time.perf_counter() - t0
    io.atomic_write_text(rd / "log.txt", f"$ {' '.join(cmd)}\n{proc.stdout}\n{proc.stderr}")
    shown = [("python" if k == 0 else a) for k, a in enumerate(cmd)]
    record = {"code": run.code, "version": env.version, "case": run.case, "scheme": run.scheme,
              "setting": run.setting, "label": run.label, "dt": run.dt,
              "command": " ".join(shown).replace(str(rd) + "/", "")
                                        .replace(str(REPO_ROOT) + "/", ""),
              "total_s": total_s, "returncode": proc.returncode}
    if proc.returncode != 0:
        record.update(status="failed", reason=_failure(proc))
        log(f"[peers] {run.name}: {code.label} failed ({record['reason']})")
    else:
        final = code.final_output(out_dir)
        steps, n = code.steps_and_n(final)
        wall = code.wall(out_dir, proc.stdout + "\n" + proc.stderr)
        files = code.outputs(out_dir) if run.case in SERIES and code.outputs else [final]
        # Scored against the case as the run's start was made (its overrides:
        # the square knows its dense particles by their order in that start).
        (score,) = score_files(files, CASE_FILES[run.case], list(run.start))
        _relative_paths(score, rd)
        record.update(status="done", final_output=str(final.relative_to(rd)), steps=steps,
                      n_particles=n, wall_s=wall,
                      updates_per_s=(steps * n / wall) if wall else None,
                      time=score["time"], metrics=score["metrics"], score=score)
        key = HEADLINE[run.case]
        log(f"[peers] {run.name}: {key} {score['metrics'][key]:.4g}, {steps} steps x "
            f"{n} particles in {wall or float('nan'):.3g} s")
    io.atomic_write_text(rd / "score.json", json.dumps(record, indent=1))
    io.atomic_write_text(rd / "DONE", json.dumps({"spec": spec}) + "\n")
    return record


#: PySPH's initial smoothing length over the spacing, as its KH example sets
#: it (its scheme then adapts h to its own kernel_factor).
START_HDX = 1.5


def start_arrays(run: PeerRun) -> dict[str, np.ndarray]:
    """The suite's own start of ``run``'s case (its case file with
    ``run.start``'s overrides), as the arrays pysph_example.py --ic reads."""
    cfg = config_mod.load(CASE_FILES[run.case], list(run.start))
    p = CASES[cfg["case"]].setup(cfg, "mpm")
    rho = p.m / p.spacing ** p.dim
    e = np.asarray(p.e, dtype=float)
    gamma = float(cfg["gamma"])
    return {"x": p.x[:, 0], "y": p.x[:, 1], "u": p.v[:, 0], "v": p.v[:, 1], "rho": rho,
            "p": (gamma - 1.0) * rho * e, "e": e, "m": p.m, "h": START_HDX * p.spacing,
            "gamma": np.float64(gamma)}


def start_sha256(arrays: dict[str, np.ndarray]) -> str:
    """A digest of a start's values (names, dtypes, shapes and bytes): what
    makes a cached run from ic.npz current, since the overrides alone would
    not see a change to the lattice code. The npz file's own bytes would not
    do: its zip entries carry the time they were written."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}:{a.dtype.str}:{a.shape};".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def write_start(start: dict[str, np.ndarray], path: Path) -> None:
    """A start (``start_arrays``) as the npz pysph_example.py --ic reads."""
    np.savez(path, **start)


def _failure(proc: subprocess.CompletedProcess) -> str:
    """Why a peer run failed: the signal that killed it (PySPH's GSPH Noh
    segfaults), and its last output lines that are not warnings."""
    lines = [ln for ln in (proc.stderr or proc.stdout).strip().splitlines()
             if ln.strip() and "Warning" not in ln and not ln.startswith("  ")]
    said = []
    if proc.returncode < 0:
        try:
            name = signal.Signals(-proc.returncode).name
        except ValueError:
            name = f"signal {-proc.returncode}"
        said.append(f"killed by {name}")
    return " | ".join(said + lines[-3:]) or f"exit status {proc.returncode}"


def _relative_paths(score: dict, rd: Path) -> None:
    """The score's file relative to its run directory, its case file to the
    repository (score.json is committed: no machine's paths in it)."""
    for key, base in (("file", rd), ("case_file", REPO_ROOT)):
        try:
            score[key] = str(Path(score[key]).relative_to(base))
        except ValueError:
            pass


def results(root: str | Path | None = None) -> list[dict]:
    """Every finished peer run under ``<root>/peers`` (root: by default the
    results root of ``psph run``, docs/cli.md).

    One dict per run directory whose DONE exists, sorted by (code, case,
    setting): ``code`` ("pysph"), ``version`` (PySPH's ``__version__``),
    ``case`` ("sod" | "blast"), ``scheme`` (the example's --scheme),
    ``setting`` (the directory name), ``label``, ``dt`` (the fixed step),
    ``status`` ("done" | "failed"), ``metrics`` (the suite's metrics of the
    final output, the keys of a run summary's ``metrics``; None if failed),
    ``l1_rho``, ``wall_s`` (PySPH's own solver time), ``steps``,
    ``n_particles``, ``updates_per_s`` (steps x particles / wall_s),
    ``command``, ``reason`` (why a failed run failed), ``notes`` (what
    ``psph score`` noted about its file), ``score_file`` (path of
    score.json) and ``run_dir``.
    """
    base = peers_dir(root)
    out = []
    for done in sorted(base.glob("*/*/*/DONE")):
        rd = done.parent
        try:
            rec = json.loads((rd / "score.json").read_text())
        except (OSError, ValueError):
            continue
        metrics = rec.get("metrics")
        out.append({"code": rec["code"], "version": rec.get("version"), "case": rec["case"],
                    "scheme": rec["scheme"], "setting": rec["setting"],
                    "label": rec.get("label", ""), "dt": rec.get("dt"),
                    "status": rec.get("status"), "metrics": metrics,
                    "l1_rho": (metrics or {}).get("l1_rho"), "wall_s": rec.get("wall_s"),
                    "steps": rec.get("steps"), "n_particles": rec.get("n_particles"),
                    "updates_per_s": rec.get("updates_per_s"), "command": rec.get("command"),
                    "reason": rec.get("reason"),
                    "notes": (rec.get("score") or {}).get("notes", []),
                    "score_file": str(rd / "score.json"), "run_dir": str(rd)})
    return out


JOBS = 2


def run_all(runs: list[PeerRun], envs: dict[str, Env], root: Path, jobs: int = JOBS,
            log=print) -> list[dict]:
    """Every run's record, in the order of ``runs``.

    A single-threaded code's runs go ``jobs`` at a time, smallest fixed dt
    first (the rough cost order: Sod's dt = 1e-5, the longest, starts at
    once instead of last); a threaded code's runs follow one at a time. Each run owns
    its directory, so concurrent runs share nothing but the machine (each
    one's wall time is its own solver's, from its own log).
    """
    shared = sorted((r for r in runs if CODES[r.code].single_threaded),
                    key=lambda r: r.dt if r.dt is not None else math.inf)
    recs: dict[PeerRun, dict] = {}
    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        for r, rec in zip(shared, pool.map(lambda r: run_one(r, envs[r.code], root, log),
                                           shared), strict=True):
            recs[r] = rec
    for r in runs:
        if r not in recs:
            recs[r] = run_one(r, envs[r.code], root, log)
    return [recs[r] for r in runs]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m psph_bench.peers", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    # The results root of psph run and psph report (docs/cli.md): the
    # repository's results/ inside it, ./results elsewhere.
    ap.add_argument("--results", type=Path, default=None,
                    help="results root (default: the repository's results/ inside it, "
                    "./results elsewhere)")
    ap.add_argument("--python", default=str(REPO_ROOT / ".venv-peers" / "bin" / "python"),
                    help="the interpreter with PySPH installed")
    ap.add_argument("--jaxsph-python",
                    default=str(REPO_ROOT / ".venv-peers-jaxsph" / "bin" / "python"),
                    help="the interpreter with JAX-SPH installed")
    ap.add_argument("--only", action="append", default=[],
                    help="run only these (case/setting, e.g. sod/mpm, tg/sph, or throughput); "
                         "repeatable")
    ap.add_argument("--code", action="append", default=[], choices=sorted(CODES),
                    help="run only this code's configurations (repeatable; default: every code)")
    ap.add_argument("--jobs", type=int, default=JOBS,
                    help=f"configurations of a single-threaded code run at once (default {JOBS})")
    ap.add_argument("--no-throughput", action="store_true", help="skip the paired timing")
    ap.add_argument("--pairs", type=int, default=PAIRS, help=f"throughput pairs (default {PAIRS})")
    args = ap.parse_args(argv)
    if args.results is None:
        args.results = default_results_root()
    known = {f"{r.case}/{r.setting}" for r in RUNS} | {"throughput"}
    for name in args.only:
        if name not in known:
            ap.error(f"--only {name}: not a peer run (known: {', '.join(sorted(known))})")
    # Absolute, not resolved: a venv's python is a symlink that must stay one.
    pythons = {"pysph": args.python, "jaxsph": args.jaxsph_python}
    envs: dict[str, Env] = {}
    for name, code in CODES.items():
        if args.code and name not in args.code:
            continue
        env = Env(python=str(Path(pythons[name]).absolute()))
        try:
            env.version = code.version(env.python)
        except (LookupError, OSError) as exc:
            print(f"[peers] skipping {code.label}: {exc}")
            continue
        envs[name] = env
    t0 = time.perf_counter()
    runs = [r for r in RUNS if r.code in envs
            and (not args.only or f"{r.case}/{r.setting}" in args.only)]
    recs = run_all(runs, envs, args.results, jobs=args.jobs)
    if ("pysph" in envs and not args.no_throughput
            and (not args.only or args.only == ["throughput"])):
        run_throughput(envs["pysph"], args.results, pairs=args.pairs)
        for scheme in KH_SCHEMES:
            run_throughput_2d(envs["pysph"], args.results, scheme, pairs=args.pairs)
    versions = ", ".join(f"{CODES[k].label} {e.version}" for k, e in envs.items()) or "no code"
    print(f"[peers] {versions}: {len(recs)} runs in {time.perf_counter() - t0:.1f} s")
    for r in recs:
        m = r.get("metrics") or {}
        key = HEADLINE[r["case"]]
        ups = r.get("updates_per_s")
        print(f"  {r['code']:6s} {r['case']:5s} {r['setting']:14s} {r['status']:6s} {key} "
              f"{m.get(key, float('nan')):.4g}  wall {r.get('wall_s') or float('nan'):.3g} s"
              f"  {ups or float('nan'):.3g} updates/s")
    tp = throughput(args.results)
    if tp:
        print(f"  throughput suite / PySPH (median of {len(tp['pairs'])} pairs): "
              f"{tp['median_ratio']:.3g}")
    for scheme, t2 in throughput_2d(args.results).items():
        print(f"  throughput 2D {scheme} suite / PySPH (median of {len(t2['pairs'])} pairs): "
              + ", ".join(f"{k} {v:.3g}" for k, v in t2["median_ratio"].items()))
    if not envs:
        return 1
    # A peer that crashes on its own set-up (PySPH's GSPH on its Noh example
    # segfaults) is a finding, recorded with its reason and shown in the
    # report: make peers itself has done its job.
    failed = [f"{r['case']}/{r['setting']}" for r in recs if r["status"] != "done"]
    if failed:
        print(f"[peers] {len(failed)} run(s) failed in the peer code itself, recorded with "
              f"the reason (score.json): {', '.join(failed)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
