"""Snapshots: the suite's own HDF5 reading and writing, through h5py (the peers
readers in ``psph_bench.peers`` read other codes' files with it too).

Snapshots follow SWIFT's HDF5 layout (docs/outputs.md, "Snapshots")
closely enough that ``swiftsimio.load(path)`` opens every snapshot the suite
writes, 1D and 2D included, while ``/Header/Code`` says ``psph``: the file
follows SWIFT's conventions without pretending to be SWIFT.

Conventions
-----------
* Code units throughout, and every problem is scale-free: the numbers are
  dimensionless code units. SWIFT's ``/Units`` group can only state
  conversion factors to cgs, and swiftsimio turns each into a cgs unit (it
  reads every attribute of the group, so no marker can go there; zero unit
  exponents on the fields would make them dimensionless while ``BoxSize``,
  read with the length unit, stays in cm, so coordinates and box would no
  longer mix). So every ``/Units`` factor is 1: swiftsimio, yt and sarracen
  keep the values unchanged and label them g, cm, s and their products,
  labels that name the dimension (mass, length, time), not a physical scale.
  How to read them: take the numbers (swiftsimio:
  ``data.gas.densities.to_value()``; yt: ``ds.r["gas", "density"].d``) as
  code units. Each snapshot says so in its ``/psph`` attribute ``units``
  (:data:`UNITS_NOTE`).
* ``SmoothingLengths`` holds SWIFT's h = H / gamma_K; the support radius H
  used by the schemes is recovered with ``/HydroScheme`` ``Kernel gamma``.
* ``Coordinates`` and ``Velocities`` are (N, 3) in every dimension; the
  unused components are 0.
* The domain is [box_lo, box_hi).  SWIFT boxes start at the origin, so
  ``/Header/BoxSize`` holds the extent box_hi - box_lo (unused dimensions
  1), the coordinates are stored unshifted (a shock tube on [-0.5, 0.5]
  keeps its negative x), and the lower corner is stored in the extra header
  attribute ``/Header/BoxOffset`` (3 components, unused dimensions 0), which
  swiftsimio ignores.  A reader that assumes SWIFT's [0, BoxSize) domain
  (yt) must add BoxOffset to its domain edges.
* Attribute quirks that SWIFT readers rely on: strings are fixed-length
  bytes (``np.bytes_``); numbers are length-1 arrays, never scalars; nested
  dictionaries are flattened with ":" (``section:key``); None is written as
  the string ``"none"`` (and read back as None by :func:`read_snapshot`).
* Every dataset carries ``Description`` and SWIFT's unit metadata (unit
  exponents, CGS conversion factors, a/h-scale exponents, compression and
  comoving flags).  The run is not cosmological (scale factor 1, redshift 0);
  the a-scale exponent of each field equals its length exponent, as for
  SWIFT's comoving quantities, so arithmetic between a field and the
  (comoving) box size stays consistent in swiftsimio, and every value is
  also the physical one since a = 1.  Densities and pressures carry the
  dimension's exponents (rho ~ M L^-d, P ~ M L^(2-d) t^-2).
* Datasets are chunked and filtered with shuffle + gzip + fletcher32.
* Every file is written to a hidden temporary name in its destination
  directory, flushed, fsync'ed and renamed into place with ``os.replace``,
  so an interrupted write never leaves a file that looks whole.
"""

from __future__ import annotations

import datetime
import os
import platform
from collections.abc import Mapping
from importlib import metadata
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from psph_bench.io.atomic import atomic_path
from psph_bench.io.version import code_version, git_info, package_version

# ---------------------------------------------------------------------------
# Attribute conversion
# ---------------------------------------------------------------------------


def flatten(d: Mapping[str, Any], sep: str = ":", private: bool = True,
            prefix: str = "") -> dict[str, Any]:
    """Flatten nested mappings, joining keys with ``sep`` (SWIFT's ``section:key``).

    The suite's one flattener (snapshot attributes, the resolved configuration,
    ``psph plot``'s titles). ``private=False`` drops keys starting with "_" at
    every level (the configuration's ``_name``, ``_source``).
    """
    out: dict[str, Any] = {}
    for key, value in d.items():
        key = str(key)
        if not private and key.startswith("_"):
            continue
        name = f"{prefix}{sep}{key}" if prefix else key
        if isinstance(value, Mapping):
            out.update(flatten(value, sep, private, name))
        else:
            out[name] = value
    return out


