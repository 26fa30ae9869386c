"""Readers of other codes' snapshots: one small interface, one registry.

Each reader answers ``can_read(path)`` cheaply (a look at the file's layout,
never a full read) and ``read(path) -> Snapshot``. :func:`read` tries the
registered readers in order and turns every problem into a
:class:`~psph_bench.config.ConfigError` (the CLI's exit 2) naming the file.

Readers
-------
``psph``         the suite's own snapshots (``/Header/Code = "psph"``)
``swift``        SWIFT snapshots, through swiftsimio (1D, 2D, 3D)
``pysph-hdf5``   PySPH's HDF5 dumps, read with h5py (PySPH not needed)
``pysph-npz``    PySPH's npz dumps (version 2, as ``pysph.solver.utils.load``
                 reads them; the npz holds pickled dicts of numpy arrays, so
                 only score npz files you trust)
``jaxsph``       JAX-SPH 0.1.0's ``traj_<k>.h5`` states, with the run's
                 ``config.yaml`` beside them for the time and the kernel

Conventions of :class:`Snapshot`: ``h`` is the code's own smoothing length
and ``kernel_gamma`` its ratio to the kernel's support radius, so
``H = kernel_gamma * h`` is the suite's H (docs/metrics.md uses the largest
H for the precursor's wall strips and the entropy bands). ``u`` is the
specific internal energy (SWIFT's and PySPH's ``e``); ``vel`` the velocity.
"""

from __future__ import annotations

import re
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np

from psph_bench import io
from psph_bench.config import ConfigError

#: SWIFT's cubic-spline kernel gamma (H / h) by dimension, used when a SWIFT
#: snapshot does not state ``/HydroScheme/Kernel gamma``.
SWIFT_CUBIC_GAMMA = {1: 1.732051, 2: 1.778002, 3: 1.825742}
#: PySPH's kernels and their support in units of h (``radius_scale``).
PYSPH_RADIUS_SCALE = {"CubicSpline": 2.0, "WendlandQuintic": 2.0, "WendlandQuinticC2": 2.0,
                      "WendlandQuinticC4": 2.0, "WendlandQuinticC6": 2.0,
                      "WendlandQuinticC2_1D": 2.0, "WendlandQuinticC4_1D": 2.0,
                      "WendlandQuinticC6_1D": 2.0, "Gaussian": 3.0, "QuinticSpline": 3.0,
                      "SuperGaussian": 3.0}
#: The kernel of PySPH's gas-dynamics schemes (GasDScheme and GSPHScheme
#: default to Gaussian), assumed when the run's .info file does not say.
PYSPH_DEFAULT_KERNEL = "Gaussian"


@dataclass
class Snapshot:
    """One state of one code's particles (code units)."""

    time: float
    dim: int
    pos: np.ndarray            # (N, dim)
    vel: np.ndarray            # (N, dim)
    rho: np.ndarray | None     # (N,) density; None: the file has none
    p: np.ndarray | None       # (N,) pressure; None: derive from rho, u and the case's gamma
    u: np.ndarray | None       # (N,) specific internal energy; None: derive from p
    m: np.ndarray              # (N,) masses
    h: np.ndarray              # (N,) the code's smoothing length
    kernel_gamma: float        # support radius H / h
    H: np.ndarray              # (N,) kernel support radius (the suite's H)
    box: tuple[np.ndarray, np.ndarray] | None  # (lo, hi), each (dim,); None: not stated
    code: str                  # the code that wrote it, as the file says
    reader: str = ""
    notes: list[str] = field(default_factory=list)

    @property
    def n(self) -> int:
        return int(self.pos.shape[0])



class Reader(Protocol):
    name: str

    def can_read(self, path: Path) -> bool: ...

    def read(self, path: Path) -> Snapshot: ...


def _is_hdf5(path: Path) -> bool:
    import h5py

    try:
        return bool(h5py.is_hdf5(path))
    except OSError:
        return False


