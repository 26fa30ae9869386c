"""The sweep file's schema: one table of keys (:data:`KEYS`) that both checks and documents.

A sweep YAML (``configs/sweeps/*.yaml``; docs/outputs.md, "Sweeps") is checked
here in full before anything is resolved, run or written; each problem is a
:class:`~psph_bench.config.ConfigError` in config.py's style (the file, the
key, what is wrong; "did you mean" and the valid keys for an unknown one).
:func:`load_sweep` turns a ``psph sweep`` command line into a :class:`Sweep`.
The keys, as :func:`schema_text` prints them::

    name: neighbours              # index at results/sweeps/<name>/ (default: file stem)
    description: ...              # optional, free text
    base: configs/settling.yaml   # a case file, or a list of them
    schemes: [mpm, gsph, psph]    # optional (default: each base's `schemes`)
    set: {t_end: 1.0}             # fixed overrides (dotted keys or nested mappings)
    grid:                         # cartesian product of its axes
      neighbours: [10, 20, 40]    #   "neighbours" sets neighbours.<scheme> of each run;
                                  #   a mapping {mpm: [...], psph: [...]} gives per-scheme counts
      particles.n: "100..3200/6"  #   any config key; a range string A..B, A..B:STEP, A..B/N
      pressure_ratio:             #   a named axis: label -> overrides (the column holds the label)
        10: {right.p: 0.1}
    variants:                     # optional: named override sets per scheme (column "variant")
      psph: [{psph.eps_unit: support}, {psph.eps_unit: spacing}]   # or {label: {...}, ...}
    refine: neighbours            # optional: bisect the stable range's edges (integer values)
    parts:                        # optional: several grids in one index (column "part"); each
      - label: cfl                #   item takes base/schemes/set/grid/variants/refine, and the
        grid: {time.cfl: [0.1]}   #   top-level ones are its defaults (its `set` merges over them)

Keys a variant, a grid axis and ``--set`` name must not overlap (``set`` is
the fixed layer every other one overrides); an axis or ``set`` key under
another scheme's section (``psph.epsilon`` for MPM) does not apply to that
scheme.
"""

# lazy imports: the sweep package imports no numba at import time (psph sweep's argument checks
# and the report's planning stay fast); the runner and the scheme registry come in when a run
# needs them.
from __future__ import annotations

import difflib
import hashlib
import itertools
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from psph_bench import config as config_mod
from psph_bench.config import CONFIG_DIR, REPO_ROOT, ConfigError
from psph_bench.sweeps.ranges import RANGE_FORMS, parse_range, range_tag

#: The two readings of P-SPH's eps the command-line neighbour sweep runs (variants).
EPS_VARIANTS = [("support", {"psph.eps_unit": "support"}),
                ("spacing", {"psph.eps_unit": "spacing"})]
#: Label of a run without a variant.
NO_VARIANT = "default"
#: Index columns an axis may not be named after.
RESERVED_AXES = ("variant", "part", "refined", "config", "scheme", "status")


@dataclass(frozen=True)
class Key:
    """One key of a sweep file: where it may stand, an example value and what it does."""

    name: str
    level: str          # "top" (the file only), "part" (a part only) or "both"
    example: str
    doc: str


#: The sweep file's keys, in the order :func:`schema_text` documents them.
KEYS: tuple[Key, ...] = (
    Key("name", "top", "neighbours", "index at results/sweeps/<name>/ (default: file stem)"),
    Key("description", "top", "...", "optional, free text (copied to sweep.json)"),
    Key("base", "both", "configs/settling.yaml", "a case file, or a list of them"),
    Key("schemes", "both", "[mpm, gsph, psph]", "optional (default: each base's `schemes`)"),
    Key("set", "both", "{t_end: 1.0}", "fixed overrides (dotted keys or nested mappings)"),
    Key("grid", "both", "{neighbours: [10, 20, 40]}",
        f"cartesian product of its axes: a config key, `neighbours` (per scheme: a mapping "
        f"scheme -> values) or a named axis (label -> overrides); values a list or a range "
        f"string {RANGE_FORMS}"),
    Key("variants", "both", "{psph: [{psph.eps_unit: support}]}",
        "optional: override sets per scheme, a list or {label: overrides} (column `variant`)"),
    Key("refine", "both", "neighbours",
        "optional: bisect the stable range's edges on this numeric axis (integer values)"),
    Key("parts", "top", "[{label: cfl, grid: {time.cfl: [0.1]}}]",
        "optional: several grids in one index (column `part`); the top-level keys are "
        "each part's defaults, its `set` merges over them"),
    Key("label", "part", "cfl", "a part's name in the `part` column (default: part<i>)"),
)
SPEC_KEYS = frozenset(k.name for k in KEYS if k.level != "part")
PART_KEYS = frozenset(k.name for k in KEYS if k.level != "top")