def _bytes(s: str) -> np.bytes_:
    return np.bytes_(s.encode("utf-8"))


def _attr_value(value: Any) -> Any:
    """Convert a Python value to the HDF5 attribute form SWIFT readers expect."""
    if value is None:
        return _bytes("none")
    if isinstance(value, (str, bytes, np.str_, np.bytes_)):
        return _bytes(value.decode("utf-8") if isinstance(value, bytes) else str(value))
    if isinstance(value, (Path, os.PathLike)):
        return _bytes(os.fspath(value))
    if isinstance(value, (bool, np.bool_)):
        return np.array([bool(value)])
    if isinstance(value, (int, np.integer)):
        return np.array([value], dtype=np.int64)
    if isinstance(value, (float, np.floating)):
        return np.array([value], dtype=np.float64)
    arr = np.asarray(value)
    if arr.dtype.kind in "US" or (
        arr.dtype == object and all(isinstance(v, (str, bytes)) for v in arr.ravel())
    ):
        items = [v.decode("utf-8") if isinstance(v, bytes) else str(v) for v in arr.ravel()]
        return np.array([s.encode("utf-8") for s in items], dtype=np.bytes_).reshape(arr.shape)
    if arr.dtype.kind in "biuf":
        return np.atleast_1d(arr)
    # Anything else (mixed lists, objects): keep a readable record of it.
    return _bytes(repr(value))


def _write_attrs(obj: h5py.HLObject, attrs: Mapping[str, Any]) -> None:
    for name, value in flatten(attrs).items():
        obj.attrs.create(name, _attr_value(value))


def _read_attr(value: Any) -> Any:
    """Inverse of :func:`_attr_value`: bytes -> str ("none" -> None), length-1 -> scalar."""
    if isinstance(value, (bytes, np.bytes_)):
        s = value.decode("utf-8")
        return None if s == "none" else s
    if isinstance(value, str):
        return None if value == "none" else value
    if isinstance(value, np.ndarray):
        if value.dtype.kind == "S":
            decoded = np.char.decode(value, "utf-8")
            return decoded.tolist() if value.size != 1 else str(decoded.ravel()[0])
        if value.shape == (1,):
            return value[0].item()
        return value
    if isinstance(value, np.generic):
        return value.item()
    return value


def _read_attrs(obj: h5py.HLObject) -> dict[str, Any]:
    return {name: _read_attr(value) for name, value in obj.attrs.items()}


# ---------------------------------------------------------------------------
# Snapshot layout
# ---------------------------------------------------------------------------

_UNIT_NAMES = (
    "Unit mass in cgs (U_M)",
    "Unit length in cgs (U_L)",
    "Unit time in cgs (U_t)",
    "Unit current in cgs (U_I)",
    "Unit temperature in cgs (U_T)",
)
_CGS_SYMBOLS = {"M": "g", "L": "cm", "t": "s"}
#: What the ``/Units`` factors of 1 mean (written to ``/psph`` as ``units``).
UNITS_NOTE = ("dimensionless code units (every problem is scale-free): the /Units factors are "
              "1, so SWIFT readers keep the values and label them g, cm, s; those labels name "
              "the dimension only. Read the numbers (swiftsimio: .to_value()) in code units.")
_N_TYPES = 6  # particle types in NumPart_* and MassTable (docs/outputs.md)
_COMPRESSION = {"compression": "gzip", "compression_opts": 4, "shuffle": True, "fletcher32": True}
_STANDARD_FIELDS = (
    "Coordinates",
    "Velocities",
    "Masses",
    "SmoothingLengths",
    "InternalEnergies",
    "Densities",
    "Pressures",
    "ParticleIDs",
)


def snapshot_name(index: int) -> str:
    """File name of snapshot number ``index``: ``"snapshot_%04d.hdf5"``."""
    return f"snapshot_{index:04d}.hdf5"


