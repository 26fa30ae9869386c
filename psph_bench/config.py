"""Layered, strict configuration: defaults.yaml -> case file -> ``--set`` overrides.

``configs/defaults.yaml`` is the schema: a key it does not list is an error
(naming the nearest valid key), and every value must have the type of its
default. Keys that belong to one case only (``CASE_KEYS``) are refused in a
file of the other case. Value checks (positive densities, gamma > 1, ...)
follow in :func:`validate`. Every problem is raised as :class:`ConfigError`,
which the CLI prints as one line and exits 2 with.
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import json
import re
from pathlib import Path
from typing import Any

import yaml


class _Loader(yaml.SafeLoader):
    """SafeLoader that reads ``1e-4`` as a number (YAML 1.2), not a string.

    PyYAML follows YAML 1.1, whose float pattern demands a dot (``1.0e-4``),
    so ``time.dt: 1e-4`` would arrive as the string "1e-4" and be refused as
    "must be a number": a trap for every user who writes numbers as numbers.
    """


_Loader.yaml_implicit_resolvers = {k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)?
                |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                |[-+]?\.(?:inf|Inf|INF)
                |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."),
)


def read_yaml(text: str):
    """Parse YAML text as the configs are read (numbers in any usual notation)."""
    return yaml.load(text, Loader=_Loader)


REPO_ROOT = Path(__file__).resolve().parent.parent
CONFIG_DIR = REPO_ROOT / "configs"
DEFAULTS_PATH = CONFIG_DIR / "defaults.yaml"

#: Top-level keys that only one case reads.
CASE_KEYS: dict[str, set[str]] = {
    "riemann": {"domain", "x0", "left", "right", "smooth"},
    "settling": {"box", "rho0", "c0", "damping_time", "shared_start", "seed"},
}
#: Choice-valued keys and the values they accept (schemes/cases are checked
#: against their registries in :func:`validate`).
CHOICES: dict[str, tuple[str, ...]] = {
    "kernel": ("wendland_c4", "cubic_spline", "gaussian"),
    "mpm.switch": ("none", "morris_monaghan", "cullen_dehnen"),
    "mpm.dissipation_kernel": ("mean", "hbar"),
    "gsph.riemann": ("exact", "hllc"),
    "gsph.v2": ("linear", "delta", "cubic"),
    "gsph.v2_length": ("gaussian", "pysph"),
    "psph.coupling": ("pressure", "literal"),
    "psph.eps_unit": ("support", "spacing"),
    "psph.xi_mode": ("spacing", "radius"),
    "psph.control_relax": ("averaged", "plain"),
}
#: Keys whose value is a dict with free (validated elsewhere) keys.
FREE_DICTS = {"neighbours"}


class ConfigError(ValueError):
    """Bad input: names the file, the key and the problem."""

    def __init__(self, source: str, key: str | None, problem: str):
        self.source, self.key, self.problem = source, key, problem
        where = f"{source}: " if source else ""
        at = f"key '{key}': " if key else ""
        super().__init__(f"{where}{at}{problem}")


def _load_yaml(path: Path) -> dict:
    if not path.exists():
        raise ConfigError(str(path), None, "config file not found")
    if path.is_dir():
        raise ConfigError(str(path), None, "is a directory, not a config file")
    try:
        data = read_yaml(path.read_text())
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


def defaults() -> dict:
    """The parsed defaults (a fresh copy)."""
    return copy.deepcopy(_defaults_cached())


_DEFAULTS: dict | None = None


def _defaults_cached() -> dict:
    global _DEFAULTS
    if _DEFAULTS is None:
        _DEFAULTS = _load_yaml(DEFAULTS_PATH)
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


def _type_name(default: Any) -> str:
    for t, name in ((bool, "a boolean"), (float, "a number"), (int, "an integer"),
                    (str, "a string"), (list, "a list"), (dict, "a mapping")):
        if isinstance(default, t):
            return name
    return type(default).__name__


def _merge(base: dict, over: dict, source: str, prefix: str = "") -> None:
    """Merge ``over`` into ``base`` in place, refusing unknown keys and wrong types."""
    for key, value in over.items():
        dotted = f"{prefix}{key}"
        if not isinstance(key, str):
            raise ConfigError(source, dotted, "keys must be strings")
        if key not in base:
            near = difflib.get_close_matches(key, list(base), n=1, cutoff=0.5)
            hint = f"; did you mean '{prefix}{near[0]}'?" if near else ""
            valid = ", ".join(sorted(base))
            raise ConfigError(source, dotted, f"unknown key{hint} (valid here: {valid})")
        default = base[key]
        if not _type_ok(value, default):
            raise ConfigError(source, dotted,
                              f"must be {_type_name(default)}, got {value!r}")
        if dotted in FREE_DICTS:
            base[key] = {**default, **copy.deepcopy(value)}  # per-scheme entries merge
        elif isinstance(default, dict):
            _merge(default, value, source, dotted + ".")
        elif isinstance(default, float):
            base[key] = float(value)
        else:
            base[key] = copy.deepcopy(value)


def parse_set(item: str) -> tuple[str, Any]:
    """Parse one ``--set section.key=value`` (value read as YAML)."""
    if "=" not in item:
        raise ConfigError("--set", item, "expected KEY=VALUE")
    key, raw = item.split("=", 1)
    try:
        value = read_yaml(raw) if raw.strip() else ""
    except yaml.YAMLError as exc:
        raise ConfigError("--set", key, f"value is not valid YAML: {exc}") from None
    return key.strip(), value


def _nest(key: str, value: Any) -> dict:
    out: Any = value
    for part in reversed(key.split(".")):
        out = {part: out}
    return out


def load(path: str | Path | None, overrides: list[str] | None = None,
         extra: dict | None = None) -> dict:
    """Resolve a configuration: defaults, then the file, then overrides.

    Parameters
    ----------
    path : the case YAML (None: defaults only, used by sweeps without a file)
    overrides : ``--set`` items, ``"section.key=value"``
    extra : already-parsed overrides (a sweep point), applied last

    Returns
    -------
    dict : the resolved configuration, with ``_name`` (the file's stem) and
        ``_source`` (its path) added for run-directory names.
    """
    cfg = defaults()
    name = "defaults"
    source = str(DEFAULTS_PATH)
    if path is not None:
        p = Path(path)
        data = _load_yaml(p)
        # The case decides which case keys are allowed; default to the
        # default case only when the file does not say.
        case = data.get("case", cfg["case"])
        _check_case_keys(data, case, str(p))
        _merge(cfg, data, str(p))
        name, source = p.stem, str(p)
    for item in overrides or []:
        key, value = parse_set(item)
        _merge(cfg, _nest(key, value), "--set")
    if extra:
        for key, value in extra.items():
            _merge(cfg, _nest(key, value), "sweep")
    validate(cfg, source)
    cfg["_name"] = name
    cfg["_source"] = source
    return cfg


def _check_case_keys(data: dict, case: Any, source: str) -> None:
    for other, keys in CASE_KEYS.items():
        if other == case:
            continue
        for key in data:
            if key in keys and key not in CASE_KEYS.get(case, set()):
                raise ConfigError(source, key, f"does not apply to case '{case}'")


def get(cfg: dict, dotted: str) -> Any:
    out: Any = cfg
    for part in dotted.split("."):
        out = out[part]
    return out


def _positive(cfg: dict, source: str, *keys: str) -> None:
    for key in keys:
        v = get(cfg, key)
        if not v > 0:
            raise ConfigError(source, key, f"must be > 0, got {v!r}")


def validate(cfg: dict, source: str) -> None:
    """Value checks beyond types: registries, ranges, geometry."""
    from psph_bench.cases import CASES
    from psph_bench.schemes import SCHEMES

    if cfg["case"] not in CASES:
        raise ConfigError(source, "case", f"unknown case '{cfg['case']}' "
                          f"(known: {', '.join(CASES)})")
    for dotted, allowed in CHOICES.items():
        v = get(cfg, dotted)
        if v not in allowed:
            raise ConfigError(source, dotted, f"must be one of {', '.join(allowed)}, got {v!r}")
    if not cfg["schemes"]:
        raise ConfigError(source, "schemes", "needs at least one scheme")
    for s in cfg["schemes"]:
        if s not in SCHEMES:
            near = difflib.get_close_matches(str(s), list(SCHEMES), n=1)
            hint = f"; did you mean '{near[0]}'?" if near else ""
            raise ConfigError(source, "schemes", f"unknown scheme '{s}'{hint} "
                              f"(known: {', '.join(SCHEMES)})")
    for s, n in cfg["neighbours"].items():
        if s not in SCHEMES:
            raise ConfigError(source, f"neighbours.{s}", f"unknown scheme '{s}'")
        if isinstance(n, bool) or not isinstance(n, (int, float)) or not n > 1:
            raise ConfigError(source, f"neighbours.{s}", f"must be a number > 1, got {n!r}")
    for s in cfg["schemes"]:
        if s not in cfg["neighbours"]:
            raise ConfigError(source, "neighbours", f"no target neighbour count for '{s}'")
    if cfg["dimension"] not in (1, 2, 3):
        raise ConfigError(source, "dimension", f"must be 1, 2 or 3, got {cfg['dimension']!r}")
    if not cfg["gamma"] > 1:
        raise ConfigError(source, "gamma", f"must be > 1, got {cfg['gamma']!r}")
    _positive(cfg, source, "t_end", "time.cfl", "time.force", "time.stiffness",
              "density.tol", "run.max_wall_s")
    if cfg["time"]["dt"] < 0:
        raise ConfigError(source, "time.dt", "must be >= 0 (0 = adaptive)")
    if not 0.0 <= cfg["run"]["neighbour_skin"] <= 2.0:
        raise ConfigError(source, "run.neighbour_skin",
                          f"must be in [0, 2] (0 = rebuild every step), got {cfg['run']['neighbour_skin']!r}")
    if cfg["particles"]["n"] < 2:
        raise ConfigError(source, "particles.n", f"needs at least 2 particles, "
                          f"got {cfg['particles']['n']}")
    if cfg["output"]["statistics_every"] < 1:
        raise ConfigError(source, "output.statistics_every", "must be >= 1")
    if cfg["output"]["snapshots"] < 2:
        raise ConfigError(source, "output.snapshots", "must be >= 2 (start and end)")
    if cfg["density"]["h_bound"] <= 1:
        raise ConfigError(source, "density.h_bound", "must be > 1")
    if not 0 <= cfg["analysis"]["window_fraction"] < 0.5:
        raise ConfigError(source, "analysis.window_fraction", "must be in [0, 0.5)")
    ps = cfg["psph"]
    if not 0 < ps["epsilon"] <= 1.1:
        raise ConfigError(source, "psph.epsilon", "must be in (0, 1.1]")
    if ps["zeta"] <= 0:
        raise ConfigError(source, "psph.zeta", "must be > 0")
    # Negative coefficients would turn dissipation into anti-diffusion.
    for key in ("mpm.alpha", "mpm.alpha_min", "mpm.alpha_u", "psph.alpha_u"):
        section, name = key.split(".")
        if cfg[section][name] < 0:
            raise ConfigError(source, key, f"must be >= 0, got {cfg[section][name]!r}")
    CASES[cfg["case"]].validate(cfg, source)


def flatten(cfg: dict, sep: str = ":") -> dict[str, Any]:
    """``{"time": {"cfl": 0.3}}`` -> ``{"time:cfl": 0.3}`` (private keys dropped)."""
    out: dict[str, Any] = {}

    def rec(d: dict, prefix: str) -> None:
        for k, v in d.items():
            if k.startswith("_"):
                continue
            if isinstance(v, dict):
                rec(v, f"{prefix}{k}{sep}")
            else:
                out[f"{prefix}{k}"] = v

    rec(cfg, "")
    return out


def for_scheme(cfg: dict, scheme: str) -> dict:
    """The configuration one run sees: one scheme, the other schemes' sections dropped."""
    from psph_bench.schemes import SCHEMES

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
    for case, keys in CASE_KEYS.items():
        if case != cfg["case"]:
            for k in keys:
                run.pop(k, None)
    return run


def run_hash(run_cfg: dict, code_version: str) -> str:
    """Short hash of a run's resolved configuration and the code version."""
    payload = json.dumps({k: v for k, v in run_cfg.items() if not k.startswith("_")},
                         sort_keys=True, default=str)
    return hashlib.sha256((payload + code_version).encode()).hexdigest()[:10]


def dump(cfg: dict) -> str:
    clean = {k: v for k, v in cfg.items() if not k.startswith("_")}
    return yaml.safe_dump(clean, sort_keys=False)
