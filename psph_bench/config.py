"""Layered, strict configuration: defaults.yaml -> case file -> ``--set`` overrides.

``configs/defaults.yaml`` gives every key and its default: a key it does not
list is an error (naming the nearest valid key), and every value must have
the type of its default. The values each key accepts are declared in one
place per owner, as data: :data:`RANGES` here for the keys every run reads,
``CHOICES``/``RANGES`` in each scheme module for its section, ``KEYS``,
``REQUIRED``, ``RANGES`` and ``validate`` in each case module for its keys;
:func:`schema` collects them (``psph list --keys`` prints it) and
:func:`validate` checks a configuration against it. Every problem is raised
as :class:`ConfigError` naming where the bad value came from (the file,
``--set`` or a sweep), the key and the problem; the CLI prints it as one line
and exits 2, before anything is written.

Range notation: ``"> 0"``, ``">= 0"``, ``"<= 1"``, ``"(0, 1.1]"``,
``"[0, 0.5)"`` (interval ends open or closed), ``"any"`` (any finite number);
``"; ..."`` appends what the value means (``">= 0; 0 = adaptive"``). Every
number must be finite.
"""

# lazy imports: config reaches the scheme and case registries on first use, so that importing it
# (the sweep driver, the CLI's help) imports no numba.
from __future__ import annotations

import copy
import difflib
import hashlib
import json
import math
import re
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from psph_bench import io
from psph_bench.errors import ConfigError
from psph_bench.io.yaml_reader import read_yaml

__all__ = ["CASE_KEYS", "CHOICES", "CONFIG_DIR", "ConfigError", "DEFAULTS_PATH", "RANGES",
           "REPO_ROOT", "defaults", "dump", "flatten", "for_scheme", "get", "load",
           "load_yaml", "parse_set", "read_yaml", "run_hash", "schema", "validate"]


REPO_ROOT = Path(__file__).resolve().parent.parent
CONFIG_DIR = REPO_ROOT / "configs"
DEFAULTS_PATH = CONFIG_DIR / "defaults.yaml"
#: Files in configs/ that are not runnable cases (``psph list`` leaves them out).
NOT_CASES = ("defaults.yaml", "paper_values.yaml")

def registries() -> tuple[dict, dict, dict]:
    """The case, scheme and kernel registries: ``(CASES, SCHEMES, KERNEL_IDS)``.

    Imported on first use, not with this module: light modules import config
    (the sweep driver, also on a Dask client; the CLI for ``--help``) and must
    not import numba, which the registries' modules compile with. Nothing
    below the registries imports config, so this is no cycle.
    """
    from psph_bench.cases import CASES
    from psph_bench.kernels import KERNEL_IDS
    from psph_bench.schemes import SCHEMES

    return CASES, SCHEMES, KERNEL_IDS


class _FromRegistries(Mapping):
    """A read-only mapping built from the registries on first access."""

    def __init__(self, build):
        self._build = build
        self._data: dict | None = None

    def _get(self) -> dict:
        if self._data is None:
            self._data = self._build(*registries())
        return self._data

    def __getitem__(self, key):
        return self._get()[key]

    def __iter__(self) -> Iterator:
        return iter(self._get())

    def __len__(self) -> int:
        return len(self._get())

    def __repr__(self) -> str:
        return repr(self._get())


#: Top-level keys that only one case reads (each case module's ``KEYS``).
CASE_KEYS: Mapping[str, set[str]] = _FromRegistries(
    lambda cases, schemes, kernels: {name: set(m.KEYS) for name, m in cases.items()})
#: Choice-valued keys and the values they accept: the kernels' registry and
#: each scheme's own ``CHOICES`` (schemes and cases are checked against their
#: registries). Nothing here repeats a scheme's lists.
CHOICES: Mapping[str, tuple] = _FromRegistries(
    lambda cases, schemes, kernels: {
        "dimension": (1, 2, 3),
        "kernel": tuple(kernels),
        # integrators.INTEGRATORS' keys (a test holds them equal): config must not
        # import the integrators, which compile with numba.
        "time.integrator": ("kdk", "pec"),
        **{f"{name}.{key}": tuple(values) for name, m in schemes.items()
           for key, values in m.CHOICES.items()},
    })