def _unit_expression(exps: Mapping[str, float]) -> str:
    """SWIFT's 'Expression for physical CGS units', e.g. ``"U_M U_L^-3  [ g cm^-3 ]"``."""

    def power(sym: str, p: float) -> str:
        p = int(p) if float(p).is_integer() else p
        return sym if p == 1 else f"{sym}^{p}"

    used = [(k, p) for k, p in exps.items() if p != 0]
    if not used:
        return "[ - ] "
    code = " ".join(power(f"U_{k}", p) for k, p in used)
    cgs = " ".join(power(_CGS_SYMBOLS[k], p) for k, p in used)
    return f"{code}  [ {cgs} ]"


def _dataset_attrs(description: str, exps: Mapping[str, float]) -> dict[str, Any]:
    """SWIFT's per-dataset metadata for a field with unit exponents ``exps`` (M, L, t)."""
    m, length, t = (float(exps.get(k, 0.0)) for k in ("M", "L", "t"))
    one = np.array([1.0])
    return {
        "Description": _bytes(description),
        "U_M exponent": np.array([m]),
        "U_L exponent": np.array([length]),
        "U_t exponent": np.array([t]),
        "U_I exponent": np.array([0.0]),
        "U_T exponent": np.array([0.0]),
        "h-scale exponent": np.array([0.0]),
        "a-scale exponent": np.array([length]),
        "Expression for physical CGS units": _bytes(
            _unit_expression({"M": m, "L": length, "t": t})
        ),
        "Conversion factor to CGS (not including cosmological corrections)": one,
        "Conversion factor to physical CGS (including cosmological corrections)": one,
        "Lossy compression filter": _bytes("None"),
        "Is Compressed": np.True_,
        "Value stored as physical": np.array([0], dtype=np.int32),
        "Property can be converted to comoving": np.array([1], dtype=np.int32),
    }


def _create_dataset(
    group: h5py.Group, name: str, data: np.ndarray, description: str, exps: Mapping[str, float]
) -> None:
    data = np.ascontiguousarray(data)
    # HDF5 cannot chunk an empty dataset; an empty one needs no filters anyway.
    filters = _COMPRESSION if data.size else {}
    dset = group.create_dataset(name, data=data, chunks=True if data.size else None, **filters)
    for key, value in _dataset_attrs(description, exps).items():
        dset.attrs.create(key, value)


def _pad3(a: np.ndarray, fill: float) -> np.ndarray:
    out = np.full(3, fill, dtype=np.float64)
    out[: a.size] = a
    return out


def _code_attrs() -> dict[str, Any]:
    def version_of(dist: str) -> str:
        try:
            return metadata.version(dist)
        except metadata.PackageNotFoundError:
            return "not installed"

    info = git_info() or {}
    return {
        "Code": "psph",
        "Code Version": code_version(),
        "Package version": package_version(),
        "Git Revision": info.get("rev", "unknown") + ("-dirty" if info.get("dirty") == "1" else ""),
        "Git Branch": info.get("branch", "unknown"),
        "Git Date": info.get("date", "unknown"),
        "Python version": platform.python_version(),
        "numpy version": np.__version__,
        "numba version": version_of("numba"),
        "h5py version": h5py.__version__,
        "HDF5 library version": h5py.version.hdf5_version,
    }


def _write_header(
    f: h5py.File,
    *,
    n: int,
    dim: int,
    box_lo: np.ndarray,
    box_hi: np.ndarray,
    time: float,
    run_name: str,
) -> None:
    num_part = np.zeros(_N_TYPES, dtype=np.int64)
    num_part[0] = n
    now = datetime.datetime.now(datetime.timezone.utc)
    header = {
        "BoxSize": _pad3(box_hi - box_lo, 1.0),
        "BoxOffset": _pad3(box_lo, 0.0),
        "Time": np.array([float(time)]),
        "Dimension": np.array([dim], dtype=np.int32),
        "NumPart_Total": num_part,
        "NumPart_ThisFile": num_part.copy(),
        "NumPart_Total_HighWord": np.zeros(_N_TYPES, dtype=np.uint32),
        "MassTable": np.zeros(_N_TYPES, dtype=np.float64),
        "Flag_Entropy_ICs": np.zeros(_N_TYPES, dtype=np.int32),
        "NumFilesPerSnapshot": np.array([1], dtype=np.int32),
        "ThisFile": np.array([0], dtype=np.int32),
        "Scale-factor": np.array([1.0]),
        "Redshift": np.array([0.0]),
        "Code": _bytes("psph"),
        "RunName": _bytes(run_name),
        # SWIFT's format, which swiftsimio parses: "%H:%M:%S %Y-%m-%d %Z".
        "SnapshotDate": _bytes(now.strftime("%H:%M:%S %Y-%m-%d %Z")),
        "OutputType": _bytes("FullVolume"),
    }
    g = f.create_group("Header")
    for key, value in header.items():
        g.attrs.create(key, value)