def _h5_attr(attrs, name, default=None):
    if name not in attrs:
        return default
    v = attrs[name]
    if isinstance(v, (bytes, np.bytes_)):
        return v.decode("utf-8", "replace")
    a = np.asarray(v)
    if a.dtype.kind == "S":
        return a.ravel()[0].decode("utf-8", "replace")
    return a.ravel()[0].item() if a.size else default


def _h5_code(path: Path) -> str | None:
    import h5py

    with h5py.File(path, "r") as f:
        if "Header" not in f or "PartType0" not in f:
            return None
        return str(_h5_attr(f["Header"].attrs, "Code", ""))


class SuiteReader:
    """The suite's own snapshots (io.write_snapshot; SWIFT layout, Code "psph")."""

    name = "psph"

    def can_read(self, path: Path) -> bool:
        return _is_hdf5(path) and _h5_code(path) == "psph"

    def read(self, path: Path) -> Snapshot:
        import h5py


        with h5py.File(path, "r") as f:
            g = f["PartType0"]
            missing = [k for k in ("Coordinates", "Masses", "SmoothingLengths") if k not in g]
            if missing:
                raise ConfigError(str(path), None, f"snapshot has no {missing[0]}")
            has_rho = "Densities" in g
        if not has_rho:
            raise ConfigError(str(path), None, "snapshot has no densities (PartType0/Densities)")
        s = io.read_snapshot(path)
        gamma_k = float(s["hydro"]["Kernel gamma"])
        return Snapshot(time=s["time"], dim=s["dim"], pos=s["x"], vel=s["v"], rho=s["rho"],
                        p=s["P"], u=s["e"], m=s["m"], h=s["H"] / gamma_k, kernel_gamma=gamma_k, H=s["H"],
                        box=(s["box_lo"], s["box_hi"]), code="psph", reader=self.name)


class SwiftReader:
    """SWIFT snapshots (or any file in SWIFT's layout) through swiftsimio."""

    name = "swift"

    def can_read(self, path: Path) -> bool:
        return _is_hdf5(path) and _h5_code(path) not in (None, "psph")

    def read(self, path: Path) -> Snapshot:
        try:
            import swiftsimio
        except ImportError:
            raise ConfigError(str(path), None, "a SWIFT snapshot: reading it needs swiftsimio "
                              "(pip install swiftsimio)") from None
        try:
            data = swiftsimio.load(str(path))
            meta = data.metadata
            dim = int(np.asarray(meta.dimension).ravel()[0])
            gas = data.gas
            props = getattr(meta, "gas_properties", None)
            names = set(getattr(props, "field_names", []) or [])
        except Exception as exc:  # swiftsimio's own complaint, in one line
            raise ConfigError(str(path), None,
                              f"swiftsimio cannot open it: {type(exc).__name__}: {exc}") from None

        def get(name: str):
            if names and name not in names:
                return None
            try:
                return np.asarray(getattr(gas, name).value, dtype=np.float64)
            except (AttributeError, KeyError, OSError):
                return None

        pos, m, h = get("coordinates"), get("masses"), get("smoothing_lengths")
        for arr, label in ((pos, "Coordinates"), (m, "Masses"), (h, "SmoothingLengths")):
            if arr is None:
                raise ConfigError(str(path), None, f"SWIFT snapshot has no PartType0/{label}")
        rho = get("densities")
        if rho is None:
            raise ConfigError(str(path), None,
                              "snapshot has no densities (PartType0/Densities): an initial-"
                              "conditions file, or a run that did not write them")
        vel = get("velocities")
        vel = np.zeros_like(pos) if vel is None else vel
        hydro = dict(meta.hydro_scheme or {}) if hasattr(meta, "hydro_scheme") else {}
        gk = hydro.get("Kernel gamma")
        notes = []
        if gk is None:
            gk = SWIFT_CUBIC_GAMMA.get(dim, 2.0)
            notes.append(f"no Kernel gamma in /HydroScheme: SWIFT's cubic spline {gk} assumed")
        boxsize = np.asarray(meta.boxsize.value, dtype=np.float64).ravel()
        box = (np.zeros(dim), boxsize[:dim].copy())
        return Snapshot(
            time=float(np.asarray(meta.time.value).ravel()[0]), dim=dim,
            pos=pos[:, :dim].copy(), vel=vel[:, :dim].copy(), rho=rho,
            p=get("pressures"), u=get("internal_energies"), m=m, h=h,
            kernel_gamma=float(np.asarray(gk).ravel()[0]),
            H=float(np.asarray(gk).ravel()[0]) * h, box=box,
            code=_swift_code(path),
            reader=self.name, notes=notes)


