"""``make peers``: other SPH codes' own set-ups, run, timed and scored.

    python -m psph_bench.peers [--results DIR] [--python PY] [--jaxsph-python PY]
                               [--code NAME ...] [--only NAME ...] [--jobs N]
                               [--no-throughput]

The codes (``CODES``): PySPH 1.0b2's gas-dynamics examples (Sod, the blast
wave) and JAX-SPH 0.1.0's weakly compressible SPH on the suite's
Taylor--Green vortex (``psph_bench/peers/jaxsph_tgv.py``). A code whose
interpreter is missing is skipped with a message; the others still run.
``make peers`` runs PySPH's (``--code pysph``), ``make peers-jaxsph``
JAX-SPH's (its two runs take about as long as all of PySPH's, install
included). A code that runs single-threaded (PySPH) runs ``--jobs`` of its
configurations at once (default 2, one per core of the machine it was
built for); JAX-SPH's runs, which thread themselves, run one at a time.

Each configuration runs in a directory of its own,

    <results>/peers/<code>/<case>/<setting>/
      out/            PySPH's output (git-ignored)
      log.txt         PySPH's stdout and stderr
      score.json      the run (version, command, steps, wall time, updates/s)
                      and its ``psph score`` of the final output
      DONE            written last, holding the run's spec

and a directory whose DONE holds the same spec is not run again, so a
second ``make peers`` does nothing. ``--python`` is the interpreter that has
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
import re
import shutil
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

from psph_bench import config as config_mod
from psph_bench import io, neighbours
from psph_bench.config import CONFIG_DIR, REPO_ROOT
from psph_bench.kernels import V_D
from psph_bench.peers.readers import read
from psph_bench.peers.score import score_files
from psph_bench.runner import run_one as suite_run

PEERS_DIR = "peers"
#: The cases the peer runs are scored against (PySPH's set-ups: gamma 1.4;
#: JAX-SPH's Taylor--Green set-up is the suite's preset).
CASE_FILES = {"sod": CONFIG_DIR / "peers" / "pysph_sod.yaml",
              "blast": CONFIG_DIR / "peers" / "pysph_blast.yaml",
              "tg": CONFIG_DIR / "taylor_green.yaml"}
#: The metric a run's log line quotes, by case.
HEADLINE = {"sod": "l1_rho", "blast": "l1_rho", "tg": "l1_u"}
#: PySPH's examples, by case.
EXAMPLES = {"sod": "pysph.examples.gas_dynamics.sod_shocktube",
            "blast": "pysph.examples.gas_dynamics.blastwave",
            "kh": "pysph.examples.gas_dynamics.kelvin_helmholtz_instability"}
#: A PySPH output every this many steps would only cost disk: the final one counts.
PFREQ = 10**7
#: JAX-SPH's Taylor--Green set-up, run by JAX-SPH's interpreter (not imported here).
JAXSPH_SCRIPT = Path(__file__).with_name("jaxsph_tgv.py")


@dataclass(frozen=True)
class PeerRun:
    """One peer configuration: a code's own set-up with its scheme and options."""

    case: str                 # sod | blast | tg
    scheme: str               # the example's --scheme (JAX-SPH: its solver)
    setting: str              # directory name: the scheme, and what departs from the example
    dt: float | None          # the fixed time step (None: the code's own)
    args: tuple[str, ...] = ()
    label: str = ""
    code: str = "pysph"

    @property
    def name(self) -> str:
        return f"{self.code}/{self.case}/{self.setting}"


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
    PeerRun("tg", "SPH", "sph", None, ("--solver", "SPH", "--tvf", "0", "--dx", "0.02"),
            label="standard SPH, 50^2 (Adami et al. 2012)", code="jaxsph"),
    PeerRun("tg", "SPH", "tvf", None, ("--solver", "SPH", "--tvf", "1", "--dx", "0.02"),
            label="transport-velocity SPH, 50^2 (Adami et al. 2013)", code="jaxsph"),
)


@dataclass
class Env:
    python: str
    version: str = ""
    extra: dict = field(default_factory=dict)


def _version(python: str, module: str, what: str, venv: str, dist: str,
             target: str = "make peers") -> str:
    # The distribution's version (jax_sph has no __version__), after the
    # import: a package that is installed but does not import counts as absent.
    code = f"import importlib.metadata, {module}; print(importlib.metadata.version({dist!r}))"
    try:
        out = subprocess.run([python, "-c", code], capture_output=True, text=True)
    except OSError as exc:
        raise LookupError(f"{python}: {exc.strerror}; `{target}` installs {what} "
                          f"into {venv}") from None
    if out.returncode != 0:
        raise LookupError(f"{python} has no {what} ({out.stderr.strip().splitlines()[-1:]}); "
                          f"`{target}` installs it into {venv}")
    return out.stdout.strip()


# --- PySPH: its gas-dynamics examples, output <name>_<iteration>.hdf5 -------

def _pysph_version(python: str) -> str:
    return _version(python, "pysph", "PySPH", ".venv-peers", "pysph")