def _write_metadata_groups(
    f: h5py.File,
    *,
    dim: int,
    periodic: bool,
    kernel_name: str,
    kernel_gamma: float,
    n_ngb_target: float,
    eta: float,
    cfl: float,
    scheme_name: str,
    scheme_params: Mapping[str, Any],
    config_flat: Mapping[str, Any],
    run_attrs: Mapping[str, Any],
) -> None:
    units = f.create_group("Units")
    internal = f.create_group("InternalCodeUnits")
    for name in _UNIT_NAMES:  # code units: all factors 1 (nothing else: swiftsimio reads every key)
        units.attrs.create(name, np.array([1.0]))
        internal.attrs.create(name, np.array([1.0]))

    _write_attrs(f.create_group("Code"), _code_attrs())

    hydro = {
        "Scheme": scheme_name,
        "Kernel function": kernel_name,
        "Kernel target N_ngb": float(n_ngb_target),
        "Kernel eta": float(eta),
        "Kernel gamma": float(kernel_gamma),
        "Smoothing length convention": (
            "SmoothingLengths holds SWIFT's h = H / gamma_K, where H is the kernel's "
            "support radius (W = 0 for r >= H) and gamma_K = 'Kernel gamma' "
            "(Dehnen & Aly 2012); the support radius is H = gamma_K * h"
        ),
        "CFL parameter": float(cfl),
        "Dimension": int(dim),
    }
    hydro_group = f.create_group("HydroScheme")
    _write_attrs(hydro_group, hydro)
    # Scheme parameters beside the fixed keys; a clash must not overwrite them.
    for key, value in flatten(scheme_params).items():
        if key in hydro:
            raise ValueError(f"scheme parameter {key!r} clashes with a /HydroScheme key")
        hydro_group.attrs.create(key, _attr_value(value))

    _write_attrs(f.create_group("Parameters"), config_flat)
    # Groups that SWIFT always writes and that readers (yt's SWIFT frontend) open.
    _write_attrs(f.create_group("Cosmology"), {"Cosmological run": 0})
    _write_attrs(
        f.create_group("Policy"),
        {"cosmological integration": 0, "hydro": 1, "self gravity": 0, "external gravity": 0},
    )
    _write_attrs(f.create_group("RuntimePars"), {"PeriodicBoundariesOn": int(bool(periodic))})
    f.create_group("SubgridScheme")

    _write_attrs(f.create_group("psph"), {"units": UNITS_NOTE, **dict(run_attrs)})


def _write_particle_group(f: h5py.File, fields: list[tuple[str, np.ndarray, str, dict]]) -> None:
    g = f.create_group("PartType0")
    for name, data, description, exps in fields:
        _create_dataset(g, name, data, description, exps)


def _as_2d(a: Any, n: int, dim: int, name: str) -> np.ndarray:
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim == 1 and dim == 1:
        arr = arr[:, None]
    if arr.shape != (n, dim):
        raise ValueError(f"{name} has shape {arr.shape}, expected ({n}, {dim})")
    out = np.zeros((n, 3), dtype=np.float64)
    out[:, :dim] = arr
    return out


def _as_1d(a: Any, n: int, name: str, dtype: Any = np.float64) -> np.ndarray:
    arr = np.asarray(a, dtype=dtype)
    if arr.shape != (n,):
        raise ValueError(f"{name} has shape {arr.shape}, expected ({n},)")
    return arr