def _swift_code(path: Path) -> str:
    """The code that wrote a SWIFT-layout file: /Code "Code", else /Header "Code"."""
    import h5py

    with h5py.File(path, "r") as f:
        if "Code" in f and "Code" in f["Code"].attrs:
            return str(_h5_attr(f["Code"].attrs, "Code"))
        return str(_h5_attr(f["Header"].attrs, "Code", "") or "SWIFT")


def _pysph_dim(arrays: dict) -> int:
    """PySPH does not store the dimension: the highest axis along which the
    particles are spread (y, z all equal: 1D)."""
    dim = 1
    for k, axis in ((2, "y"), (3, "z")):
        a = arrays.get(axis)
        if a is not None and a.size and float(np.ptp(a)) > 0.0:
            dim = k
    return dim


def _pysph_kernel(path: Path) -> tuple[str, bool]:
    """The run's kernel from the .info file PySPH writes beside its output
    (its command-line ``--kernel``), else PySPH's gas-dynamics default."""
    import json

    for info in sorted(path.parent.glob("*.info")):
        try:
            args = json.loads(info.read_text()).get("args", [])
        except (OSError, ValueError, AttributeError):
            continue
        if isinstance(args, list) and "--kernel" in args:
            i = args.index("--kernel")
            if i + 1 < len(args):
                return str(args[i + 1]), True
        return PYSPH_DEFAULT_KERNEL, True
    return PYSPH_DEFAULT_KERNEL, False


def _pysph_snapshot(path: Path, arrays: dict, solver_data: dict, reader: str,
                    array_name: str) -> Snapshot:
    if "x" not in arrays or "m" not in arrays or "h" not in arrays:
        raise ConfigError(str(path), None, f"PySPH array '{array_name}' lacks x, m or h")
    if arrays.get("rho") is None or not arrays["rho"].size:
        raise ConfigError(str(path), None, f"snapshot has no densities (PySPH array "
                          f"'{array_name}' has no rho)")
    dim = _pysph_dim(arrays)
    axes = ("x", "y", "z")[:dim]
    vaxes = ("u", "v", "w")[:dim]
    n = arrays["x"].size
    pos = np.stack([arrays[a] for a in axes], axis=1).astype(np.float64)
    vel = np.stack([arrays.get(a, np.zeros(n)) for a in vaxes], axis=1).astype(np.float64)
    kernel, stated = _pysph_kernel(path)
    scale = PYSPH_RADIUS_SCALE.get(kernel.split("(")[0], 2.0)
    notes = [] if stated else [f"kernel not recorded: PySPH's gas-dynamics {kernel} assumed "
                               f"(support {scale:g} h)"]
    if "t" not in solver_data:
        raise ConfigError(str(path), None, "PySPH output has no solver time t")

    def f64(k):
        a = arrays.get(k)
        return None if a is None or not a.size else np.asarray(a, dtype=np.float64)

    return Snapshot(time=float(np.asarray(solver_data["t"]).ravel()[0]), dim=dim, pos=pos,
                    vel=vel, rho=f64("rho"), p=f64("p"), u=f64("e"), m=f64("m"), h=f64("h"),
                    kernel_gamma=scale, H=scale * f64("h"), box=None, code="PySPH", reader=reader, notes=notes)


