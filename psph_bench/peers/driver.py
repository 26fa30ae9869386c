"""``make peers``: PySPH's own gas-dynamics examples, run, timed and scored.

    python -m psph_bench.peers [--results DIR] [--python PY] [--only NAME ...]
                               [--no-throughput] [--fixtures DIR]

Each configuration runs in a directory of its own,

    <results>/peers/<code>/<case>/<setting>/
      out/            PySPH's output (git-ignored)
      log.txt         PySPH's stdout and stderr
      score.json      the run (version, command, steps, wall time, updates/s)
                      and its ``psph score`` of the final output
      DONE            written last, holding the run's spec

and a directory whose DONE holds the same spec is not run again, so a
second ``make peers`` does nothing. ``--python`` is the interpreter that has
PySPH (``make peers`` installs it into ``.venv-peers``). The throughput pairs
(``<results>/peers/throughput/``) alternate a suite run and a PySPH run of
the same Sod set-up and quote the median of the per-pair ratios.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import statistics
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

from psph_bench import config as config_mod
from psph_bench import io
from psph_bench.config import CONFIG_DIR, REPO_ROOT
from psph_bench.peers.readers import read
from psph_bench.peers.score import score_files
from psph_bench.runner import run_one as suite_run

PEERS_DIR = "peers"
#: The cases the peer runs are scored against (PySPH's set-ups: gamma 1.4).
CASE_FILES = {"sod": CONFIG_DIR / "peers" / "pysph_sod.yaml",
              "blast": CONFIG_DIR / "peers" / "pysph_blast.yaml"}
#: PySPH's examples, by case.
EXAMPLES = {"sod": "pysph.examples.gas_dynamics.sod_shocktube",
            "blast": "pysph.examples.gas_dynamics.blastwave"}
#: A PySPH output every this many steps would only cost disk: the final one counts.
PFREQ = 10**7


@dataclass(frozen=True)
class PeerRun:
    """One peer configuration: PySPH's example with its scheme and options."""

    case: str                 # sod | blast
    scheme: str               # the example's --scheme
    setting: str              # directory name: the scheme, and what departs from the example
    dt: float | None          # the fixed time step (None: the example's own)
    args: tuple[str, ...] = ()
    label: str = ""
    code: str = "pysph"

    @property
    def name(self) -> str:
        return f"{self.code}/{self.case}/{self.setting}"


#: The runs of ``make peers``: PySPH's MPM and GSPH as they ship (Sod's fixed
#: dt = 1e-4), MPM at the parity table's refined steps, and the blast wave's
#: GSPH as the example ships it.
RUNS = (
    PeerRun("sod", "mpm", "mpm", 1e-4, label="MPM as it ships (dt = 1e-4)"),
    PeerRun("sod", "mpm", "mpm_dt2.5e-5", 2.5e-5, ("--timestep", "2.5e-5"),
            label="MPM at dt = 2.5e-5"),
    PeerRun("sod", "mpm", "mpm_dt1e-5", 1e-5, ("--timestep", "1e-5"), label="MPM at dt = 1e-5"),
    PeerRun("sod", "gsph", "gsph", 1e-4, label="GSPH as it ships (dt = 1e-4)"),
    # PySPH 1.0b2's blastwave example offers adke, gsph, psph, tsph and
    # magma2: no MPM (its GasDScheme is commented out there).
    PeerRun("blast", "gsph", "gsph", 1e-6, label="GSPH as it ships (dt = 1e-6)"),
)


@dataclass
class Env:
    python: str
    version: str = ""
    extra: dict = field(default_factory=dict)


def _pysph_version(python: str) -> str:
    out = subprocess.run([python, "-c", "import pysph; print(pysph.__version__)"],
                         capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"error: {python} has no PySPH ({out.stderr.strip().splitlines()[-1:]}); "
                         "`make peers` installs it into .venv-peers")
    return out.stdout.strip()


def _final_output(out_dir: Path) -> Path:
    """PySPH's last dump (``<name>_<iteration>.hdf5`` or ``.npz``)."""
    files = [p for p in out_dir.glob("*_*.*") if p.suffix in (".hdf5", ".npz")
             and re.search(r"_(\d+)$", p.stem)]
    if not files:
        raise RuntimeError(f"PySPH wrote no output in {out_dir}")
    return max(files, key=lambda p: int(re.search(r"_(\d+)$", p.stem).group(1)))


def _pysph_wall(out_dir: Path) -> float | None:
    """PySPH's own solver wall time: its .info ``cpu_time``, else its log's 'Run took'."""
    for info in out_dir.glob("*.info"):
        try:
            t = json.loads(info.read_text()).get("cpu_time")
        except (OSError, ValueError):
            t = None
        if t:
            return float(t)
    for log in out_dir.glob("*.log"):
        m = re.findall(r"Run took:\s*([0-9.eE+-]+)\s*secs", log.read_text(errors="replace"))
        if m:
            return float(m[-1])
    return None


