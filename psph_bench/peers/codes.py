"""The peer codes ``make peers`` runs: how to find each, run it and read its output.

``CODES`` holds one :class:`PeerCode` per code (PySPH 1.0b2's gas-dynamics
examples; JAX-SPH 0.1.0 through ``jaxsph_tgv.py``), :class:`PeerRun` one
configuration of a code, :class:`Env` the interpreter that has it. The
driver (:mod:`psph_bench.peers.driver`) runs and scores configurations; the
paired timings (:mod:`psph_bench.peers.paired`) run PySPH beside the
suite. Both import from here, and this module imports neither.
"""

from __future__ import annotations

import hashlib
import json
import re
import subprocess
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from psph_bench.config import REPO_ROOT
from psph_bench.kernels import V_D
from psph_bench.peers.readers import read
from psph_bench.runner import default_results_root

PEERS_DIR = "peers"


def peers_dir(root: str | Path | None) -> Path:
    """``<root>/peers``; without a root, under the results root of ``psph run``
    and ``psph report`` (the repository's ``results/`` inside it, ``./results``
    elsewhere: docs/cli.md)."""
    return (Path(root) if root is not None else default_results_root()) / PEERS_DIR


#: PySPH's examples, by case.
EXAMPLES = {"sod": "pysph.examples.gas_dynamics.sod_shocktube",
            "blast": "pysph.examples.gas_dynamics.blastwave",
            "kh": "pysph.examples.gas_dynamics.kelvin_helmholtz_instability",
            "noh": "pysph.examples.gas_dynamics.noh",
            "sedov": "pysph.examples.gas_dynamics.sedov",
            # no Gresho example: the KH example's schemes and box, the suite's start
            "gresho": "pysph.examples.gas_dynamics.kelvin_helmholtz_instability",
            # the hydrostatic box's schemes (MPM without viscosity), the suite's start
            "square": "pysph.examples.gas_dynamics.hydrostatic_box",
            # ... and the hydrostatic box itself, as it ships (issue #15's square anchors)
            "box": "pysph.examples.gas_dynamics.hydrostatic_box",
            # its weakly compressible Taylor-Green (Re = 100, c0 = 10 U: the suite's set-up)
            "tg": "pysph.examples.taylor_green"}
#: PySPH's examples that run through a wrapper of ours (the example's set-up
#: at another resolution: its KH example fixes 200^2), by case.
SCRIPT = Path(__file__).with_name("pysph_example.py")
#: ... and the one whose example post-processes with matplotlib, which
#: PySPH's environment lacks: solved as it ships, without that.
SOLVE_ONLY = Path(__file__).with_name("pysph_solve_only.py")
SCRIPTS = {"kh": SCRIPT, "gresho": SCRIPT, "square": SCRIPT, "tg": SOLVE_ONLY}
#: ... and the one that runs ``SCRIPT`` with PySPH's MPM at another
#: kernel_factor (``PeerRun.kernel_factor``).
KERNEL_FACTOR_SCRIPT = Path(__file__).with_name("pysph_kernel_factor.py")
#: The kernel_factor PySPH's KH example gives its MPM (h = K (m/rho)^(1/d)),
#: and those ``make peers`` also runs Gresho 64^2 and KH 100^2 at, to see how
#: far their metrics move with h alone.
PYSPH_KERNEL_FACTOR = 1.2
SCENE_KERNEL_FACTORS = (1.18, 1.19, 1.21, 1.22)


def kernel_factor_setting(setting: str, kernel_factor: float) -> str:
    """The name of ``setting``'s peer run at another kernel_factor: ``<setting>_k<K>``
    (at PySPH's own 1.2, ``setting`` itself). The driver names the runs so and
    the report's h study reads them back by it."""
    return setting if kernel_factor == PYSPH_KERNEL_FACTOR else f"{setting}_k{kernel_factor}"


def pysph_gaussian_neighbours(kernel_factor: float, dim: int) -> float:
    """The suite's neighbour count (n V_d H^d) of PySPH's Gaussian, which
    reaches 3h, at h = kernel_factor times the spacing: 40.7 in 2D at 1.2."""
    return V_D[dim] * (3.0 * kernel_factor) ** dim


#: A PySPH output every this many steps would only cost disk: the final one
#: counts (a run that needs a series, KH's, asks for its own --pfreq).
PFREQ = 10**7
#: JAX-SPH's Taylor--Green set-up, run by JAX-SPH's interpreter (not imported here).
JAXSPH_SCRIPT = Path(__file__).with_name("jaxsph_tgv.py")


