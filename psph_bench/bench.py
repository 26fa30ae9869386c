"""Throughput benchmark (``make bench``): writes results/bench/<date>T<time>.json.

Per scheme and dimension: particle updates per second (N x steps / solver
loop seconds), pair interactions per second (ordered pairs inside the force
support x steps / loop seconds; the neighbour list's entries, which include
the Verlet skin's and the density search's extra pairs, are reported beside
them), the neighbour counts, steps, the per-phase time breakdown, and
compile time measured apart (cold: an empty numba cache; cached: the on-disk
cache), each on 1 and 2 threads. The 2D rows are the settling box and the
Gresho vortex (configs/gresho.yaml at 64^2 and 256^2, issue #15), both at
the presets' neighbour counts. Beside the wall-clock loop time, the loop's
process CPU time and the load average are recorded: on a shared machine the
serial rows' CPU time is the figure the load disturbs least. Every measurement runs
in a fresh subprocess so thread counts and caches cannot leak between them.
The timed loop is repeated (``REPEATS``, each from a fresh set-up) and the
fastest repeat is reported, as ``timeit`` does: on a shared machine the
slow repeats measure the neighbours, not the code; every repeat's seconds
are kept in ``loop_s_repeats`` so the spread shows.
This is a benchmark, never a test: nothing here asserts a speed.
"""

# lazy imports: every measurement runs in a fresh subprocess that sets its thread count before
# numba and the schemes are imported.
from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

# (label, config, overrides, steps): Sod is the reference set-up
# (PySPH's: gamma 1.4, 720 particles); 2D runs use the settling box.
CASES = {
    "sod1d": ("configs/sod.yaml", ["gamma=1.4"], None),
    "settle2d_1e3": ("configs/settling.yaml", ["particles.n=1000", "box=[1.0, 1.0]"], 20),
    "settle2d_1e4": ("configs/settling.yaml", ["particles.n=10000", "box=[1.0, 1.0]"], 10),
    "settle2d_1e5": ("configs/settling.yaml", ["particles.n=100000", "box=[1.0, 1.0]"], 4),
    # The Gresho vortex at its preset's neighbour counts (issue #15's 2D rows):
    # 64^2 for the per-particle cost, 256^2 (few steps) for a list far beyond cache.
    "gresho2d_64": ("configs/gresho.yaml", ["particles.n=4096"], 20),
    "gresho2d_256": ("configs/gresho.yaml", ["particles.n=65536"], 3),
}
NGB_2D = {"mpm": 50, "gsph": 50, "psph": 18}
# Timed repeats per measurement (1e5 particles: one, its set-up alone takes seconds).
REPEATS = {"sod1d": 5, "settle2d_1e3": 3, "settle2d_1e4": 3, "settle2d_1e5": 1,
           "gresho2d_64": 3, "gresho2d_256": 1}
DEFAULT_CASES = ["sod1d", "settle2d_1e3", "settle2d_1e4", "settle2d_1e5", "gresho2d_64",
                 "gresho2d_256"]


def _measure(case: str, scheme: str) -> dict:
    """Run in this process: set up (compile), then time the solver loop."""
    from numba import get_num_threads

    from psph_bench import config
    from psph_bench.cases import CASES as CASE_MODULES
    from psph_bench.runner import compile_timer
    from psph_bench.schemes import SCHEMES
    from psph_bench.solver import Simulation

    path, over, steps = CASES[case]
    over = list(over)
    if case.startswith("settle"):
        over.append(f"neighbours.{scheme}={NGB_2D[scheme]}")
    over.append(f"run.threads={os.environ.get('NUMBA_NUM_THREADS', '1')}")
    cfg = config.load(path, over)
    repeats, best = [], None
    with compile_timer() as comp:
        for rep in range(REPEATS[case]):
            t0 = time.perf_counter()
            particles = CASE_MODULES[cfg["case"]].setup(cfg, scheme)
            s = Simulation(cfg, SCHEMES[scheme], particles)
            if rep == 0:
                setup_s = time.perf_counter() - t0
                compile_setup = comp[0]
            # One step compiles whatever the loop alone uses; excluded from the timing.
            s.step(cfg["t_end"])
            c1 = comp[0]
            for k in s.phase_s:
                s.phase_s[k] = 0.0
            n0 = s.step_count
            c0 = time.process_time()
            t0 = time.perf_counter()
            if steps is None:
                while s.t < cfg["t_end"] * (1 - 1e-14):
                    s.step(cfg["t_end"])
            else:
                for _ in range(steps):
                    s.step(cfg["t_end"])
            loop_s = time.perf_counter() - t0 - (comp[0] - c1)
            cpu_s = time.process_time() - c0
            repeats.append(loop_s)
            if best is None or loop_s < best[0]:
                best = (loop_s, s, s.step_count - n0, cpu_s)
    loop, sim, nsteps, loop_cpu = best
    entries = int(sim.nl.nbr.size)
    pairs = _force_pairs(sim)
    ngb_mean, _ = sim.neighbour_count()
    # I/O: one snapshot of the final state, as the runner writes it.
    from psph_bench.io import write_snapshot
    from psph_bench.kernels import KERNEL_GAMMA

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        write_snapshot(Path(tmp) / "snapshot_0000.hdf5", x=sim.x, v=sim.v, m=sim.m, H=sim.H,
                       e=sim.e, rho=sim.rho, P=sim.P, ids=np.arange(sim.n), dim=sim.dim,
                       box_lo=sim.box_lo, box_hi=sim.box_hi, time=sim.t, step=sim.step_count,
                       kernel_name=cfg["kernel"], kernel_gamma=KERNEL_GAMMA[(sim.kid, sim.dim)],
                       n_ngb_target=sim.n_ngb, eta=sim.eta, cfl=cfg["time"]["cfl"],
                       scheme_name=scheme, scheme_params={}, config_flat={}, run_attrs={})
        io_s = time.perf_counter() - t0
    return {"case": case, "scheme": scheme, "dimension": sim.dim, "n_particles": sim.n,
            "threads": get_num_threads(), "steps": nsteps, "loop_s": loop,
            "loop_s_repeats": repeats,
            "loop_cpu_s": loop_cpu, "load_average_1min": os.getloadavg()[0],
            "particle_updates_per_s": sim.n * nsteps / loop,
            "us_per_particle_step": 1e6 * loop / (sim.n * nsteps),
            "pair_interactions_per_s": pairs * nsteps / loop, "pairs_per_step": pairs,
            "list_entries_per_step": entries, "neighbours_within_H": ngb_mean,
            "force_pairs_per_particle": pairs / sim.n,
            "compile_s": comp[0], "compile_in_setup_s": compile_setup, "setup_s": setup_s,
            "phase_s": dict(sim.phase_s), "io_s_per_snapshot": io_s}