def _steps_and_n(final: Path) -> tuple[int, int]:

    snap = read(final)
    if final.suffix == ".hdf5":
        import h5py

        with h5py.File(final, "r") as f:
            count = int(f["solver_data"].attrs["count"])
    else:
        import numpy as np

        with np.load(final, allow_pickle=True) as d:
            count = int(d["solver_data"].reshape(1)[0]["count"])
    return count, snap.n


def _command(run: PeerRun, env: Env, out_dir: Path) -> list[str]:
    return [env.python, "-m", EXAMPLES[run.case], "--scheme", run.scheme, "-d", str(out_dir),
            "--pfreq", str(PFREQ), *run.args]


def _spec(run: PeerRun, env: Env) -> dict:
    spec = {**asdict(run), "pysph_version": env.version, "example": EXAMPLES[run.case],
            "case_file": str(CASE_FILES[run.case].relative_to(REPO_ROOT))}
    return json.loads(json.dumps(spec))  # as DONE reads it back (tuples are lists)


def run_one(run: PeerRun, env: Env, root: Path, log=print) -> dict:
    """Run one peer configuration (or return its score.json if done with the same spec)."""

    rd = root / PEERS_DIR / run.code / run.case / run.setting
    spec = _spec(run, env)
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
    cmd = _command(run, env, out_dir)
    log(f"[peers] {run.name}: {' '.join(cmd[1:])}")
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=rd, capture_output=True, text=True)
    total_s = time.perf_counter() - t0
    io.atomic_write_text(rd / "log.txt", f"$ {' '.join(cmd)}\n{proc.stdout}\n{proc.stderr}")
    record = {"code": run.code, "version": env.version, "case": run.case, "scheme": run.scheme,
              "setting": run.setting, "label": run.label, "dt": run.dt,
              "command": " ".join(["python", *cmd[1:]]).replace(str(rd) + "/", ""),
              "total_s": total_s, "returncode": proc.returncode}
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
        record.update(status="failed", reason=" | ".join(tail))
        log(f"[peers] {run.name}: PySPH failed ({record['reason']})")
    else:
        final = _final_output(out_dir)
        steps, n = _steps_and_n(final)
        wall = _pysph_wall(out_dir)
        (score,) = score_files([final], CASE_FILES[run.case])
        _relative_paths(score, rd)
        record.update(status="done", final_output=str(final.relative_to(rd)), steps=steps,
                      n_particles=n, wall_s=wall,
                      updates_per_s=(steps * n / wall) if wall else None,
                      time=score["time"], metrics=score["metrics"], score=score)
        log(f"[peers] {run.name}: L1(rho) {score['metrics']['l1_rho']:.4g}, {steps} steps x "
            f"{n} particles in {wall:.3g} s")
    io.atomic_write_text(rd / "score.json", json.dumps(record, indent=1))
    io.atomic_write_text(rd / "DONE", json.dumps({"spec": spec}) + "\n")
    return record


def _relative_paths(score: dict, rd: Path) -> None:
    """The score's file relative to its run directory, its case file to the
    repository (score.json is committed: no machine's paths in it)."""
    for key, base in (("file", rd), ("case_file", REPO_ROOT)):
        try:
            score[key] = str(Path(score[key]).relative_to(base))
        except ValueError:
            pass


def results(root: str | Path | None = None) -> list[dict]:
    """Every finished peer run under ``<root>/peers`` (root: default ``results/``).

    One dict per run directory whose DONE exists, sorted by (code, case,
    setting): ``code`` ("pysph"), ``version`` (PySPH's ``__version__``),
    ``case`` ("sod" | "blast"), ``scheme`` (the example's --scheme),
    ``setting`` (the directory name), ``label``, ``dt`` (the fixed step),
    ``status`` ("done" | "failed"), ``metrics`` (the suite's metrics of the
    final output, the keys of a run summary's ``metrics``; None if failed),
    ``l1_rho``, ``wall_s`` (PySPH's own solver time), ``steps``,
    ``n_particles``, ``updates_per_s`` (steps x particles / wall_s),
    ``command``, ``score_file`` (path of score.json) and ``run_dir``.
    """
    base = (Path(root) if root is not None else REPO_ROOT / "results") / PEERS_DIR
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
                    "score_file": str(rd / "score.json"), "run_dir": str(rd)})
    return out


# ---------------------------------------------------------------------------
# Throughput: the suite and PySPH on one set-up, alternating
# ---------------------------------------------------------------------------

#: The suite's MPM on PySPH's Sod as PySPH runs it: gamma 1.4, 640 + 80
#: particles, PySPH's Gaussian kernel at h = 1.2 dx (N_ngb 7.2), its fixed dt.
SUITE_SET = ("gamma=1.4", "kernel=gaussian", "neighbours.mpm=7.2", "time.dt=1e-4")
PAIRS = 3