def schema_text() -> str:
    """The keys as a commented YAML sketch (``name: example  # what it does``)."""
    width = max(len(f"{k.name}: {k.example}") for k in KEYS)
    return "\n".join(f"{k.name}: {k.example}".ljust(width) + f"   # {k.doc}"
                     + (" [parts only]" if k.level == "part" else "") for k in KEYS)


def _unknown(source: str, key: str, name: Any, valid: frozenset, hint: str = "") -> ConfigError:
    """config.py's message for an unknown key: the nearest valid one, then all of them."""
    near = difflib.get_close_matches(str(name), sorted(valid), n=1, cutoff=0.5)
    mean = f"; did you mean '{near[0]}'?" if near else ""
    return ConfigError(source, key, f"unknown key{mean} (valid here: {', '.join(sorted(valid))}"
                       f"{hint})")


def check_scheme(name: Any, schemes: set[str], source: str, key: str | None) -> None:
    if name not in schemes:
        raise ConfigError(source, key, f"unknown scheme '{name}'{scheme_hint(name, schemes)} "
                          f"(known: {', '.join(sorted(schemes))})")


def scheme_hint(name: Any, schemes) -> str:
    """"; did you mean 'psph'?" for a near miss (as config.py says it of a
    ``schemes:`` entry in a file), else ""."""
    near = difflib.get_close_matches(str(name), list(schemes), n=1)
    return f"; did you mean '{near[0]}'?" if near else ""


def schemes_registry() -> dict:
    # Imported here: the schemes compile with numba, which this package does
    # not import at module level (a worker sets NUMBA_NUM_THREADS first).
    from psph_bench.schemes import SCHEMES

    return SCHEMES


def applies(dotted: str, scheme: str, schemes: set[str]) -> bool:
    """A key under another scheme's section (``psph.epsilon`` for MPM) does not apply."""
    top = dotted.split(".", 1)[0]
    return top not in schemes or top == scheme


def flatten(d: Any, source: str, key: str, prefix: str = "") -> dict:
    """Nested override mappings -> flat dotted keys (lists and scalars are leaves)."""
    if not isinstance(d, dict):
        raise ConfigError(source, key, f"must be a mapping of config keys to values, got {d!r}")
    out: dict = {}
    for k, v in d.items():
        if not isinstance(k, str) or not k:
            raise ConfigError(source, key, f"keys must be config keys (strings), got {k!r}")
        dotted = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, source, key, dotted + "."))
        else:
            out[dotted] = v
    return out


# ----------------------------------------------------------------------------
# The specification


@dataclass
class Axis:
    """One grid axis: a config key, the neighbour count, or a named set of overrides."""

    name: str                       # index column
    kind: str                       # "key" | "neighbours" | "named"
    values: list | dict             # list; neighbours may be {scheme: list}
    named: dict = field(default_factory=dict)   # named: label -> flat overrides
    #: The command-line option that gave the axis (``--neighbours``), None for
    #: one from the sweep file: a bad value is that option's, not the file's.
    option: str | None = None

    def values_for(self, scheme: str) -> list:
        if isinstance(self.values, dict):
            return self.values[scheme]
        return self.values

    def overrides(self, scheme: str, value: Any) -> dict:
        if self.kind == "neighbours":
            return {f"neighbours.{scheme}": value}
        if self.kind == "named":
            return dict(self.named[value])
        return {self.name: value}

    def keys(self, scheme: str) -> set[str]:
        if self.kind == "neighbours":
            return {f"neighbours.{scheme}"}
        if self.kind == "named":
            return set().union(*(set(o) for o in self.named.values())) if self.named else set()
        return {self.name}

    def applies_to(self, scheme: str, schemes: set[str]) -> bool:
        return self.kind != "key" or applies(self.name, scheme, schemes)


@dataclass
class Part:
    label: str | None
    bases: list[Path]
    schemes: list[str] | None
    set: dict                                   # flat dotted overrides
    axes: list[Axis]
    variants: dict[str, list[tuple[str, dict]]]
    refine: str | None