#: Most snapshots one run may write (output.snapshots): a bound against a typo
#: filling a disk (100000 once wrote 10,700 files before it was stopped).
MAX_SNAPSHOTS = 1000
#: The ranges of the keys every run reads (range notation: module docstring).
RANGES: dict[str, str] = {
    "gamma": "> 1",
    "t_end": "> 0",
    "particles.n": ">= 2; at least 2 particles",
    "time.cfl": "> 0",
    "time.force": "> 0",
    "time.stiffness": "> 0",
    "time.dt": ">= 0; 0 = adaptive",
    "time.max_steps": ">= 1",
    "density.tol": "(0, 1)",
    "density.max_iter": ">= 1",
    "density.h_bound": "> 1",
    "analysis.window_fraction": "[0, 0.5)",
    # Upper bounds so that a typo is refused up front, not a MemoryError after
    # the run: the width fits' grid costs about 1 KB a point (16 sub-samples,
    # each field), so 1e6 points is ~1 GiB; g(r)'s pair count takes time in
    # proportion to its bins (1e4: 3 s on 980 particles, 1e6: 4 min) and its
    # bins are written to summary.json.
    "analysis.grid_points": "[10, 1000000]; about 1 KB of memory a point",
    "analysis.gr_bins": "[1, 10000]",
    "stability.energy_tol": "> 0",
    "stability.ke_max": "> 0",
    "stability.min_dt_fraction": "[0, 1)",
    "stability.h_bound_fraction": "[0, 1]",
    "stability.r2_min": "<= 1",
    "stability.settle_ke_ratio": "(0, 1]",
    "run.max_wall_s": "> 0",
    "run.threads": ">= 0; 0 = auto",
    "run.parallel_min": ">= 0",
    "run.neighbour_skin": "[0, 2]; 0 = rebuild every step",
    "output.snapshots": f"[2, {MAX_SNAPSHOTS}]; start and end at least",
    "output.statistics_every": ">= 1",
}
#: Keys whose value is a dict with free (validated elsewhere) keys.
FREE_DICTS = {"neighbours"}


@dataclass(frozen=True)
class Range:
    """A closed, open or half-open interval of accepted numbers (``parse_range``)."""

    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = True
    hi_open: bool = True
    text: str = "any"
    note: str = ""

    def contains(self, v: float) -> bool:
        if not math.isfinite(v):
            return False
        above = v > self.lo if self.lo_open else v >= self.lo
        below = v < self.hi if self.hi_open else v <= self.hi
        return above and below

    def problem(self, v: Any) -> str:
        if self.text == "any":
            return f"must be a finite number, got {v!r}"
        what = self.text if self.text[0] in "<>" else f"in {self.text}"
        note = f" ({self.note})" if self.note else ""
        # inf passes "> 0" as a comparison, so "must be > 0, got inf" named the
        # wrong rule: contains() refused it for not being finite. Say so.
        finite = "a finite number " if isinstance(v, float) and not math.isfinite(v) else ""
        return f"must be {finite}{what}{note}, got {v!r}"


_INTERVAL = re.compile(r"^([\[(])\s*(\S+)\s*,\s*(\S+)\s*([\])])$")


def parse_range(spec: str) -> Range:
    """``"> 0"``, ``">= 0; 0 = auto"``, ``"(0, 1.1]"``, ``"any"`` -> :class:`Range`."""
    text, _, note = (part.strip() for part in spec.partition(";"))
    if text == "any":
        return Range(note=note)
    m = _INTERVAL.match(text)
    if m:
        return Range(float(m[2]), float(m[3]), m[1] == "(", m[4] == ")", text, note)
    op, _, num = text.partition(" ")
    bound = float(num)
    if op == ">":
        return Range(lo=bound, text=text, note=note)
    if op == ">=":
        return Range(lo=bound, lo_open=False, text=text, note=note)
    if op == "<=":
        return Range(hi=bound, hi_open=False, text=text, note=note)
    if op == "<":
        return Range(hi=bound, text=text, note=note)
    raise ValueError(f"bad range spec {spec!r}")