def throughput(root: str | Path | None = None) -> dict | None:
    """The paired measurement (``<root>/peers/throughput/throughput.json``), or None.

    Keys: ``pairs`` (list of {"suite_updates_per_s", "pysph_updates_per_s",
    "ratio"}), ``median_ratio`` (suite / PySPH), ``suite_set`` (the suite's
    overrides of configs/sod.yaml), ``pysph_command``, ``version``, ``n_particles``,
    ``steps`` {"suite", "pysph"}, ``threads`` (the suite's numba threads).
    """
    base = (Path(root) if root is not None else REPO_ROOT / "results") / PEERS_DIR / "throughput"
    if not (base / "DONE").exists():
        return None
    return json.loads((base / "throughput.json").read_text())


def run_throughput(env: Env, root: Path, pairs: int = PAIRS, log=print) -> dict:

    base = root / PEERS_DIR / "throughput"
    spec = {"suite_set": list(SUITE_SET), "pairs": pairs, "pysph_version": env.version,
            "source": io.source_hash()}
    if (base / "DONE").exists():
        try:
            if json.loads((base / "DONE").read_text()).get("spec") == spec:
                return json.loads((base / "throughput.json").read_text())
        except (OSError, ValueError):
            pass
    if base.exists():
        shutil.rmtree(base)
    base.mkdir(parents=True)
    cfg = config_mod.load(CONFIG_DIR / "sod.yaml", list(SUITE_SET))
    run = PeerRun("sod", "mpm", "throughput", 1e-4)
    rows = []
    suite_steps = pysph_steps = n = None
    suite_run(cfg, "mpm", base / "suite", force=True)  # compiles (not counted)
    for k in range(pairs):
        s = suite_run(cfg, "mpm", base / "suite", force=True)
        out_dir = base / f"pysph_{k}"
        proc = subprocess.run(_command(run, env, out_dir), cwd=base, capture_output=True,
                              text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"PySPH failed in the throughput pair {k}: {proc.stderr[-300:]}")
        steps, n = _steps_and_n(_final_output(out_dir))
        wall = _pysph_wall(out_dir)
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
           "pysph_command": " ".join(["python", *_command(run, env, Path("OUT"))[1:]]),
           "version": env.version, "n_particles": n,
           "steps": {"suite": suite_steps, "pysph": pysph_steps},
           "threads": s.get("threads")}
    io.atomic_write_text(base / "throughput.json", json.dumps(out, indent=1))
    io.atomic_write_text(base / "DONE", json.dumps({"spec": spec}) + "\n")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m psph_bench.peers", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--results", type=Path, default=REPO_ROOT / "results")
    ap.add_argument("--python", default=str(REPO_ROOT / ".venv-peers" / "bin" / "python"),
                    help="the interpreter with PySPH installed")
    ap.add_argument("--only", action="append", default=[],
                    help="run only these (case/setting, e.g. sod/mpm, or throughput); repeatable")
    ap.add_argument("--no-throughput", action="store_true", help="skip the paired timing")
    ap.add_argument("--pairs", type=int, default=PAIRS, help="throughput pairs (default 3)")
    args = ap.parse_args(argv)
    # Absolute, not resolved: a venv's python is a symlink that must stay one.
    env = Env(python=str(Path(args.python).absolute()))
    env.version = _pysph_version(env.python)
    t0 = time.perf_counter()
    runs = [r for r in RUNS if not args.only or f"{r.case}/{r.setting}" in args.only]
    known = {f"{r.case}/{r.setting}" for r in RUNS} | {"throughput"}
    for name in args.only:
        if name not in known:
            ap.error(f"--only {name}: not a peer run (known: {', '.join(sorted(known))})")
    recs = [run_one(r, env, args.results) for r in runs]
    if not args.no_throughput and (not args.only or args.only == ["throughput"]):
        run_throughput(env, args.results, pairs=args.pairs)
    print(f"[peers] PySPH {env.version}: {len(recs)} runs in {time.perf_counter() - t0:.1f} s")
    for r in recs:
        m = r.get("metrics") or {}
        ups = r.get("updates_per_s")
        print(f"  {r['case']:6s} {r['setting']:14s} {r['status']:6s} L1(rho) "
              f"{m.get('l1_rho', float('nan')):.4g}  wall {r.get('wall_s') or float('nan'):.3g} s"
              f"  {ups or float('nan'):.3g} updates/s")
    tp = throughput(args.results)
    if tp:
        print(f"  throughput suite / PySPH (median of {len(tp['pairs'])} pairs): "
              f"{tp['median_ratio']:.3g}")
    return 0 if all(r["status"] == "done" for r in recs) else 1


if __name__ == "__main__":
    sys.exit(main())