def write_snapshot(
    path: str | os.PathLike[str],
    *,
    x: np.ndarray,
    v: np.ndarray,
    m: np.ndarray,
    H: np.ndarray,
    e: np.ndarray,
    rho: np.ndarray,
    P: np.ndarray,
    ids: np.ndarray,
    dim: int,
    box_lo: Any,
    box_hi: Any,
    time: float,
    step: int,
    kernel_name: str,
    kernel_gamma: float,
    n_ngb_target: float,
    eta: float,
    cfl: float,
    scheme_name: str,
    scheme_params: Mapping[str, Any],
    config_flat: Mapping[str, Any],
    run_attrs: Mapping[str, Any],
    extra_fields: Mapping[str, tuple] | None = None,
    run_name: str = "psph",
    periodic: bool = False,
) -> None:
    """Write one snapshot in SWIFT's HDF5 layout, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        Destination (its directory must exist); see :func:`snapshot_name`.
    x, v : ndarray, shape (N, dim)
        Positions and velocities (shape (N,) accepted in 1D); written as (N, 3).
    m, H, e, rho, P : ndarray, shape (N,)
        Masses, kernel support radii H (written as h = H / kernel_gamma),
        specific internal energies, densities and pressures.
    ids : ndarray of int, shape (N,)
        Particle IDs (written as int64).
    dim : int
        Spatial dimension, 1, 2 or 3.
    box_lo, box_hi : array_like, shape (dim,)
        Domain corners; BoxSize = box_hi - box_lo and BoxOffset = box_lo.
    time : float
        Simulation time.
    step : int
        Step number (stored in ``/psph`` as ``step`` unless ``run_attrs`` has one).
    kernel_name, kernel_gamma, n_ngb_target, eta, cfl
        Kernel function name, gamma_K = H/h, target neighbour count, eta_H and
        the CFL number (``/HydroScheme``).
    scheme_name : str
        Scheme name (``/HydroScheme`` ``Scheme``).
    scheme_params : dict
        Every scheme parameter, written beside the fixed ``/HydroScheme`` keys.
    config_flat : dict
        The resolved configuration for ``/Parameters`` (nested dicts flattened
        to ``section:key``).
    run_attrs : dict
        ``/psph`` attributes: case, scheme, status, per-phase times, seed,
        metrics... (nested dicts flattened with ":", None written as "none").
    extra_fields : dict, optional
        Scheme-specific particle fields, ``{name: (array, description)}`` or
        ``{name: (array, description, {"M": a, "L": b, "t": c})}`` with the
        unit exponents (dimensionless when omitted).  Arrays have N rows.
    run_name : str
        ``/Header`` ``RunName``.
    periodic : bool
        Written as ``/RuntimePars`` ``PeriodicBoundariesOn`` (read by yt).

    Raises
    ------
    ValueError
        On inconsistent shapes, a bad dimension, or a name clash.
    """
    if dim not in (1, 2, 3):
        raise ValueError(f"dim must be 1, 2 or 3, got {dim!r}")
    ids = np.asarray(ids)
    n = int(ids.shape[0]) if ids.ndim == 1 else -1
    if n < 0:
        raise ValueError(f"ids must be one-dimensional, got shape {ids.shape}")
    if ids.size and ids.dtype.kind not in "iu":
        raise ValueError(f"ids must be integers, got dtype {ids.dtype}")
    lo = np.asarray(box_lo, dtype=np.float64).reshape(-1)
    hi = np.asarray(box_hi, dtype=np.float64).reshape(-1)
    if lo.shape != (dim,) or hi.shape != (dim,):
        raise ValueError(f"box_lo and box_hi must have {dim} components")
    if not np.all(hi > lo):
        raise ValueError(f"box_hi {hi} must exceed box_lo {lo}")
    if kernel_gamma <= 0:
        raise ValueError(f"kernel_gamma must be positive, got {kernel_gamma}")

    L = {"L": 1.0}
    fields: list[tuple[str, np.ndarray, str, dict]] = [
        (
            "Coordinates",
            _as_2d(x, n, dim, "x"),
            f"Particle positions (3 components; {dim}D run, unused components 0; "
            "domain [BoxOffset, BoxOffset + BoxSize))",
            L,
        ),
        (
            "Velocities",
            _as_2d(v, n, dim, "v"),
            f"Particle velocities (3 components; {dim}D run, unused components 0)",
            {"L": 1.0, "t": -1.0},
        ),
        ("Masses", _as_1d(m, n, "m"), "Particle masses", {"M": 1.0}),
        (
            "SmoothingLengths",
            _as_1d(H, n, "H") / float(kernel_gamma),
            "Smoothing lengths h = H / gamma_K (SWIFT's convention; H = kernel support radius)",
            L,
        ),
        (
            "InternalEnergies",
            _as_1d(e, n, "e"),
            "Specific internal energies (per unit mass)",
            {"L": 2.0, "t": -2.0},
        ),
        ("Densities", _as_1d(rho, n, "rho"), f"Mass densities ({dim}D)", {"M": 1.0, "L": -dim}),
        (
            "Pressures",
            _as_1d(P, n, "P"),
            f"Pressures ({dim}D)",
            {"M": 1.0, "L": 2.0 - dim, "t": -2.0},
        ),
        ("ParticleIDs", ids.astype(np.int64), "Unique particle identifiers", {}),
    ]
    for name, spec in (extra_fields or {}).items():
        if name in _STANDARD_FIELDS:
            raise ValueError(f"extra field {name!r} clashes with a standard field")
        if not isinstance(spec, (tuple, list)) or len(spec) not in (2, 3):
            raise ValueError(f"extra field {name!r} must be (array, description[, exponents])")
        arr = np.asarray(spec[0])
        if arr.ndim == 0 or arr.shape[0] != n:
            raise ValueError(f"extra field {name!r} has shape {arr.shape}, expected {n} rows")
        exps = dict(spec[2]) if len(spec) == 3 else {}
        unknown = set(exps) - {"M", "L", "t"}
        if unknown:
            raise ValueError(f"extra field {name!r}: unknown unit exponents {sorted(unknown)}")
        fields.append((name, arr, str(spec[1]), exps))

    attrs = {"step": int(step), **dict(run_attrs)}

    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        _write_header(f, n=n, dim=dim, box_lo=lo, box_hi=hi, time=time, run_name=run_name)
        _write_metadata_groups(
            f,
            dim=dim,
            periodic=periodic,
            kernel_name=kernel_name,
            kernel_gamma=kernel_gamma,
            n_ngb_target=n_ngb_target,
            eta=eta,
            cfl=cfl,
            scheme_name=scheme_name,
            scheme_params=scheme_params,
            config_flat=config_flat,
            run_attrs=attrs,
        )
        _write_particle_group(f, fields)