def schema() -> dict[str, str | tuple]:
    """Every checked key -> its range spec (str) or its choices (tuple), from
    this module's table, each scheme's section and each case's keys."""
    cases, schemes, _ = registries()
    out: dict[str, str | tuple] = {**RANGES, **CHOICES}
    for name, m in schemes.items():
        out.update({f"{name}.{k}": v for k, v in m.RANGES.items()})
    for m in cases.values():
        for k, v in m.RANGES.items():
            out.setdefault(k, v)  # a case may tighten a shared key in its validate
    return out


def load_yaml(path: Path) -> dict:
    """One YAML config file as a mapping (ConfigError naming the file otherwise)."""
    if not path.exists():
        raise ConfigError(str(path), None, "config file not found" + _preset_hint(path))
    if path.is_dir():
        raise ConfigError(str(path), None, "is a directory, not a config file")
    try:
        data = read_yaml(path.read_text())
    except OSError as exc:  # not a permission problem, which the CLI's check catches
        raise ConfigError(str(path), None, f"cannot be read: {exc.strerror or exc}") from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        line = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        raise ConfigError(str(path), None, f"YAML syntax error at {line}{exc.problem}") from None
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise ConfigError(str(path), None, f"unreadable YAML: {exc}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(str(path), None, "top level must be a mapping of keys to values")
    return data


def _preset_hint(path: Path) -> str:
    """Relative config paths are read from the current directory, as by any
    command line tool; a missing one whose name is a preset gets that name."""
    names = [path.name] + ([f"{path.name}.yaml"] if not path.suffix else [])
    for name in names:
        preset = CONFIG_DIR / name
        if preset.is_file() and preset.resolve() != path.resolve():
            try:
                shown = preset.relative_to(Path.cwd())
            except ValueError:
                shown = preset
            return (f" (relative paths are read from the current directory, {Path.cwd()}); "
                    f"did you mean the preset {shown}?")
        sweep = CONFIG_DIR / "sweeps" / name
        if sweep.is_file():
            return f"; did you mean the sweep file {sweep} (psph sweep)?"
    return ""


def defaults() -> dict:
    """The parsed defaults (a fresh copy)."""
    return copy.deepcopy(_defaults_cached())


_DEFAULTS: dict | None = None


def _defaults_cached() -> dict:
    global _DEFAULTS
    if _DEFAULTS is None:
        _DEFAULTS = load_yaml(DEFAULTS_PATH)
    return _DEFAULTS


def _type_ok(value: Any, default: Any) -> bool:
    if isinstance(default, bool):
        return isinstance(value, bool)
    if isinstance(default, float):
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if isinstance(default, int):
        return isinstance(value, int) and not isinstance(value, bool)
    if isinstance(default, str):
        return isinstance(value, str)
    if isinstance(default, list):
        return isinstance(value, list)
    if isinstance(default, dict):
        return isinstance(value, dict)
    return True


#: Integers are stored as 64-bit (HDF5 attributes, numba): a larger one
#: passed every range check and crashed writing the first snapshot.
INT_MAX = 2**63 - 1


def _check_size(value: Any, default: Any, source: str, dotted: str) -> None:
    """An integer must fit 64 bits, and one given for a number must fit a float."""
    if isinstance(value, bool) or not isinstance(value, int):
        return
    if isinstance(default, int) and not isinstance(default, bool) and abs(value) > INT_MAX:
        raise ConfigError(source, dotted, f"must be a 64-bit integer (at most {INT_MAX} in "
                                          f"size), got one of {len(str(abs(value)))} digits")
    if isinstance(default, float):
        try:
            float(value)
        except OverflowError:
            raise ConfigError(source, dotted, f"must be a finite number, got an integer of "
                                              f"{len(str(abs(value)))} digits") from None


def _type_name(default: Any) -> str:
    for t, name in ((bool, "a boolean"), (float, "a number"), (int, "an integer"),
                    (str, "a string"), (list, "a list"), (dict, "a mapping")):
        if isinstance(default, t):
            return name
    return type(default).__name__


class Origins:
    """Where each key's value came from: a file, ``--set`` or a sweep.

    A key nobody set holds its default; a problem with it is the case file's
    (``default``): the other values it set made the default wrong.
    """

    def __init__(self, default: str):
        self.default = default
        self.by_key: dict[str, str] = {}

    def set(self, dotted: str, source: str) -> None:
        self.by_key[dotted] = source

    def of(self, key: str | None) -> str:
        """The source of ``key`` (or of the nearest enclosing key set as a whole)."""
        parts = (key or "").split(".")
        for n in range(len(parts), 0, -1):
            k = ".".join(parts[:n])
            if k in self.by_key:
                return self.by_key[k]
        return self.default

    def error(self, key: str | None, problem: str) -> ConfigError:
        return ConfigError(self.of(key), key, problem)


def _merge(base: dict, over: dict, source: str, prefix: str = "",
           origins: Origins | None = None) -> None:
    """Merge ``over`` into ``base`` in place, refusing unknown keys and wrong types."""
    for key, value in over.items():
        dotted = f"{prefix}{key}"
        if not isinstance(key, str) or not key:
            raise ConfigError(source, dotted or repr(key), "keys must be non-empty strings")
        if key not in base:
            near = difflib.get_close_matches(key, list(base), n=1, cutoff=0.5)
            hint = f"; did you mean '{prefix}{near[0]}'?" if near else ""
            valid = ", ".join(sorted(base))
            raise ConfigError(source, dotted, f"unknown key{hint} (valid here: {valid})")
        default = base[key]
        if not _type_ok(value, default):
            raise ConfigError(source, dotted,
                              f"must be {_type_name(default)}, got {value!r}")
        _check_size(value, default, source, dotted)
        if dotted in FREE_DICTS:
            base[key] = {**default, **copy.deepcopy(value)}  # per-scheme entries merge
            if origins is not None:
                for k in value:
                    origins.set(f"{dotted}.{k}", source)
        elif isinstance(default, dict):
            _merge(default, value, source, dotted + ".", origins)
        else:
            base[key] = float(value) if isinstance(default, float) else copy.deepcopy(value)
            if origins is not None:
                origins.set(dotted, source)


def parse_set(item: str) -> tuple[str, Any]:
    """Parse one ``--set section.key=value`` (value read as YAML)."""
    if "=" not in item:
        raise ConfigError("--set", item, "expected KEY=VALUE")
    key, raw = item.split("=", 1)
    key = key.strip()
    if not key:
        raise ConfigError("--set", None, f"'{item}': the key is empty (expected KEY=VALUE)")
    if any(not part.strip() for part in key.split(".")):
        raise ConfigError("--set", key, "a dotted key has an empty part (expected section.key)")
    try:
        value = read_yaml(raw) if raw.strip() else ""
    except yaml.YAMLError as exc:
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError("--set", key, f"value is not valid YAML: {problem}") from None
    return key, value


def _nest(key: str, value: Any) -> dict:
    out: Any = value
    for part in reversed(key.split(".")):
        out = {part: out}
    return out


#: Top-level keys only a sweep file has (``psph run`` of one says so).
SWEEP_KEYS = ("grid", "base", "variants", "parts", "refine")


def _check_is_case_file(data: dict, source: str) -> None:
    """A case file names its case; a sweep file or an empty one is refused."""
    CASES = registries()[0]
    if not data:
        raise ConfigError(source, None, "the file is empty (or only comments): a case file "
                          f"names its case (case: {' | '.join(CASES)}) and its states")
    sweep_keys = [k for k in SWEEP_KEYS if k in data]
    if sweep_keys and "case" not in data:
        raise ConfigError(source, None, f"this is a sweep file (it has '{sweep_keys[0]}'), not "
                          f"a case: run it with `psph sweep {source}`")
    if "case" not in data:
        raise ConfigError(source, "case", f"missing: a case file names its case "
                          f"(known: {', '.join(CASES)})")
    case = data["case"]
    if not isinstance(case, str) or case not in CASES:
        raise ConfigError(source, "case", f"unknown case {case!r} (known: {', '.join(CASES)})")


def load(path: str | Path | None, overrides: list[str] | None = None,
         extra: dict | None = None, schemes: list[str] | None = None) -> dict:
    """Resolve a configuration: defaults, then the file, then overrides.

    Parameters
    ----------
    path : the case YAML (None: defaults only, used by sweeps without a file);
        a relative path is read from the current directory
    overrides : ``--set`` items, ``"section.key=value"``
    extra : already-parsed overrides (a sweep point), applied last
    schemes : the schemes that will run (``psph run --scheme``), when not all
        of ``schemes`` in the config: a check of one scheme's run (its
        neighbour count below particles.n) skips the others

    Returns
    -------
    dict : the resolved configuration, with ``_name`` (the file's stem) and
        ``_source`` (its path) added for run-directory names.
    """
    cfg = defaults()
    name = "defaults"
    source = str(DEFAULTS_PATH)
    origins = Origins(source)
    if path is not None:
        p = Path(path)
        data = load_yaml(p)
        _check_is_case_file(data, str(p))
        _check_case_keys(data, data["case"], str(p))
        name, source = p.stem, str(p)
        origins.default = source
        _merge(cfg, data, source, origins=origins)
    set_keys = []
    for item in overrides or []:
        key, value = parse_set(item)
        _merge(cfg, _nest(key, value), "--set", origins=origins)
        set_keys.append(key)
    _check_case_keys({k.split(".", 1)[0]: None for k in set_keys}, cfg["case"], "--set")
    if extra:
        for key, value in extra.items():
            _merge(cfg, _nest(key, value), "sweep", origins=origins)
    if path is not None and cfg["case"] != data["case"]:
        _check_case_switch(data, cfg["case"], str(p), origins.of("case"))
    validate(cfg, source, origins, schemes)
    if path is not None:
        _check_required(cfg, origins)
    cfg["_name"] = name
    cfg["_source"] = source
    return cfg


def _check_case_switch(data: dict, case: Any, path: str, source: str) -> None:
    """A ``case`` override must fit the file's keys: ``--set case=settling`` on
    sod.yaml was blamed on the file's box (a default the settling case reads),
    though the override was the cause."""
    theirs = sorted(_foreign_keys(data, case))
    if theirs:
        raise ConfigError(source, "case", f"case '{case}' does not fit {path}, a "
                          f"'{data['case']}' case file: its keys {', '.join(theirs)} do not "
                          f"apply to case '{case}' (run a {case} case file instead)")


def _check_case_keys(data: dict, case: Any, source: str) -> None:
    foreign = _foreign_keys(data, case)
    if foreign:
        raise ConfigError(source, foreign[0], f"does not apply to case '{case}'")


def _foreign_keys(data: dict, case: Any) -> list[str]:
    """The keys of ``data`` that belong to another case and not to ``case``,
    each once, in the order of CASE_KEYS and then of ``data``."""
    own = CASE_KEYS.get(case, set())
    out: list[str] = []
    for other, keys in CASE_KEYS.items():
        if other == case:
            continue
        out += [key for key in data if key in keys and key not in own and key not in out]
    return out


def _check_required(cfg: dict, origins: Origins) -> None:
    """The case's physical states must be stated (defaults fill numerics only)."""
    CASES = registries()[0]
    for key, leaves in CASES[cfg["case"]].REQUIRED.items():
        missing = [leaf for leaf in leaves if f"{key}.{leaf}" not in origins.by_key
                   and key not in origins.by_key]
        if missing:
            given = "not given" if len(missing) == len(leaves) else \
                f"incomplete (missing {', '.join(missing)})"
            raise origins.error(key, f"the {cfg['case']} case's {key} state is {given}: a case "
                                f"file states {key}: {{{', '.join(f'{x}: ...' for x in leaves)}}} "
                                "in full (defaults fill numerics, not physics)")


def get(cfg: dict, dotted: str) -> Any:
    out: Any = cfg
    for part in dotted.split("."):
        out = out[part]
    return out


def check_value(cfg: dict, key: str, spec: str | tuple, err) -> None:
    """One key against its range spec or its choices (``err(key, problem)`` raises)."""
    v = get(cfg, key)
    if isinstance(spec, tuple):
        if v not in spec or isinstance(v, bool) != any(isinstance(c, bool) for c in spec):
            raise err(key, f"must be one of {', '.join(map(str, spec))}, got {v!r}")
        return
    r = parse_range(spec)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not r.contains(v):
        raise err(key, r.problem(v))


def validate(cfg: dict, source: str, origins: Origins | None = None,
             schemes: list[str] | None = None) -> None:
    """Value checks beyond types: registries, ranges (:func:`schema`), geometry
    (``schemes``: the ones that will run, as for :func:`load`)."""
    CASES, SCHEMES, _ = registries()
    origins = origins or Origins(source)
    err = origins.error
    if cfg["case"] not in CASES:
        raise err("case", f"unknown case '{cfg['case']}' (known: {', '.join(CASES)})")
    if not cfg["schemes"]:
        raise err("schemes", "needs at least one scheme")
    for s in cfg["schemes"]:
        if not isinstance(s, str):  # e.g. --set "schemes=- -" (a list of lists)
            raise err("schemes", f"each entry must be a scheme name, got {s!r} "
                                 f"(known: {', '.join(SCHEMES)})")
        if s not in SCHEMES:
            near = difflib.get_close_matches(str(s), list(SCHEMES), n=1)
            hint = f"; did you mean '{near[0]}'?" if near else ""
            raise err("schemes", f"unknown scheme '{s}'{hint} (known: {', '.join(SCHEMES)})")
    for s, n in cfg["neighbours"].items():
        if s not in SCHEMES:
            raise err(f"neighbours.{s}", f"unknown scheme '{s}' (known: {', '.join(SCHEMES)})")
        if isinstance(n, bool) or not isinstance(n, (int, float)) or not 1 < n < math.inf:
            raise err(f"neighbours.{s}", f"must be a number > 1, got {n!r}")
    for s in cfg["schemes"]:
        if s not in cfg["neighbours"]:
            raise err("neighbours", f"no target neighbour count for '{s}'")
    case = CASES[cfg["case"]]
    for key, spec in schema().items():
        top = key.split(".", 1)[0]
        if top not in CASE_KEYS[cfg["case"]] and any(
                top in keys for c, keys in CASE_KEYS.items() if c != cfg["case"]):
            continue  # another case's keys (and not this one's too): not read by this run
        check_value(cfg, key, spec, err)
    _check_snapshots(cfg, err)
    case.validate(cfg, err)
    _check_neighbours_below_n(cfg, err, schemes)


def _check_neighbours_below_n(cfg: dict, err, schemes: list[str] | None = None) -> None:
    """Each run's neighbour count below particles.n (after the case's own
    particle-count checks, which say more): the runs of ``schemes`` where
    given (those with a count; the caller names the others), else of every
    scheme the config lists. Settling at particles.n = 60 with ``--scheme
    mpm`` was refused for GSPH's count, a run it would not make.

    A support holding every particle is no longer a kernel estimate (in a
    periodic box it takes each particle's own images), and 1e9 asked a
    2048^3 search grid, a MemoryError. The report's widest is 400 of 980.
    """
    n_total = (cfg.get("particles") or {}).get("n")
    if not isinstance(n_total, int) or isinstance(n_total, bool):
        return
    runs = cfg["schemes"] if schemes is None else [s for s in schemes if s in cfg["neighbours"]]
    for s in runs:
        if cfg["neighbours"][s] >= n_total:
            raise err(f"neighbours.{s}", f"must be below particles.n = {n_total} (a support "
                                         f"holding every particle), got "
                                         f"{cfg['neighbours'][s]!r}")


def _check_snapshots(cfg: dict, err) -> None:
    """No more snapshots than the run can have steps (each output ends a step)."""
    n_out = cfg["output"]["snapshots"]
    steps = cfg["time"]["max_steps"]
    if cfg["time"]["dt"] > 0:
        steps = min(steps, math.ceil(cfg["t_end"] / cfg["time"]["dt"] - 1e-9))
    if n_out - 1 > steps:
        raise err("output.snapshots", f"{n_out} snapshots need at least {n_out - 1} steps; "
                  f"the run has at most {steps} steps (time.dt, time.max_steps)")


def flatten(cfg: dict, sep: str = ":") -> dict[str, Any]:
    """``{"time": {"cfl": 0.3}}`` -> ``{"time:cfl": 0.3}`` (private keys dropped)."""
    return io.flatten(cfg, sep, private=False)


def for_scheme(cfg: dict, scheme: str) -> dict:
    """The configuration one run sees: one scheme, the other schemes' sections dropped."""
    SCHEMES = registries()[1]
    run = {k: copy.deepcopy(v) for k, v in cfg.items() if k not in SCHEMES}
    run["schemes"] = [scheme]
    run["neighbours"] = {scheme: cfg["neighbours"][scheme]}
    run[scheme] = copy.deepcopy(cfg[scheme])
    # Every scheme reads mpm.beta (time-step signal speed); P-SPH reads MPM's
    # viscosity parameters too (its conductivity is psph.alpha_u).
    run["mpm"] = copy.deepcopy(cfg["mpm"])
    if cfg.get("shared_start") and scheme != "psph":
        # The shared start is P-SPH's pre-passed configuration: what it
        # depends on is part of every scheme's run.
        run["neighbours"]["psph"] = cfg["neighbours"]["psph"]
        run["psph"] = copy.deepcopy(cfg["psph"])
    # Case keys of the other case are irrelevant to this run: drop them so
    # that the hash only depends on what the run reads.
    # (A key several cases share, such as the scenes' lattice, stays when
    # this run's case reads it.)
    mine = CASE_KEYS[cfg["case"]]
    for case, keys in CASE_KEYS.items():
        if case != cfg["case"]:
            for k in keys - mine:
                run.pop(k, None)
    return run


#: Keys added after runs were first keyed, at the value that reproduces what
#: runs did before the key existed: a run at that value is the same run, so
#: the key leaves its hash alone (finished runs, the committed summaries and
#: the report's golden fixture stay valid); any other value enters the hash.
HASH_NEUTRAL = {("mpm", "switch_start"): "max", (None, "eos"): "ideal_gas",
                ("time", "integrator"): "kdk"}


def _hash_payload(run_cfg: dict) -> dict:
    run = {k: v for k, v in run_cfg.items() if not k.startswith("_")}
    # The glass section is read only by a run that starts on a glass.
    if run.get("lattice") != "glass":
        run.pop("glass", None)
    for (section, key), neutral in HASH_NEUTRAL.items():
        if section is None:  # a top-level key
            if run.get(key) == neutral:
                run.pop(key)
        elif isinstance(run.get(section), dict) and run[section].get(key) == neutral:
            run[section] = {k: v for k, v in run[section].items() if k != key}
    return run


def run_hash(run_cfg: dict, code_version: str) -> str:
    """Short hash of a run's resolved configuration and the code version."""
    payload = json.dumps(_hash_payload(run_cfg), sort_keys=True, default=str)
    return hashlib.sha256((payload + code_version).encode()).hexdigest()[:10]


def dump(cfg: dict) -> str:
    clean = {k: v for k, v in cfg.items() if not k.startswith("_")}
    return yaml.safe_dump(clean, sort_keys=False)