@dataclass
class Sweep:
    """A validated sweep specification (no configuration resolved yet)."""

    name: str
    source: str
    parts: list[Part]
    cli_set: dict = field(default_factory=dict)          # flat --set overrides
    selected: list[str] = field(default_factory=list)    # --scheme (empty: all)
    description: str = ""

    @property
    def columns(self) -> list[str]:
        out: list[str] = []
        for p in self.parts:
            for a in p.axes:
                if a.name not in out:
                    out.append(a.name)
        return out


def _resolve_path(p: Any, source: str, key: str, rel: Path | None) -> Path:
    if not isinstance(p, (str, Path)) or not str(p).strip():
        raise ConfigError(source, key, f"must be a path to a case file, got {p!r}")
    path = Path(p)
    cands = [path] if path.is_absolute() else []
    if not path.is_absolute():
        if rel is not None:
            cands.append(rel / path)
        cands += [Path.cwd() / path, REPO_ROOT / path]
        if not path.suffix:
            cands.append(CONFIG_DIR / f"{path}.yaml")
    for c in cands:
        if c.is_file():
            return c.resolve()
    raise ConfigError(source, key, f"case file '{p}' not found")


def _numbers(vals: list, source: str, key: str, what: str) -> None:
    bad = [x for x in vals if isinstance(x, bool) or not isinstance(x, (int, float))]
    if bad:
        raise ConfigError(source, key, f"{what} must be numbers, got {bad[0]!r}")


def _axis_values(v: Any, source: str, key: str, minimum: float | None) -> list:
    if isinstance(v, str):
        vals = parse_range(v, source, key, minimum=minimum)
    elif isinstance(v, list):
        vals = list(v)
    else:
        raise ConfigError(source, key, f"must be a list of values or a range "
                          f"({RANGE_FORMS}), got {v!r}")
    if not vals:
        raise ConfigError(source, key, "empty grid: give at least one value")
    if len({json.dumps(x, sort_keys=True, default=str) for x in vals}) != len(vals):
        raise ConfigError(source, key, f"repeats a value: {vals}")
    return vals


def _parse_axis(name: Any, raw: Any, source: str, schemes: set[str]) -> Axis:
    key = f"grid.{name}"
    if not isinstance(name, str) or not name:
        raise ConfigError(source, "grid", f"axis names must be strings, got {name!r}")
    if name in RESERVED_AXES:
        raise ConfigError(source, key, f"'{name}' is an index column, not a config key")
    if name == "neighbours":
        if isinstance(raw, dict):
            per = {}
            for s, v in raw.items():
                check_scheme(s, schemes, source, f"{key}.{s}")
                per[s] = _axis_values(v, source, f"{key}.{s}", 2)
            _numbers([x for v in per.values() for x in v], source, key, "neighbour counts")
            return Axis(name, "neighbours", per)
        vals = _axis_values(raw, source, key, 2)
        _numbers(vals, source, key, "neighbour counts")
        return Axis(name, "neighbours", vals)
    if isinstance(raw, dict):
        if not raw:
            raise ConfigError(source, key, "empty grid: give at least one labelled override set")
        named = {}
        for label, over in raw.items():
            flat = flatten(over, source, f"{key}.{label}")
            if not flat:
                raise ConfigError(source, f"{key}.{label}", "an empty override set")
            named[label] = flat
        return Axis(name, "named", list(named), named)
    return Axis(name, "key", _axis_values(raw, source, key, None))


def _parse_variants(raw: Any, source: str, schemes: set[str]) -> dict:
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        raise ConfigError(source, "variants", "must map scheme names to override sets")
    out: dict[str, list[tuple[str, dict]]] = {}
    for s, vs in raw.items():
        key = f"variants.{s}"
        check_scheme(s, schemes, source, key)
        items: list[tuple[str, dict]] = []
        if isinstance(vs, dict):
            for label, over in vs.items():
                items.append((str(label), flatten(over, source, f"{key}.{label}")))
        elif isinstance(vs, list):
            for i, over in enumerate(vs):
                flat = flatten(over, source, f"{key}[{i}]")
                label = ",".join(f"{k.rsplit('.', 1)[-1]}={v}" for k, v in flat.items()) or NO_VARIANT
                items.append((label, flat))
        else:
            raise ConfigError(source, key, "must be a list of override sets or {label: overrides}")
        if not items:
            raise ConfigError(source, key, "no variants listed (leave the scheme out instead)")
        labels = [lab for lab, _ in items]
        if len(set(labels)) != len(labels):
            raise ConfigError(source, key, f"variant labels repeat: {labels}")
        for label, flat in items:
            for k in flat:
                if not applies(k, s, schemes):
                    raise ConfigError(source, f"{key}.{label}",
                                      f"'{k}' belongs to another scheme's section")
        out[s] = items
    return out