def _final_output(out_dir: Path) -> Path:
    """PySPH's last dump (``<name>_<iteration>.hdf5`` or ``.npz``)."""
    files = [p for p in out_dir.glob("*_*.*") if p.suffix in (".hdf5", ".npz")
             and re.search(r"_(\d+)$", p.stem)]
    if not files:
        raise RuntimeError(f"PySPH wrote no output in {out_dir}")
    return max(files, key=lambda p: int(re.search(r"_(\d+)$", p.stem).group(1)))


def _pysph_wall(out_dir: Path, log: str = "") -> float | None:
    """PySPH's own solver wall time: its .info ``cpu_time``, else its log's 'Run took'."""
    for info in out_dir.glob("*.info"):
        try:
            t = json.loads(info.read_text()).get("cpu_time")
        except (OSError, ValueError):
            t = None
        if t:
            return float(t)
    for log_file in out_dir.glob("*.log"):
        m = re.findall(r"Run took:\s*([0-9.eE+-]+)\s*secs", log_file.read_text(errors="replace"))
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


def _pysph_command(run: PeerRun, env: Env, out_dir: Path) -> list[str]:
    return [env.python, "-m", EXAMPLES[run.case], "--scheme", run.scheme, "-d", str(out_dir),
            "--pfreq", str(PFREQ), *run.args]


def _pysph_spec(run: PeerRun, env: Env) -> dict:
    return {"pysph_version": env.version, "example": EXAMPLES[run.case]}


# --- JAX-SPH: jaxsph_tgv.py, output <dir>/traj_<k>.h5 and config.yaml ------

def _jaxsph_version(python: str) -> str:
    return _version(python, "jax_sph", "JAX-SPH", ".venv-peers-jaxsph", "jax-sph",
                    "make peers-jaxsph")


def _jaxsph_final(out_dir: Path) -> Path:
    """JAX-SPH's last state file (``<run dir>/traj_<k>.h5``, the largest k)."""
    files = [p for p in out_dir.glob("*/traj_*.h5") if re.fullmatch(r"traj_\d+", p.stem)]
    if not files:
        raise RuntimeError(f"JAX-SPH wrote no state in {out_dir}")
    return max(files, key=lambda p: int(p.stem.split("_")[1]))


def _jaxsph_wall(out_dir: Path, log: str = "") -> float | None:
    """JAX-SPH's own loop time ('time: X s', printed after its compiled loop)."""
    m = re.findall(r"^time:\s*([0-9.eE+-]+)\s*s\s*$", log, flags=re.MULTILINE)
    return float(m[-1]) if m else None


def _jaxsph_steps_and_n(final: Path) -> tuple[int, int]:
    # traj_<k> holds the state after k + 1 steps (readers.JaxSPHReader).
    return int(final.stem.split("_")[1]) + 1, read(final).n


def _jaxsph_command(run: PeerRun, env: Env, out_dir: Path) -> list[str]:
    return [env.python, str(JAXSPH_SCRIPT), str(out_dir), *run.args]


def _jaxsph_spec(run: PeerRun, env: Env) -> dict:
    return {"jaxsph_version": env.version, "script": str(JAXSPH_SCRIPT.relative_to(REPO_ROOT)),
            "script_sha256": hashlib.sha256(JAXSPH_SCRIPT.read_bytes()).hexdigest()}


@dataclass(frozen=True)
class PeerCode:
    """What the driver needs of one code: how to find it, run it and read its output."""

    name: str                 # its directory under <results>/peers/
    label: str
    venv: str                 # where `make peers` installs it
    version: Callable[[str], str]                      # interpreter -> version (LookupError)
    command: Callable[[PeerRun, Env, Path], list[str]]
    spec: Callable[[PeerRun, Env], dict]               # what makes a cached run current
    final_output: Callable[[Path], Path]
    wall: Callable[[Path, str], float | None]          # its own solver time (out dir, log)
    steps_and_n: Callable[[Path], tuple[int, int]]
    single_threaded: bool = True  # its runs may share the machine (--jobs at once)


CODES = {c.name: c for c in (
    PeerCode("pysph", "PySPH", ".venv-peers", _pysph_version, _pysph_command, _pysph_spec,
             _final_output, _pysph_wall, _steps_and_n),
    PeerCode("jaxsph", "JAX-SPH", ".venv-peers-jaxsph", _jaxsph_version, _jaxsph_command,
             _jaxsph_spec, _jaxsph_final, _jaxsph_wall, _jaxsph_steps_and_n,
             single_threaded=False),
)}


def _command(run: PeerRun, env: Env, out_dir: Path) -> list[str]:
    return CODES[run.code].command(run, env, out_dir)


def _spec(run: PeerRun, env: Env) -> dict:
    spec = {**asdict(run), **CODES[run.code].spec(run, env),
            "case_file": str(CASE_FILES[run.case].relative_to(REPO_ROOT))}
    return json.loads(json.dumps(spec))  # as DONE reads it back (tuples are lists)