def _fluid_name(names, path: Path) -> str:
    names = list(names)
    if "fluid" in names:
        return "fluid"
    if len(names) == 1:
        return names[0]
    raise ConfigError(str(path), None, f"PySPH output holds arrays {names}: none is named "
                      "'fluid', so which to score is ambiguous")


class PySPHHDF5Reader:
    """PySPH's HDF5 output (``/particles/<array>/arrays/<prop>``, ``/solver_data``)."""

    name = "pysph-hdf5"

    def can_read(self, path: Path) -> bool:
        if not _is_hdf5(path):
            return False
        import h5py

        with h5py.File(path, "r") as f:
            return "particles" in f and "solver_data" in f

    def read(self, path: Path) -> Snapshot:
        import h5py

        with h5py.File(path, "r") as f:
            name = _fluid_name(f["particles"].keys(), path)
            grp = f["particles"][name]["arrays"]
            arrays = {}
            for prop, ds in grp.items():
                stored = ds.attrs.get("stored", True)
                if bool(np.asarray(stored).ravel()[0]) and int(ds.attrs.get("stride", 1)) == 1:
                    arrays[str(prop)] = ds[()]
            solver_data = {str(k): v for k, v in f["solver_data"].attrs.items()}
        return _pysph_snapshot(path, arrays, solver_data, self.name, name)


class PySPHNpzReader:
    """PySPH's npz output (format version 2: pickled ``particles`` and ``solver_data``)."""

    name = "pysph-npz"

    def can_read(self, path: Path) -> bool:
        if not zipfile.is_zipfile(path):
            return False
        with zipfile.ZipFile(path) as z:
            names = set(z.namelist())
        return {"version.npy", "particles.npy", "solver_data.npy"} <= names

    def read(self, path: Path) -> Snapshot:
        with np.load(path, allow_pickle=True, encoding="bytes") as data:
            version = int(data["version"])
            if version != 2:
                raise ConfigError(str(path), None, f"PySPH npz format version {version} "
                                  "(this reader knows version 2)")
            particles = _decode(data["particles"].reshape(1)[0])
            solver_data = _decode(data["solver_data"].reshape(1)[0])
        name = _fluid_name(particles.keys(), path)
        arrays = {str(k): np.asarray(v) for k, v in particles[name].get("arrays", {}).items()}
        return _pysph_snapshot(path, arrays, solver_data, self.name, name)


#: JAX-SPH 0.1.0's kernels: (support in units of h, h in units of dx), as its
#: solver builds them (jax_sph/solver.py: the Wendland kernels at h = 1.3 dx).
JAXSPH_KERNELS = {"CSK": (2.0, 1.0), "QSK": (3.0, 1.0), "WC2K": (2.0, 1.3),
                  "WC4K": (2.0, 1.3), "WC6K": (2.0, 1.3), "GK": (3.0, 1.0), "SGK": (3.0, 1.0)}
#: The fields every JAX-SPH state file holds (jax_sph/case_setup.py's state).
JAXSPH_FIELDS = {"r", "u", "rho", "p", "mass", "tag"}