def read_snapshot(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a snapshot written by :func:`write_snapshot`.

    Parameters
    ----------
    path : str or os.PathLike
        Snapshot file.

    Returns
    -------
    dict
        ``x``, ``v`` : (N, dim) arrays; ``m``, ``H`` (support radius,
        ``SmoothingLengths * Kernel gamma``), ``e``, ``rho``, ``P``, ``ids`` :
        (N,) arrays; ``time`` (float), ``dim`` (int), ``box_lo``, ``box_hi`` :
        (dim,) arrays; ``attrs`` : the ``/psph`` attributes; ``hydro`` : the
        ``/HydroScheme`` attributes; ``extra`` : ``{name: array}`` for every
        other ``/PartType0`` dataset.  Attribute values come back as str, int,
        float, bool, None (for "none") or arrays.
    """
    with h5py.File(path, "r") as f:
        header = f["Header"].attrs
        dim = int(np.asarray(header["Dimension"]).ravel()[0])
        size = np.asarray(header["BoxSize"], dtype=np.float64)[:dim]
        offset = (
            np.asarray(header["BoxOffset"], dtype=np.float64)[:dim]
            if "BoxOffset" in header
            else np.zeros(dim)
        )
        hydro = _read_attrs(f["HydroScheme"])
        gamma = float(hydro["Kernel gamma"])
        g = f["PartType0"]
        out: dict[str, Any] = {
            "x": g["Coordinates"][:, :dim],
            "v": g["Velocities"][:, :dim],
            "m": g["Masses"][:],
            "H": g["SmoothingLengths"][:] * gamma,
            "e": g["InternalEnergies"][:],
            "rho": g["Densities"][:],
            "P": g["Pressures"][:],
            "ids": g["ParticleIDs"][:],
            "time": float(np.asarray(header["Time"]).ravel()[0]),
            "dim": dim,
            "box_lo": offset,
            "box_hi": offset + size,
            "attrs": _read_attrs(f["psph"]) if "psph" in f else {},
            "hydro": hydro,
            "extra": {
                name: g[name][()]
                for name in g
                if name not in _STANDARD_FIELDS and isinstance(g[name], h5py.Dataset)
            },
        }
    return out