@dataclass(frozen=True)
class PeerRun:
    """One peer configuration: a code's own set-up with its scheme and options."""

    case: str                 # sod | blast | noh | sedov | kh | gresho | square | box | tg
    scheme: str               # the example's --scheme (JAX-SPH: its solver)
    setting: str              # directory name: the scheme, and what departs from the example
    dt: float | None          # the fixed time step (None: the code's own)
    args: tuple[str, ...] = ()
    label: str = ""
    code: str = "pysph"
    #: Overrides of the suite's case file whose start the run begins from
    #: (written to ic.npz in the run directory; its args name it): a scene
    #: the code does not ship, Gresho's. Empty: the code's own set-up.
    start: tuple[str, ...] = ()
    #: PySPH's MPM kernel_factor (h over (m/rho)^(1/d)) in place of the one
    #: its example sets, through ``KERNEL_FACTOR_SCRIPT``; None: the example's.
    kernel_factor: float | None = None

    @property
    def name(self) -> str:
        return f"{self.code}/{self.case}/{self.setting}"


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


def pysph_final_output(out_dir: Path) -> Path:
    """PySPH's last dump (``<name>_<iteration>.hdf5`` or ``.npz``)."""
    files = pysph_outputs(out_dir)
    if not files:
        raise RuntimeError(f"PySPH wrote no output in {out_dir}")
    return files[-1]


def pysph_outputs(out_dir: Path) -> list[Path]:
    """Every PySPH dump in ``out_dir``, in iteration order (a series' snapshots)."""
    files = [p for p in out_dir.glob("*_*.*") if p.suffix in (".hdf5", ".npz")
             and re.search(r"_(\d+)$", p.stem)]
    return sorted(files, key=lambda p: int(re.search(r"_(\d+)$", p.stem).group(1)))


def pysph_wall(out_dir: Path, log: str = "") -> float | None:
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


def pysph_steps_and_n(final: Path) -> tuple[int, int]:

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


def _example_args(run: PeerRun, out_dir: Path) -> list[str]:
    """The example's own options: scheme, output directory, dump cadence, the run's args."""
    return ["--scheme", run.scheme, "-d", str(out_dir), "--pfreq", str(PFREQ), *run.args]


def _pysph_command(run: PeerRun, env: Env, out_dir: Path) -> list[str]:
    if run.case not in SCRIPTS:
        return pysph_shipped_command(run, env, out_dir)
    script = [str(SCRIPTS[run.case])]
    if run.kernel_factor is not None:
        if SCRIPTS[run.case] != SCRIPT:
            raise ValueError(f"{run.name}: a kernel_factor needs {SCRIPT.name}")
        script = [str(KERNEL_FACTOR_SCRIPT), "--kernel-factor", repr(run.kernel_factor)]
    return [env.python, *script, "--example", EXAMPLES[run.case], *_example_args(run, out_dir)]


def pysph_shipped_command(run: PeerRun, env: Env, out_dir: Path) -> list[str]:
    """PySPH's example of ``run.case`` as it ships (``python -m``), never
    through the suite's wrapper script (``SCRIPTS``): what the paired timings
    run, at the example's own resolution."""
    return [env.python, "-m", EXAMPLES[run.case], *_example_args(run, out_dir)]


def _pysph_spec(run: PeerRun, env: Env) -> dict:
    spec = {"pysph_version": env.version, "example": EXAMPLES[run.case]}
    if run.case in SCRIPTS:
        spec["script_sha256"] = hashlib.sha256(SCRIPTS[run.case].read_bytes()).hexdigest()
    if run.kernel_factor is not None:
        spec["kernel_factor_script_sha256"] = hashlib.sha256(
            KERNEL_FACTOR_SCRIPT.read_bytes()).hexdigest()
    return spec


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
    #: Every output of a run in time order (a series scored as one, KH's);
    #: None: the code writes only what final_output finds.
    outputs: Callable[[Path], list[Path]] | None = None


CODES = {c.name: c for c in (
    PeerCode("pysph", "PySPH", ".venv-peers", _pysph_version, _pysph_command, _pysph_spec,
             pysph_final_output, pysph_wall, pysph_steps_and_n, outputs=pysph_outputs),
    PeerCode("jaxsph", "JAX-SPH", ".venv-peers-jaxsph", _jaxsph_version, _jaxsph_command,
             _jaxsph_spec, _jaxsph_final, _jaxsph_wall, _jaxsph_steps_and_n,
             single_threaded=False),
)}


def command(run: PeerRun, env: Env, out_dir: Path) -> list[str]:
    """The command line that runs ``run`` with its code, writing into ``out_dir``."""
    return CODES[run.code].command(run, env, out_dir)