def where(label: str | None) -> str:
    """The key prefix of a part in messages (``parts.<label>.``; none without parts)."""
    return f"parts.{label}." if label else ""


def _parse_part(d: dict, defaults: dict, source: str, rel: Path | None, label: str | None,
                schemes: set[str]) -> Part:
    pre = where(label)
    merged = {**defaults, **d}
    set_flat = flatten(defaults.get("set") or {}, source, "set")
    if "set" in d and defaults is not d:
        set_flat.update(flatten(d.get("set") or {}, source, f"{pre}set"))
    bases_raw = merged.get("base")
    if bases_raw is None:
        raise ConfigError(source, f"{pre}base", "missing: name the case file(s) to sweep")
    bases_list = bases_raw if isinstance(bases_raw, list) else [bases_raw]
    if not bases_list:
        raise ConfigError(source, f"{pre}base", "an empty list of case files")
    bases = [_resolve_path(b, source, f"{pre}base", rel) for b in bases_list]
    sch = merged.get("schemes")
    if sch is not None:
        if not isinstance(sch, list) or not sch:
            raise ConfigError(source, f"{pre}schemes", "must be a non-empty list")
        for s in sch:
            check_scheme(s, schemes, source, f"{pre}schemes")
    grid = merged.get("grid")
    if grid is not None and not isinstance(grid, dict):
        # grid: [1, 2] was called "empty", which it is not
        raise ConfigError(source, f"{pre}grid", f"must be a mapping of axes to values "
                          f"(e.g. neighbours: [10, 20, 40]), got a {type(grid).__name__}")
    if not grid:
        raise ConfigError(source, f"{pre}grid",
                          "empty grid: give at least one axis (e.g. neighbours: [10, 20, 40])")
    axes = [_parse_axis(k, v, source, schemes) for k, v in grid.items()]
    variants = _parse_variants(merged.get("variants"), source, schemes)
    refine = merged.get("refine")
    if refine is not None:
        ax = next((a for a in axes if a.name == refine), None)
        if ax is None or ax.kind == "named":
            raise ConfigError(source, f"{pre}refine",
                              f"must name a numeric grid axis, got {refine!r}")
        vals = list(ax.values.values()) if isinstance(ax.values, dict) else [ax.values]
        for v in itertools.chain.from_iterable(vals):
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ConfigError(source, f"{pre}refine",
                                  f"axis '{refine}' has a non-numeric value {v!r}")
    return Part(label, bases, list(sch) if sch else None, set_flat, axes, variants, refine)


def _check_name(name: Any, source: str) -> str:
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.-]+", name) or name in (".", ".."):
        raise ConfigError(source, "name", f"must be a plain name (letters, digits, _ . -), got {name!r}")
    return name


def _parse_file(data: dict, path: Path, registry: set[str]) -> Sweep:
    """A sweep YAML's mapping -> :class:`Sweep` (every key checked against :data:`KEYS`)."""
    source = str(path)
    for k in data:
        if k not in SPEC_KEYS:
            raise _unknown(source, str(k), k, SPEC_KEYS, "; a case file needs 'case:'")
    name = _check_name(data.get("name", path.stem), source)
    rel = path.resolve().parent
    defaults = {k: v for k, v in data.items() if k in PART_KEYS}
    if "parts" not in data:
        parts = [_parse_part(defaults, defaults, source, rel, None, registry)]
    else:
        if "grid" in data:
            raise ConfigError(source, "grid", "give either a top-level grid or parts, not both")
        raw_parts = data["parts"]
        if not isinstance(raw_parts, list) or not raw_parts:
            raise ConfigError(source, "parts", "must be a non-empty list of grids")
        parts, labels = [], []
        for i, rp in enumerate(raw_parts):
            if not isinstance(rp, dict):
                raise ConfigError(source, f"parts[{i}]", "must be a mapping")
            for k in rp:
                if k not in PART_KEYS:
                    raise _unknown(source, f"parts[{i}].{k}", k, PART_KEYS)
            label = str(rp.get("label", f"part{i + 1}"))
            if label in labels:
                raise ConfigError(source, f"parts[{i}].label", f"'{label}' repeats")
            labels.append(label)
            parts.append(_parse_part(rp, defaults, source, rel, label, registry))
    desc = data.get("description", "")
    return Sweep(name, source, parts, description=str(desc) if desc else "")