def _force_pairs(sim) -> int:
    """Ordered pairs (i, j) inside the force support r < kappa max(H_i, H_j) at the
    last step: what the force loop interacts (the list holds more, see above)."""
    nl = sim.nl
    Hi = np.repeat(sim.He[: sim.n], np.diff(nl.start))
    inside = (nl.r > 0.0) & (nl.r < sim.kappa * np.maximum(Hi, sim.He[nl.nbr]))
    return int(np.count_nonzero(inside))


def _subprocess(case: str, scheme: str, threads: int, cache_dir: str | None) -> dict:
    env = dict(os.environ, NUMBA_NUM_THREADS=str(threads))
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    out = subprocess.run([sys.executable, "-m", "psph_bench.bench", "--one", case, scheme],
                         env=env, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        return {"case": case, "scheme": scheme, "threads": threads,
                "error": out.stderr.strip().splitlines()[-1:]}
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--one", nargs=2, metavar=("CASE", "SCHEME"), help=argparse.SUPPRESS)
    ap.add_argument("--cases", nargs="*", default=DEFAULT_CASES,
                    help=f"cases among {', '.join(CASES)}")
    ap.add_argument("--schemes", nargs="*", default=["mpm", "gsph", "psph"])
    ap.add_argument("--threads", nargs="*", type=int, default=[1, 2])
    ap.add_argument("--out", default="results/bench")
    ap.add_argument("--no-cold", action="store_true",
                    help="skip the cold-compile rows (an empty numba cache per scheme)")
    args = ap.parse_args(argv)
    if args.one:
        print(json.dumps(_measure(*args.one)))
        return 0
    rows = []
    with tempfile.TemporaryDirectory() as cold:
        for scheme in args.schemes:
            if not args.no_cold:
                # Cold compile, once per scheme: an empty cache directory.
                r = _subprocess(args.cases[0], scheme, 1, os.path.join(cold, scheme))
                r["cache"] = "cold"
                rows.append(r)
                print(json.dumps(r), flush=True)
            for case in args.cases:
                if case == "settle2d_1e5" and scheme == "psph":
                    # P-SPH's hard-core pre-pass of a random start dominates
                    # at 1e5 particles (hundreds of neighbour searches).
                    continue
                for th in args.threads:
                    r = _subprocess(case, scheme, th, None)
                    r["cache"] = "cached"
                    rows.append(r)
                    print(json.dumps(r), flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    # Named to the second: a name by date alone let a second bench on the
    # same day overwrite the first (2026-12-24's morning machine's numbers).
    # The names still sort by time, after the older date-only ones.
    now = _dt.datetime.now()
    stamp = now.strftime("%Y-%m-%dT%H%M%S")
    from psph_bench.io import atomic_write_text, code_version

    doc = {"date": now.strftime("%Y-%m-%d"), "time": now.strftime("%H:%M:%S"),
           "code_version": code_version(), "cpu_count": os.cpu_count(),
           "environment": environment(), "rows": rows}
    atomic_write_text(out / f"{stamp}.json", json.dumps(doc, indent=1))
    print(f"wrote {out / (stamp + '.json')}")
    return 0


def environment() -> dict:
    """What the timings also depend on besides the code: the CPU and the
    compiler's and array library's versions. The same code can run 2x
    slower on another machine of the same class (docs/scenes.md has the
    measurement), so a rate means little without these."""
    import platform
    from importlib.metadata import PackageNotFoundError, version

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            names = [ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name")]
        if names:
            cpu = names[0]
    except OSError:
        pass
    # The instruction set numba compiles for: two machines both named "AMD EPYC"
    # may be Zen 3 or Zen 5, which moves the rates and (through the vector
    # instructions chosen) a run's last bits (docs/builds.md). llvmlite comes
    # with numba, so it is always there.
    import llvmlite.binding as llvm

    out = {"cpu": cpu, "llvm_cpu": llvm.get_host_cpu_name(),
           "python": platform.python_version()}
    for pkg in ("numpy", "numba", "llvmlite"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = None
    return out


if __name__ == "__main__":
    sys.exit(main())