class JaxSPHReader:
    """JAX-SPH's state files: one dataset per field at the file's root.

    A state file holds no time: JAX-SPH 0.1.0's loop writes ``traj_<k>.h5``
    after k + 1 steps of the fixed ``solver.dt`` its ``config.yaml`` (written
    beside the files) states, so t = (k + 1) dt. Only fluid particles (tag
    0) are read; the pressure is JAX-SPH's equation-of-state pressure (Tait,
    relative to its background), so no internal energy is derived from it.
    """

    name = "jaxsph"

    def can_read(self, path: Path) -> bool:
        if not _is_hdf5(path):
            return False
        import h5py

        with h5py.File(path, "r") as f:
            return JAXSPH_FIELDS <= set(f.keys()) and "Header" not in f

    def read(self, path: Path) -> Snapshot:
        import h5py
        import yaml

        m = re.fullmatch(r"traj_(\d+)\.h5", path.name)
        cfg_file = path.parent / "config.yaml"
        if m is None or not cfg_file.exists():
            raise ConfigError(str(path), None, "a JAX-SPH state, but its time is unknown: "
                              "the reader needs the name traj_<step>.h5 and the run's "
                              "config.yaml beside it")
        cfg = yaml.safe_load(cfg_file.read_text())
        dim = int(cfg["case"]["dim"])
        dt, dx = float(cfg["solver"]["dt"]), float(cfg["case"]["dx"])
        kernel = str(cfg["kernel"]["name"])
        if kernel not in JAXSPH_KERNELS:
            raise ConfigError(str(path), None, f"JAX-SPH kernel {kernel!r} unknown to the "
                              f"reader (known: {', '.join(JAXSPH_KERNELS)})")
        support, h_dx = JAXSPH_KERNELS[kernel]
        with h5py.File(path, "r") as f:
            fluid = np.asarray(f["tag"][()]) == 0
            arr = {k: np.asarray(f[k][()], dtype=float)[fluid] for k in ("r", "u", "rho", "p",
                                                                          "mass")}
        n = int(fluid.sum())
        h = np.full(n, h_dx * dx)
        bounds = np.asarray(cfg["case"].get("bounds") or [], dtype=float)
        box = (bounds[:dim, 0], bounds[:dim, 1]) if bounds.shape[:1] and bounds.ndim == 2 else None
        return Snapshot(time=(int(m.group(1)) + 1) * dt, dim=dim, pos=arr["r"][:, :dim],
                        vel=arr["u"][:, :dim], rho=arr["rho"], p=arr["p"], u=None,
                        m=arr["mass"], h=h, kernel_gamma=support, H=support * h, box=box,
                        code=f"JAX-SPH ({cfg['solver']['name']}, tvf {cfg['solver']['tvf']})",
                        notes=[f"time (k + 1) dt from {cfg_file.name} (JAX-SPH 0.1.0 writes "
                               "traj_<k> after k + 1 steps)"])


def _decode(obj):
    """Keys written by Python 2 come back as bytes (pysph.solver.output does the same)."""
    if isinstance(obj, dict):
        return {(k.decode() if isinstance(k, bytes) else k): _decode(v) for k, v in obj.items()}
    return obj


#: Every reader, tried in this order (the suite's before SWIFT's: both are SWIFT layout).
READERS: dict[str, Reader] = {r.name: r for r in (SuiteReader(), SwiftReader(),
                                                   PySPHHDF5Reader(), PySPHNpzReader(),
                                                   JaxSPHReader())}


def read(path: str | Path) -> Snapshot:
    """The snapshot at ``path``, by the first reader that knows its layout."""
    p = Path(path)
    if not p.exists():
        raise ConfigError(str(p), None, "file not found")
    if p.is_dir():
        raise ConfigError(str(p), None, "is a directory, not a snapshot file")
    try:
        with p.open("rb") as fh:
            head = fh.read(8)
    except OSError as exc:
        raise ConfigError(str(p), None, f"cannot read: {exc.strerror}") from None
    if not (head.startswith(b"\x89HDF") or head.startswith(b"PK")):
        kind = "an empty file" if not head else "neither HDF5 nor npz"
        raise ConfigError(str(p), None, f"not a snapshot: {kind} (readers: "
                          f"{', '.join(READERS)})")
    for reader in READERS.values():
        try:
            ok = reader.can_read(p)
        except (OSError, zipfile.BadZipFile, KeyError, ValueError):
            ok = False
        if ok:
            try:
                snap = reader.read(p)
            except ConfigError:
                raise
            except (OSError, KeyError, ValueError, zipfile.BadZipFile) as exc:
                raise ConfigError(str(p), None, f"the {reader.name} reader failed: "
                                  f"{type(exc).__name__}: {exc}") from None
            snap.reader = reader.name
            return snap
    raise ConfigError(str(p), None, "no reader knows this file's layout (readers: "
                      f"{', '.join(READERS)}: the suite's snapshots, SWIFT snapshots, "
                      "PySPH hdf5/npz output, JAX-SPH states)")