def _neighbours_option_axis(counts: list) -> Axis:
    """The neighbour axis ``--neighbours`` gives (one per part; its errors
    name the option)."""
    return Axis("neighbours", "neighbours", counts, option="--neighbours")


def load_sweep(config: str | Path | None = None, neighbours: str | None = None,
               schemes: list[str] | tuple = (), overrides: list[str] | tuple = ()) -> Sweep:
    """The sweep a ``psph sweep`` command line describes (validated; nothing resolved yet).

    Parameters
    ----------
    config : a sweep YAML, a case file (then ``neighbours`` is required) or None
        (the settling case over every scheme, P-SPH with both eps readings)
    neighbours : a range (:data:`~psph_bench.sweeps.ranges.RANGE_HELP`); with a
        sweep YAML it replaces (or adds) the ``neighbours`` axis of every part
    schemes : run only these (the index still covers the whole sweep)
    overrides : ``--set KEY=VALUE`` items, applied last to every run

    Raises
    ------
    ConfigError : anything wrong with the specification (exit 2).
    """
    registry = set(schemes_registry())
    cli_set: dict = {}
    for item in overrides or []:
        k, v = config_mod.parse_set(item)
        cli_set.update(flatten({k: v}, "--set", k) if not isinstance(v, dict)
                       else flatten(v, "--set", k, k + "."))
    counts = parse_range(neighbours, "--neighbours", minimum=2) if neighbours is not None else None
    ntag = f"neighbours_{range_tag(counts, neighbours)}" if counts is not None else ""
    if config is None:
        if counts is None:
            raise ConfigError("psph sweep", None, "give a sweep CONFIG or --neighbours "
                              f"({RANGE_FORMS})")
        part = Part(None, [CONFIG_DIR / "settling.yaml"], list(schemes_registry()), {},
                    [_neighbours_option_axis(counts)], {"psph": list(EPS_VARIANTS)}, None)
        sweep = Sweep(f"settling_{ntag}", "--neighbours", [part],
                      description="settling neighbour sweep (command line)")
    else:
        path = Path(config)
        # config.py's reader, for its messages (not found, YAML syntax, not a mapping).
        data = config_mod.load_yaml(path)
        if "case" in data:
            if counts is None:
                raise ConfigError(str(path), None, "a case config needs --neighbours "
                                  f"({RANGE_FORMS}) to sweep (or run it with psph run)")
            path = path.resolve()
            part = Part(None, [path], None, {}, [_neighbours_option_axis(counts)], {}, None)
            sweep = Sweep(f"{path.stem}_{ntag}", str(config), [part],
                          description=f"{path.stem} neighbour sweep (command line)")
        else:
            sweep = _parse_file(data, path, registry)
            if counts is not None:
                for p in sweep.parts:
                    p.axes = [a for a in p.axes if a.kind != "neighbours"]
                    p.axes.insert(0, _neighbours_option_axis(counts))
                sweep.name = f"{sweep.name}_{ntag}"
    if cli_set:
        digest = hashlib.sha1(json.dumps(cli_set, sort_keys=True, default=str).encode())
        sweep.name = f"{sweep.name}_set-{digest.hexdigest()[:6]}"
    sweep.cli_set = cli_set
    for s in schemes or []:
        check_scheme(s, registry, "--scheme", None)
    sweep.selected = list(schemes or [])
    _check_layers(sweep, registry)
    return sweep


def _check_layers(sweep: Sweep, registry: set[str]) -> None:
    """Variant, grid and --set keys must not overlap (set is overridden by all)."""
    for part in sweep.parts:
        for s in sorted(registry):
            grid_keys: dict[str, str] = {}
            for a in part.axes:
                for k in a.keys(s):
                    if k in grid_keys:
                        raise ConfigError(sweep.source, f"grid.{a.name}",
                                          f"sets '{k}' as axis '{grid_keys[k]}' does")
                    grid_keys[k] = a.name
            layers = [("grid", set(grid_keys)), ("--set", set(sweep.cli_set))]
            for label, flat in part.variants.get(s, []):
                layers.append((f"variants.{s}.{label}", set(flat)))
            for (n1, k1), (n2, k2) in itertools.combinations(layers, 2):
                both = k1 & k2
                if both and not (n1.startswith("variants") and n2.startswith("variants")):
                    k = sorted(both)[0]
                    src = "--set" if "--set" in (n1, n2) else sweep.source
                    raise ConfigError(src, k, f"is set by both {n1} and {n2} of the sweep")