def run_one(run: PeerRun, env: Env, root: Path, log=print) -> dict:
    """Run one peer configuration (or return its score.json if done with the same spec)."""

    code = CODES[run.code]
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
    shown = [("python" if k == 0 else a) for k, a in enumerate(cmd)]
    record = {"code": run.code, "version": env.version, "case": run.case, "scheme": run.scheme,
              "setting": run.setting, "label": run.label, "dt": run.dt,
              "command": " ".join(shown).replace(str(rd) + "/", "")
                                        .replace(str(REPO_ROOT) + "/", ""),
              "total_s": total_s, "returncode": proc.returncode}
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
        record.update(status="failed", reason=" | ".join(tail))
        log(f"[peers] {run.name}: {code.label} failed ({record['reason']})")
    else:
        final = code.final_output(out_dir)
        steps, n = code.steps_and_n(final)
        wall = code.wall(out_dir, proc.stdout + "\n" + proc.stderr)
        (score,) = score_files([final], CASE_FILES[run.case])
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
        wall, steps, n, _ = _pysph_timed(run, env, out_dir)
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


# ---------------------------------------------------------------------------
# Throughput in 2D: PySPH's Kelvin-Helmholtz example beside the suite's
# ---------------------------------------------------------------------------

#: PySPH's 2D figures of issue #15 ("MPM 9-12 us per particle-step at ~41
#: neighbours, GSPH 37-49 us at ~64") are its Kelvin-Helmholtz example: 200^2
#: particles, its Gaussian kernel (support 3h) at h = 1.2 dx (GasDScheme) and
#: 1.5 dx (GSPHScheme), so 40.7 and 63.6 neighbours. Each pair runs that
#: example for KH_TF of simulated time and the suite's Kelvin-Helmholtz preset
#: at the same particle count and the neighbour count PySPH's own output
#: shows, serially, one after the other.
KH_TF = 0.01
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
    base = (Path(root) if root is not None else REPO_ROOT / "results") / PEERS_DIR / "throughput_2d"
    out = {}
    for scheme in KH_SCHEMES:
        if (base / scheme / "DONE").exists():
            out[scheme] = json.loads((base / scheme / "throughput.json").read_text())
    return out


def _pysph_timed(run: PeerRun, env: Env, out_dir: Path) -> tuple[float, int, int, Path]:
    """One PySPH run: (its solver seconds, steps, particles, final output)."""
    proc = subprocess.run(_command(run, env, out_dir), cwd=out_dir.parent, capture_output=True,
                          text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"PySPH failed in a throughput run: {proc.stderr[-300:]}")
    final = _final_output(out_dir)
    steps, n = _steps_and_n(final)
    return _pysph_wall(out_dir), steps, n, final


def run_throughput_2d(env: Env, root: Path, scheme: str, pairs: int = PAIRS,
                      log=print) -> dict:
    """Pair PySPH's Kelvin-Helmholtz example with the suite's at PySPH's own
    neighbour count; cached by its spec, as the Sod pairs are."""
    base = root / PEERS_DIR / "throughput_2d" / scheme
    run = PeerRun("kh", scheme, f"throughput_{scheme}", None, ("--tf", str(KH_TF)))
    variants = KH_VARIANTS[scheme]
    spec = {"scheme": scheme, "tf": KH_TF, "n": KH_N,
            "variants": {k: list(v) for k, v in variants.items()},
            "pairs": pairs, "pysph_version": env.version, "source": io.source_hash()}
    cached = _cached_or_fresh(base, spec)
    if cached is not None:
        return cached
    # A first PySPH run builds its generated code (not timed) and shows the
    # neighbour count the suite is then set to.
    _, _, n_pysph, final = _pysph_timed(run, env, base / "pysph_probe")
    ngb = pysph_neighbours(final)
    shutil.rmtree(base / "pysph_probe")
    sets = {k: (f"particles.n={KH_N}", f"neighbours.{scheme}={ngb['volume']:.4g}",
                f"t_end={KH_TF}", "run.threads=1", "output.snapshots=2", *v)
            for k, v in variants.items()}
    cfgs = {k: config_mod.load(CONFIG_DIR / "kelvin_helmholtz.yaml", list(v))
            for k, v in sets.items()}
    for k in variants:  # compiles (not counted)
        suite_run(cfgs[k], scheme, base / "suite", force=True)
    rows, last = [], {}
    for p in range(pairs):
        wall, steps, n, _ = _pysph_timed(run, env, base / f"pysph_{p}")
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
           "pysph_command": " ".join(["python", *_command(run, env, Path("OUT"))[1:]]),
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
    ap.add_argument("--results", type=Path, default=REPO_ROOT / "results")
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
    ap.add_argument("--pairs", type=int, default=PAIRS, help="throughput pairs (default 3)")
    args = ap.parse_args(argv)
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
    return 0 if all(r["status"] == "done" for r in recs) else 1


if __name__ == "__main__":
    sys.exit(main())
