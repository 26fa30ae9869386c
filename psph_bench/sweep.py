"""Sweeps: a grid of runs, executed where not done, indexed in one table (outputs.md, "Sweeps").

A sweep is described by a sweep YAML (``configs/sweeps/*.yaml``) or built
from the command line (``psph sweep --neighbours A..B`` sweeps the settling
case over every scheme, P-SPH in both ``psph.eps_unit`` readings; ``psph
sweep CASE.yaml --neighbours A..B`` sweeps that case). The sweep YAML::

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
        100: {right.p: 0.01}
    variants:                     # optional: named override sets per scheme (column "variant")
      psph: [{psph.eps_unit: support}, {psph.eps_unit: spacing}]   # or {label: {...}, ...}
    refine: neighbours            # optional: bisect the stable range's edges (integer values)
    parts:                        # optional: several grids in one index (column "part"); each
      - label: cfl                #   item takes base/schemes/set/grid/variants/refine, and the
        grid: {time.cfl: [0.1]}   #   top-level ones are its defaults (its `set` merges over them)

Ranges (``--neighbours`` and range strings in a grid): ``A..B`` is inclusive,
about 12 log-spaced values (integers when A and B are, rounded and
deduplicated); ``A..B:STEP`` is A, A+STEP, ... up to B; ``A..B/N`` is N
log-spaced values. Keys a variant, a grid axis and ``--set`` name must not
overlap (``set`` is the fixed layer every other one overrides); an axis or
``set`` key under another scheme's section (``psph.epsilon`` for MPM) does not
apply to that scheme. Every point is resolved with :func:`psph_bench.config.load`
before anything runs, so bad input (exit 2) leaves nothing behind.

Execution: runs whose directory holds DONE are skipped (counted, no task);
the rest go to a local ``spawn`` process pool (one worker per core or
``--workers``; each worker sets ``NUMBA_NUM_THREADS=1`` before numba is
imported), or with ``--scheduler ADDRESS`` to a Dask distributed cluster; the
same task function either way, with only the resolved configuration, the
scheme name and the results root travelling; each worker writes its own run
directory. This module imports no numba at module level.

The index, ``results/sweeps/<name>/index.csv``, holds one row per *completed*
run of the sweep (any scheme, not only those a ``--scheme`` selected), is
rewritten atomically after every completed run and at the end, and so never
lists a run that is not done. ``sweep.json`` beside it says whether the
sweep is complete: ``{"complete", "expected", "done", "pending", "failed",
"interrupted", ...}``. After an interrupt (Ctrl-C cancels what has not
started, stops the workers, keeps every finished run) the same command
finishes the rest and recomputes nothing.

Refinement (``refine: neighbours``): for each (part, config, scheme, variant,
other swept values) the contiguous range of ``stable`` counts around the best
one (:func:`stable_range`) has each edge bisected on integer counts between
the last stable and the first non-stable count until they are adjacent;
those runs join the index with ``refined = True``.
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import itertools
import json
import math
import os
import re
import signal
import sys
import time
import traceback
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from psph_bench.config import CASE_KEYS, CONFIG_DIR, REPO_ROOT, ConfigError

#: The two readings of P-SPH's eps the command-line neighbour sweep runs (variants).
EPS_VARIANTS = [("support", {"psph.eps_unit": "support"}),
                ("spacing", {"psph.eps_unit": "spacing"})]
#: Values an ``A..B`` range without a step or count gives (about).
LOG_COUNT = 12
#: Label of a run without a variant.
NO_VARIANT = "default"
#: Summary numbers copied to the index after the metrics (cost and counts).
COST_COLUMNS = ("steps", "t_reached", "wall_s", "compile_s", "total_s", "n_particles",
                "neighbours_target", "neighbours_mean", "neighbours_spread",
                "particle_updates_per_s", "energy_error")
#: Shock-tube metrics, first in the index in this order.
KEY_METRICS = ("l1_rho", "l1_u", "l1_p", "l1_e", "r2_rho", "r2_u", "w_rt_rho", "w_cd_rho",
               "w_sw_rho", "w_rt_u", "w_cd_u", "w_sw_u", "precursor")
#: Seconds between plain progress lines while nothing finishes (no terminal).
HEARTBEAT_S = 60.0
_SPEC_KEYS = {"name", "description", "base", "schemes", "set", "grid", "variants", "refine",
              "parts"}
_PART_KEYS = {"label", "base", "schemes", "set", "grid", "variants", "refine"}


# ----------------------------------------------------------------------------
# Ranges


def _number(tok: str, source: str, text: str) -> int | float:
    tok = tok.strip()
    if re.fullmatch(r"[+-]?\d+", tok):
        return int(tok)
    try:
        v = float(tok)
    except ValueError:
        raise ConfigError(source, None, f"'{text}' is not a range A..B[:STEP] "
                          f"('{tok}' is not a number)") from None
    if not math.isfinite(v):
        raise ConfigError(source, None, f"'{text}': '{tok}' is not a finite number")
    return v


def _round_sig(v: float, sig: int = 4) -> float:
    if v == 0:
        return 0.0
    return round(v, sig - 1 - int(math.floor(math.log10(abs(v)))))


def parse_range(text: str, source: str = "--neighbours", key: str | None = None,
                minimum: float | None = None) -> list:
    """Expand ``A..B`` (about 12 log-spaced values), ``A..B:STEP`` or ``A..B/N``.

    Parameters
    ----------
    text : the range; A and B inclusive (B where the step lands on it)
    source, key : where it came from, for the error message
    minimum : the smallest value allowed for A (the neighbour counts: 2)

    Returns
    -------
    list of int (when A, B and STEP are integers; log-spaced integers are
    rounded and deduplicated) or float (4 significant digits when log-spaced),
    ascending.

    Raises
    ------
    ConfigError : not a range, A > B, A below ``minimum``, STEP or N not positive.
    """
    where = f"{source}" if key is None else f"{source}: key '{key}'"
    if not isinstance(text, str) or ".." not in text:
        raise ConfigError(source, key, f"'{text}' is not a range A..B[:STEP] or A..B/N")
    a_tok, rest = text.split("..", 1)
    step_tok = count_tok = None
    if ":" in rest:
        rest, step_tok = rest.split(":", 1)
    elif "/" in rest:
        rest, count_tok = rest.split("/", 1)
    if not a_tok.strip() or not rest.strip():
        raise ConfigError(source, key, f"'{text}' is an empty range (give A..B)")
    a = _number(a_tok, where, text)
    b = _number(rest, where, text)
    if a > b:
        raise ConfigError(source, key, f"'{text}' is an empty range ({a} > {b})")
    if minimum is not None and a < minimum:
        raise ConfigError(source, key, f"'{text}' starts below {minimum:g} "
                          f"(neighbour counts must be >= {minimum:g})")
    ints = isinstance(a, int) and isinstance(b, int)
    if step_tok is not None:
        step = _number(step_tok, where, text)
        if not step > 0:
            raise ConfigError(source, key, f"'{text}': the step must be > 0, got {step}")
        n = int(math.floor((b - a) / step * (1 + 1e-12) + 1e-9)) + 1
        if ints and isinstance(step, int):
            return [a + k * step for k in range(n)]
        return [round(a + k * step, 12) for k in range(n)]
    count = LOG_COUNT
    if count_tok is not None:
        c = _number(count_tok, where, text)
        if not isinstance(c, int) or c < 1:
            raise ConfigError(source, key, f"'{text}': the count after '/' must be an "
                              f"integer >= 1, got {count_tok.strip()}")
        count = c
    if a == b or count == 1:
        return [a]
    if not a > 0:
        raise ConfigError(source, key, f"'{text}': a log-spaced range needs A > 0 "
                          "(or give a step, A..B:STEP)")
    vals = [a * (b / a) ** (k / (count - 1)) for k in range(count)]
    if ints:
        out = sorted({int(round(v)) for v in vals} | {a, b})
    else:
        out = sorted({_round_sig(v) for v in vals[1:-1]} | {float(a), float(b)})
    return out


def _range_tag(values: list, text: str) -> str:
    """A short, file-name-safe label of a command-line range."""
    tag = re.sub(r"[^0-9A-Za-z.]+", "-", text.strip().replace("..", "-").replace("/", "n"))
    return tag.strip("-") or f"{values[0]}-{values[-1]}"


# ----------------------------------------------------------------------------
# The specification


@dataclass
class Axis:
    """One grid axis: a config key, the neighbour count, or a named set of overrides."""

    name: str                       # index column
    kind: str                       # "key" | "neighbours" | "named"
    values: list | dict             # list; neighbours may be {scheme: list}
    named: dict = field(default_factory=dict)   # named: label -> flat overrides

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
        return self.kind != "key" or _applies(self.name, scheme, schemes)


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


@dataclass
class Point:
    """One run of a sweep: a resolved configuration and a scheme."""

    cfg: dict
    scheme: str
    swept: dict
    part: str | None
    group: tuple
    base: Path
    variant: tuple                  # (label, flat overrides)
    combo: list                     # [(Axis, value), ...]
    refined: bool = False
    order: tuple = ()
    run_dir: Path | None = None

    @property
    def label(self) -> str:
        vals = ", ".join(f"{k}={v}" for k, v in self.swept.items()
                         if k != "part" and not (k == "variant" and v == NO_VARIANT))
        part = f"[{self.part}] " if self.part else ""
        return f"{part}{self.cfg['_name']}/{self.scheme}" + (f" {vals}" if vals else "")


def _schemes_registry() -> dict:
    from psph_bench.schemes import SCHEMES

    return SCHEMES


def _applies(dotted: str, scheme: str, schemes: set[str]) -> bool:
    """A key under another scheme's section (``psph.epsilon`` for MPM) does not apply."""
    top = dotted.split(".", 1)[0]
    return top not in schemes or top == scheme


def _flatten(d: Any, source: str, key: str, prefix: str = "") -> dict:
    """Nested override mappings -> flat dotted keys (lists and scalars are leaves)."""
    if not isinstance(d, dict):
        raise ConfigError(source, key, f"must be a mapping of config keys to values, got {d!r}")
    out: dict = {}
    for k, v in d.items():
        if not isinstance(k, str) or not k:
            raise ConfigError(source, key, f"keys must be config keys (strings), got {k!r}")
        dotted = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, source, key, dotted + "."))
        else:
            out[dotted] = v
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


def _load_yaml(path: Path) -> dict:
    from psph_bench import config as config_mod

    return config_mod._load_yaml(path)


def _parse_axis(name: Any, raw: Any, source: str, schemes: set[str]) -> Axis:
    key = f"grid.{name}"
    if not isinstance(name, str) or not name:
        raise ConfigError(source, "grid", f"axis names must be strings, got {name!r}")
    if name in ("variant", "part", "refined", "config", "scheme", "status"):
        raise ConfigError(source, key, f"'{name}' is an index column, not a config key")

    def values(v: Any, k: str) -> list:
        if isinstance(v, str):
            vals = parse_range(v, source, k, minimum=2 if name == "neighbours" else None)
        elif isinstance(v, list):
            vals = list(v)
        else:
            raise ConfigError(source, k, f"must be a list of values or a range 'A..B', got {v!r}")
        if not vals:
            raise ConfigError(source, k, "empty grid: give at least one value")
        if len({json.dumps(x, sort_keys=True, default=str) for x in vals}) != len(vals):
            raise ConfigError(source, k, f"repeats a value: {vals}")
        return vals

    if name == "neighbours":
        if isinstance(raw, dict):
            per = {}
            for s, v in raw.items():
                if s not in schemes:
                    raise ConfigError(source, f"{key}.{s}", f"unknown scheme '{s}' "
                                      f"(known: {', '.join(sorted(schemes))})")
                per[s] = values(v, f"{key}.{s}")
            vals_all = [x for v in per.values() for x in v]
            bad = [x for x in vals_all if isinstance(x, bool) or not isinstance(x, (int, float))]
            if bad:
                raise ConfigError(source, key, f"neighbour counts must be numbers, got {bad[0]!r}")
            return Axis(name, "neighbours", per)
        vals = values(raw, key)
        bad = [x for x in vals if isinstance(x, bool) or not isinstance(x, (int, float))]
        if bad:
            raise ConfigError(source, key, f"neighbour counts must be numbers, got {bad[0]!r}")
        return Axis(name, "neighbours", vals)
    if isinstance(raw, dict):
        if not raw:
            raise ConfigError(source, key, "empty grid: give at least one labelled override set")
        named = {}
        for label, over in raw.items():
            flat = _flatten(over, source, f"{key}.{label}")
            if not flat:
                raise ConfigError(source, f"{key}.{label}", "an empty override set")
            named[label] = flat
        return Axis(name, "named", list(named), named)
    return Axis(name, "key", values(raw, key))


def _parse_variants(raw: Any, source: str, schemes: set[str]) -> dict:
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        raise ConfigError(source, "variants", "must map scheme names to override sets")
    out: dict[str, list[tuple[str, dict]]] = {}
    for s, vs in raw.items():
        key = f"variants.{s}"
        if s not in schemes:
            raise ConfigError(source, key, f"unknown scheme '{s}' (known: {', '.join(sorted(schemes))})")
        items: list[tuple[str, dict]] = []
        if isinstance(vs, dict):
            for label, over in vs.items():
                items.append((str(label), _flatten(over, source, f"{key}.{label}")))
        elif isinstance(vs, list):
            for i, over in enumerate(vs):
                flat = _flatten(over, source, f"{key}[{i}]")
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
                if not _applies(k, s, schemes):
                    raise ConfigError(source, f"{key}.{label}",
                                      f"'{k}' belongs to another scheme's section")
        out[s] = items
    return out


def _parse_part(d: dict, defaults: dict, source: str, rel: Path | None, label: str | None,
                schemes: set[str]) -> Part:
    merged = dict(defaults)
    for k, v in d.items():
        merged[k] = v
    set_flat = _flatten(defaults.get("set") or {}, source, "set")
    if "set" in d and defaults is not d:
        set_flat.update(_flatten(d.get("set") or {}, source, f"{_where(label)}set"))
    bases_raw = merged.get("base")
    if bases_raw is None:
        raise ConfigError(source, f"{_where(label)}base", "missing: name the case file(s) to sweep")
    bases_list = bases_raw if isinstance(bases_raw, list) else [bases_raw]
    if not bases_list:
        raise ConfigError(source, f"{_where(label)}base", "an empty list of case files")
    bases = [_resolve_path(b, source, f"{_where(label)}base", rel) for b in bases_list]
    sch = merged.get("schemes")
    if sch is not None:
        if not isinstance(sch, list) or not sch:
            raise ConfigError(source, f"{_where(label)}schemes", "must be a non-empty list")
        for s in sch:
            if s not in schemes:
                raise ConfigError(source, f"{_where(label)}schemes", f"unknown scheme '{s}' "
                                  f"(known: {', '.join(sorted(schemes))})")
    grid = merged.get("grid")
    if not isinstance(grid, dict) or not grid:
        raise ConfigError(source, f"{_where(label)}grid",
                          "empty grid: give at least one axis (e.g. neighbours: [10, 20, 40])")
    axes = [_parse_axis(k, v, source, schemes) for k, v in grid.items()]
    variants = _parse_variants(merged.get("variants"), source, schemes)
    refine = merged.get("refine")
    if refine is not None:
        ax = next((a for a in axes if a.name == refine), None)
        if ax is None or ax.kind == "named":
            raise ConfigError(source, f"{_where(label)}refine",
                              f"must name a numeric grid axis, got {refine!r}")
        vals = list(ax.values.values()) if isinstance(ax.values, dict) else [ax.values]
        for v in itertools.chain.from_iterable(vals):
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ConfigError(source, f"{_where(label)}refine",
                                  f"axis '{refine}' has a non-numeric value {v!r}")
    return Part(label, bases, list(sch) if sch else None, set_flat, axes, variants, refine)


def _where(label: str | None) -> str:
    return f"parts.{label}." if label else ""


def _check_name(name: Any, source: str) -> str:
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.-]+", name) or name in (".", ".."):
        raise ConfigError(source, "name", f"must be a plain name (letters, digits, _ . -), got {name!r}")
    return name


def load_sweep(config: str | Path | None = None, neighbours: str | None = None,
               schemes: list[str] | tuple = (), overrides: list[str] | tuple = ()) -> Sweep:
    """The sweep a ``psph sweep`` command line describes (validated; nothing resolved yet).

    Parameters
    ----------
    config : a sweep YAML, a case file (then ``neighbours`` is required) or None
        (the settling case over every scheme, P-SPH with both eps readings)
    neighbours : ``A..B[:STEP]`` or ``A..B/N``; with a sweep YAML it replaces
        (or adds) the ``neighbours`` axis of every part
    schemes : run only these (the index still covers the whole sweep)
    overrides : ``--set KEY=VALUE`` items, applied last to every run

    Raises
    ------
    ConfigError : anything wrong with the specification (exit 2).
    """
    from psph_bench import config as config_mod

    registry = set(_schemes_registry())
    cli_set: dict = {}
    for item in overrides or []:
        k, v = config_mod.parse_set(item)
        cli_set.update(_flatten({k: v}, "--set", k) if not isinstance(v, dict)
                       else _flatten(v, "--set", k, k + "."))
    counts = parse_range(neighbours, "--neighbours", minimum=2) if neighbours is not None else None
    ntag = f"neighbours_{_range_tag(counts, neighbours)}" if counts is not None else ""
    if config is None:
        if counts is None:
            raise ConfigError("psph sweep", None, "give a sweep CONFIG or --neighbours A..B")
        base = CONFIG_DIR / "settling.yaml"
        part = Part(None, [base], list(_schemes_registry()), {},
                    [Axis("neighbours", "neighbours", counts)],
                    {"psph": list(EPS_VARIANTS)}, None)
        sweep = Sweep(f"settling_{ntag}", "--neighbours", [part],
                      description="settling neighbour sweep (command line)")
    else:
        path = Path(config)
        source = str(path)
        data = _load_yaml(path)
        if "case" in data:
            if counts is None:
                raise ConfigError(source, None, "a case config needs --neighbours A..B to sweep "
                                  "(or run it with psph run)")
            path = path.resolve()
            part = Part(None, [path], None, {}, [Axis("neighbours", "neighbours", counts)], {}, None)
            sweep = Sweep(f"{path.stem}_{ntag}", source, [part],
                          description=f"{path.stem} neighbour sweep (command line)")
        else:
            unknown = set(data) - _SPEC_KEYS
            if unknown:
                k = sorted(unknown)[0]
                raise ConfigError(source, k, f"unknown sweep key (a sweep YAML takes "
                                  f"{', '.join(sorted(_SPEC_KEYS))}; a case file needs 'case:')")
            name = _check_name(data.get("name", path.stem), source)
            rel = path.resolve().parent
            defaults = {k: v for k, v in data.items() if k in _PART_KEYS}
            if "parts" in data:
                if "grid" in data:
                    raise ConfigError(source, "grid", "give either a top-level grid or parts, not both")
                raw_parts = data["parts"]
                if not isinstance(raw_parts, list) or not raw_parts:
                    raise ConfigError(source, "parts", "must be a non-empty list of grids")
                parts, labels = [], []
                for i, rp in enumerate(raw_parts):
                    if not isinstance(rp, dict):
                        raise ConfigError(source, f"parts[{i}]", "must be a mapping")
                    bad = set(rp) - _PART_KEYS
                    if bad:
                        raise ConfigError(source, f"parts[{i}].{sorted(bad)[0]}",
                                          f"unknown key (a part takes {', '.join(sorted(_PART_KEYS))})")
                    label = str(rp.get("label", f"part{i + 1}"))
                    if label in labels:
                        raise ConfigError(source, f"parts[{i}].label", f"'{label}' repeats")
                    labels.append(label)
                    parts.append(_parse_part(rp, defaults, source, rel, label, registry))
            else:
                parts = [_parse_part(defaults, defaults, source, rel, None, registry)]
            if counts is not None:
                for p in parts:
                    p.axes = [a for a in p.axes if a.kind != "neighbours"]
                    p.axes.insert(0, Axis("neighbours", "neighbours", counts))
                name = f"{name}_{ntag}"
            desc = data.get("description", "")
            sweep = Sweep(name, source, parts, description=str(desc) if desc else "")
    if cli_set:
        digest = hashlib.sha1(json.dumps(cli_set, sort_keys=True, default=str).encode())
        sweep.name = f"{sweep.name}_set-{digest.hexdigest()[:6]}"
    sweep.cli_set = cli_set
    for s in schemes or []:
        if s not in registry:
            raise ConfigError("--scheme", None, f"unknown scheme '{s}' (known: {', '.join(sorted(registry))})")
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


# ----------------------------------------------------------------------------
# Expansion: every point resolved (and so validated) before anything runs


def _resolve(sweep: Sweep, base: Path, scheme: str, entries: list[tuple[str, Any, str, str]],
             swept: dict) -> dict:
    """config.load of one point; ``entries`` = (dotted key, value, source, key as reported)."""
    from psph_bench import config as config_mod

    extra: dict = {}
    origin: dict[str, tuple[str, str]] = {}
    nb = None
    for k, v, src, shown in entries:
        if k.startswith("neighbours."):
            if k == f"neighbours.{scheme}":
                nb = v
                origin[k] = (src, shown)
            continue
        extra[k] = v
        origin[k] = (src, shown)
    extra["schemes"] = [scheme]
    if nb is not None:
        extra["neighbours"] = {scheme: nb}
    point = ", ".join(f"{k}={v}" for k, v in swept.items())

    def find(key: str | None) -> tuple[str, str] | None:
        if not key:
            return None
        if key in origin:
            return origin[key]
        return next((o for k, o in origin.items()
                     if key.startswith(k + ".") or k.startswith(key + ".")), None)

    try:
        cfg = config_mod.load(base, None, extra)
    except ConfigError as exc:
        where = find(exc.key)
        if where is None:
            src = sweep.source if exc.source == "sweep" else exc.source
            raise ConfigError(src, exc.key, f"{exc.problem} (sweep {sweep.name}: the run "
                              f"{scheme}, {point})") from None
        raise ConfigError(where[0], where[1], f"{exc.problem} (the run {scheme} of {base.name}, "
                          f"{point})") from None
    for k, (src, shown) in origin.items():
        top = k.split(".", 1)[0]
        for case, keys in CASE_KEYS.items():
            if case != cfg["case"] and top in keys and top not in CASE_KEYS.get(cfg["case"], ()):
                raise ConfigError(src, shown, f"does not apply to case '{cfg['case']}' "
                                  f"({base.name})")
    cfg["_swept"] = dict(swept)
    return cfg


def _make_point(sweep: Sweep, part: Part, base: Path, scheme: str, variant: tuple[str, dict],
                combo: list[tuple[Axis, Any]], refined: bool, order: tuple,
                registry: set[str]) -> Point:
    pre = _where(part.label)
    entries: list[tuple[str, Any, str, str]] = []
    for k, v in part.set.items():
        if _applies(k, scheme, registry) and k not in sweep.cli_set:
            entries.append((k, v, sweep.source, f"{pre}set.{k}"))
    for k, v in variant[1].items():
        entries.append((k, v, sweep.source, f"{pre}variants.{scheme}.{variant[0]}.{k}"))
    swept: dict = {} if part.label is None else {"part": part.label}
    for axis, value in combo:
        swept[axis.name] = value
        for k, v in axis.overrides(scheme, value).items():
            shown = (f"{pre}grid.{axis.name}.{value}.{k}" if axis.kind == "named"
                     else f"{pre}grid.{axis.name}")
            entries.append((k, v, sweep.source, shown))
    for k, v in sweep.cli_set.items():
        entries.append((k, v, "--set", k))
    swept["variant"] = variant[0]
    cfg = _resolve(sweep, base, scheme, entries, swept)
    group_vals = tuple((a.name, json.dumps(v, default=str)) for a, v in combo
                       if a.name != part.refine)
    group = (part.label, cfg["_name"], scheme, variant[0], group_vals)
    return Point(cfg=cfg, scheme=scheme, swept=swept, part=part.label, group=group, base=base,
                 variant=variant, combo=list(combo), refined=refined, order=order)


def expand(sweep: Sweep, root: Path | None = None) -> list[Point]:
    """Every grid point of the sweep (all schemes), resolved; with ``root``, its run directory.

    Points of different parts may share a run (Sod at CFL 0.3 is also Sod at
    pressure ratio 10): the run is done once and indexed once per point.
    """
    registry = set(_schemes_registry())
    points: list[Point] = []
    for pi, part in enumerate(sweep.parts):
        for bi, base in enumerate(part.bases):
            from psph_bench import config as config_mod

            if part.schemes is None:
                schemes = list(config_mod._load_yaml(base).get("schemes")
                               or config_mod.defaults()["schemes"])
            else:
                schemes = part.schemes
            for si, scheme in enumerate(schemes):
                axes = [a for a in part.axes if a.applies_to(scheme, registry)]
                for a in axes:
                    if isinstance(a.values, dict) and scheme not in a.values:
                        raise ConfigError(sweep.source, f"grid.{a.name}",
                                          f"no values for scheme '{scheme}'")
                for vi, variant in enumerate(part.variants.get(scheme, [(NO_VARIANT, {})])):
                    value_lists = [[(a, v) for v in a.values_for(scheme)] for a in axes]
                    rests: dict[str, int] = {}
                    for ci, combo in enumerate(itertools.product(*value_lists)):
                        order = (pi, bi, si, vi)
                        refine_vals = [v for a, v in combo if a.name == part.refine]
                        if refine_vals:
                            rest = json.dumps([v for a, v in combo if a.name != part.refine],
                                              default=str)
                            order = (*order, rests.setdefault(rest, len(rests)),
                                     float(refine_vals[0]))
                        else:
                            order = (*order, ci, 0.0)
                        points.append(_make_point(sweep, part, base, scheme, variant,
                                                  list(combo), False, order, registry))
    if root is not None:
        from psph_bench.runner import run_dir_for

        for p in points:
            p.run_dir = run_dir_for(p.cfg, p.scheme, root)[0]
    return points


# ----------------------------------------------------------------------------
# Stability range and refinement


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def stable_range(rows, key: str = "neighbours", metric: str | None = None):
    """The contiguous range of ``stable`` values of ``key`` around the best one.

    Parameters
    ----------
    rows : iterable of mappings (or a pandas DataFrame) of one scheme/variant/...
        with ``key``, ``status`` and the metric column
    key : the swept column (the neighbour count)
    metric : ``order_parameter_final`` (lower is better) or ``r2_rho`` (higher is
        better); None picks the first of them that a stable row has finite

    Returns
    -------
    (lo, hi, best) : the range's ends and the best value; (None, None, None)
        when no row is stable. Without a usable metric the best is the middle
        stable value. Rows repeating a value of ``key`` count once (the first).
    """
    if hasattr(rows, "to_dict"):
        rows = rows.to_dict("records")
    by: dict = {}
    for r in rows:
        v = r.get(key)
        if not _finite(v) or v in by:
            continue
        by[v] = r
    vals = sorted(by)
    stable = [v for v in vals if by[v].get("status") == "stable"]
    if not stable:
        return None, None, None
    if metric is None:
        for cand in ("order_parameter_final", "r2_rho"):
            if any(_finite(by[v].get(cand)) for v in stable):
                metric = cand
                break
    scored = [v for v in stable if metric and _finite(by[v].get(metric))]
    if scored:
        sign = 1.0 if metric.startswith("order_parameter") else -1.0
        best = min(scored, key=lambda v: (sign * by[v][metric], v))
    else:
        best = stable[(len(stable) - 1) // 2]
    i = j = vals.index(best)
    while i > 0 and by[vals[i - 1]].get("status") == "stable":
        i -= 1
    while j < len(vals) - 1 and by[vals[j + 1]].get("status") == "stable":
        j += 1
    return vals[i], vals[j], best


def _between(a: float, b: float) -> int | None:
    """The middle integer strictly between a < b (None if there is none)."""
    lo = math.floor(a) + 1
    hi = math.ceil(b) - 1
    if lo > hi:
        return None
    return (lo + hi) // 2


def refinement_candidates(rows, key: str = "neighbours") -> list[int]:
    """The next counts to run: the integer midpoints of the stable range's open edges."""
    if hasattr(rows, "to_dict"):
        rows = rows.to_dict("records")
    lo, hi, _ = stable_range(rows, key)
    if lo is None:
        return []
    tested = sorted({r[key] for r in rows if _finite(r.get(key))})
    out = []
    below = [v for v in tested if v < lo]
    if below:
        m = _between(below[-1], lo)
        if m is not None:
            out.append(m)
    above = [v for v in tested if v > hi]
    if above:
        m = _between(hi, above[0])
        if m is not None:
            out.append(m)
    return out


# ----------------------------------------------------------------------------
# Index rows


def _scalar(v: Any) -> bool:
    return v is None or isinstance(v, (bool, int, float))


def _row(point: Point, summary: dict, root: Path) -> dict:
    row: dict = {}
    if point.part is not None:
        row["part"] = point.part
    row["config"] = summary.get("config", point.cfg["_name"])
    row["scheme"] = point.scheme
    row["variant"] = point.swept.get("variant", NO_VARIANT)
    for k, v in point.swept.items():
        if k not in ("part", "variant"):
            row[k] = v if _scalar(v) or isinstance(v, str) else json.dumps(v)
    row["refined"] = point.refined
    for k in ("status", "status_reason", "status_time"):
        row[k] = summary.get(k)
    metrics = summary.get("metrics") or {}
    for k in KEY_METRICS:
        if k in metrics:
            row[k] = metrics[k]
    for k, v in metrics.items():
        if k not in row and _scalar(v):
            row[k] = v
    for k, v in (summary.get("order_parameter") or {}).items():
        if _scalar(v):
            row[f"order_parameter_{k}"] = v
    for k, v in (summary.get("settling") or {}).items():
        if _scalar(v) and k not in row:
            row[k] = v
    for k in COST_COLUMNS:
        row[k] = summary.get(k)
    run_dir = point.run_dir or Path(summary.get("run_dir", ""))
    try:
        row["run_dir"] = run_dir.relative_to(root).as_posix()
    except ValueError:
        row["run_dir"] = str(run_dir)
    row["hash"] = summary.get("hash", run_dir.name)
    row["code_version"] = summary.get("code_version")
    return row


LEAD = ["part", "config", "scheme", "variant"]
STATUS = ["refined", "status", "status_reason", "status_time"]
TRAIL = ["run_dir", "hash", "code_version"]


def _frame(rows: list[dict], sweep: Sweep):
    import pandas as pd

    df = pd.DataFrame(rows)
    if df.empty:
        lead = LEAD if any(p.label for p in sweep.parts) else LEAD[1:]
        swept = [c for c in sweep.columns if c not in LEAD]
        return pd.DataFrame(columns=lead + swept + STATUS + TRAIL)
    swept = [c for c in sweep.columns if c in df.columns and c not in LEAD]
    first = [c for c in LEAD if c in df.columns] + swept + [c for c in STATUS if c in df.columns]
    last = [c for c in TRAIL if c in df.columns]
    middle = [c for c in df.columns if c not in first and c not in last]
    return df[first + middle + last]


class _State:
    """The sweep's points, the summaries of its completed runs, failures, the index files."""

    def __init__(self, sweep: Sweep, root: Path, points: list[Point]):
        self.sweep = sweep
        self.root = root
        self.dir = root / "sweeps" / sweep.name
        self.points: list[Point] = []
        self.keys: set[tuple] = set()
        self.done: dict[Path, dict] = {}
        self.failed: dict[Path, str] = {}
        self.pending_refine = 0
        self.interrupted = False
        for p in points:
            self.add_point(p)

    @staticmethod
    def _key(p: Point) -> tuple:
        return (p.group, json.dumps(p.swept, sort_keys=True, default=str))

    def add_point(self, p: Point) -> bool:
        """Add ``p`` unless the same point is there already (returns whether it was added)."""
        k = self._key(p)
        if k in self.keys:
            return False
        self.keys.add(k)
        self.points.append(p)
        return True

    def has_point(self, p: Point) -> bool:
        return self._key(p) in self.keys

    def finish(self, run_dir: Path, summary: dict) -> None:
        self.done[run_dir] = summary
        self.failed.pop(run_dir, None)

    def rows(self) -> list[dict]:
        pts = sorted((p for p in self.points if p.run_dir in self.done),
                     key=lambda p: (p.order, p.refined))
        return [_row(p, self.done[p.run_dir], self.root) for p in pts]

    def group_rows(self, group: tuple) -> list[dict]:
        return [_row(p, self.done[p.run_dir], self.root) for p in self.points
                if p.group == group and p.run_dir in self.done]

    def runs(self) -> set[Path]:
        return {p.run_dir for p in self.points}

    def write(self, final: bool = False) -> dict:
        """index.csv (completed runs only) and sweep.json, each written atomically."""
        from psph_bench import io

        self.dir.mkdir(parents=True, exist_ok=True)
        rows = self.rows()
        io.atomic_write_text(self.dir / "index.csv", _frame(rows, self.sweep).to_csv(index=False))
        runs = self.runs()
        done = len(runs & set(self.done))
        info = {
            "name": self.sweep.name, "source": self.sweep.source,
            "description": self.sweep.description,
            "complete": bool(final and not self.interrupted and done == len(runs)
                             and not self.failed and not self.pending_refine),
            "expected": len(runs), "done": done, "pending": len(runs) - done,
            "rows": len(rows), "pending_refinement": self.pending_refine,
            "failed": sorted(_rel(d, self.root) for d in self.failed),
            "interrupted": self.interrupted,
            "updated": time.strftime("%Y-%m-%dT%H:%M:%S"),
            "index": "index.csv",
        }
        io.atomic_write_text(self.dir / "sweep.json", json.dumps(info, indent=1) + "\n")
        return info


def _rel(d: Path, root: Path) -> str:
    try:
        return d.relative_to(root).as_posix()
    except ValueError:
        return str(d)


# ----------------------------------------------------------------------------
# The task and its executors


def _limit_threads(ignore_sigint: bool = False) -> None:
    """One numba thread per worker; set before numba is imported where it is not yet."""
    if "numba" not in sys.modules:
        os.environ["NUMBA_NUM_THREADS"] = "1"
    if ignore_sigint:  # the parent handles Ctrl-C and stops the workers
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    import numba

    try:
        numba.set_num_threads(1)
    except (ValueError, RuntimeError):  # pragma: no cover - numba without threading layer
        pass


def _init_local_worker() -> None:
    _limit_threads(ignore_sigint=True)


def run_task(cfg: dict, scheme: str, root: str, expect: dict | None = None) -> dict:
    """The sweep's task (local pool and Dask alike): one run, its directory written here.

    ``expect`` (``{"hash", "code_version"}`` of the submitting process): a
    worker whose code gives another run directory (another code version, e.g.
    a stale install on a cluster node) refuses to run rather than write a run
    the sweep would not find.

    Returns ``{"ok": True, "summary": ...}`` or, for an unclassified error (a
    bug), ``{"ok": False, "error": traceback}``; the run directory then has no DONE.
    """
    _limit_threads()
    from psph_bench import io
    from psph_bench.runner import run_dir_for, run_one

    if expect is not None:
        mine = run_dir_for(cfg, scheme, Path(root))[0].name
        if mine != expect["hash"]:
            return {"ok": False, "error": (
                f"CodeVersionMismatch: this worker (code {io.code_version()}) would write run "
                f"{mine}, the sweep expects {expect['hash']} (code {expect['code_version']}); "
                "run the same code everywhere and rerun the sweep")}
    try:
        return {"ok": True, "summary": run_one(cfg, scheme, Path(root))}
    except Exception:
        err = traceback.format_exc()
        try:  # keep the traceback beside the incomplete run (redone next time)
            from psph_bench import io
            from psph_bench.runner import run_dir_for

            run_dir = run_dir_for(cfg, scheme, Path(root))[0]
            if run_dir.is_dir() and not (run_dir / "DONE").exists():
                io.atomic_write_text(run_dir / "error.txt", err)
        except Exception:  # pragma: no cover - the error itself matters more
            pass
        return {"ok": False, "error": err}


def _expect(point: Point) -> dict:
    from psph_bench import io

    return {"hash": point.run_dir.name, "code_version": io.code_version()}


class _LocalBackend:
    def __init__(self, workers: int):
        self.workers = workers
        self.pool: cf.ProcessPoolExecutor | None = None
        self.where = f"{workers} local worker{'s' if workers != 1 else ''}"

    def submit(self, point: Point, root: Path):
        import multiprocessing

        if self.pool is None or getattr(self.pool, "_broken", False):
            if self.pool is not None:
                self.pool.shutdown(wait=False, cancel_futures=True)
            self.pool = cf.ProcessPoolExecutor(
                max_workers=self.workers, mp_context=multiprocessing.get_context("spawn"),
                initializer=_init_local_worker)
        return self.pool.submit(run_task, point.cfg, point.scheme, str(root), _expect(point))

    def wait(self, futures, timeout: float):
        done, _ = cf.wait(futures, timeout=timeout, return_when=cf.FIRST_COMPLETED)
        return done

    def abort(self, futures) -> None:
        for f in futures:
            f.cancel()
        if self.pool is not None:
            procs = list(getattr(self.pool, "_processes", {}).values())
            self.pool.shutdown(wait=False, cancel_futures=True)
            for p in procs:  # running tasks: stop them (their run directories lack DONE)
                if p.is_alive():
                    p.terminate()
            for p in procs:
                p.join(timeout=5)
            self.pool = None

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=True)
            self.pool = None


class _DaskBackend:
    def __init__(self, address: str):
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover - a declared dependency
            raise ConfigError("--scheduler", None, "needs dask.distributed "
                              "(pip install distributed)") from None
        try:
            self.client = Client(address, timeout="5s", set_as_default=False)
        except Exception as exc:
            raise ConfigError("--scheduler", None,
                              f"cannot reach Dask scheduler at {address}: {exc}") from None
        self.where = f"Dask scheduler {address}"
        try:
            if not self.client.scheduler_info().get("workers"):
                self.where += " (no workers connected yet: the runs wait for them)"
        except Exception:  # pragma: no cover - informational only
            pass

    def submit(self, point: Point, root: Path):
        key = f"psph-run-{point.cfg['_name']}-{point.scheme}-{point.run_dir.name}-{uuid.uuid4().hex[:6]}"
        return self.client.submit(run_task, point.cfg, point.scheme, str(root), _expect(point),
                                  key=key, pure=False)

    def wait(self, futures, timeout: float):
        deadline = time.monotonic() + timeout
        while True:  # poll: distributed.wait would look for a default client
            done = {f for f in futures if f.done()}
            if done or time.monotonic() >= deadline:
                return done
            time.sleep(0.05)

    def abort(self, futures) -> None:
        try:
            self.client.cancel(list(futures), force=True)
        finally:
            self.close()

    def close(self) -> None:
        if self.client is not None:
            self.client.close()
            self.client = None


# ----------------------------------------------------------------------------
# Progress


class _Progress:
    """A rich bar with one line per finished run on a terminal; plain lines otherwise."""

    COLOURS = {"stable": "green", "inaccurate": "yellow", "unstable": "red",
               "infeasible": "magenta", "timeout": "red", "failed": "bold red"}

    def __init__(self, name: str, quiet: bool):
        self.name = name
        self.quiet = quiet
        self.total = 0
        self.done = 0
        self.bar = None
        self.t0 = time.perf_counter()
        self.last = self.t0

    def __enter__(self):
        if not self.quiet and sys.stderr.isatty():
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
            )

            self.bar = Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                                MofNCompleteColumn(), TimeElapsedColumn(),
                                TextColumn("{task.fields[note]}"),
                                console=Console(stderr=True), transient=False)
            self.bar.__enter__()
            self.task = self.bar.add_task(f"sweep {self.name}", total=0, note="")
        return self

    def say(self, msg: str) -> None:
        if self.quiet:
            return
        if self.bar is not None:
            self.bar.console.print(msg, highlight=False, markup=False)
        else:
            print(f"[sweep {self.name}] {msg}", file=sys.stderr, flush=True)

    def add(self, n: int) -> None:
        self.total += n
        if self.bar is not None:
            self.bar.update(self.task, total=self.total)

    def finished(self, point: Point, status: str, detail: str) -> None:
        self.done += 1
        self.last = time.perf_counter()
        if self.quiet:
            return
        msg = f"{self.done}/{self.total} {point.label}: {status}" + (f" ({detail})" if detail else "")
        if self.bar is not None:
            from rich.text import Text

            self.bar.console.print(Text(f"{point.label}: ", end="")
                                   + Text(status, style=self.COLOURS.get(status, ""))
                                   + Text(f" ({detail})" if detail else ""))
            self.bar.update(self.task, completed=self.done, note=f"last: {status}")
        else:
            self.say(msg)

    def tick(self, unfinished: int) -> None:
        now = time.perf_counter()
        if self.quiet or self.bar is not None or now - self.last < HEARTBEAT_S:
            return
        self.last = now
        self.say(f"{self.done}/{self.total} done, {unfinished} running or queued "
                 f"({now - self.t0:.0f} s)")

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.__exit__(*exc)
        return False


# ----------------------------------------------------------------------------
# Running


def _detail(summary: dict) -> str:
    bits = []
    m = summary.get("metrics") or {}
    op = summary.get("order_parameter") or {}
    if _finite(m.get("r2_rho")):
        bits.append(f"r2 rho {m['r2_rho']:.4f}")
    if _finite(op.get("final")):
        bits.append(f"order {op['final']:.2f} %")
    if _finite(summary.get("total_s")):
        bits.append(f"{summary['total_s']:.1f} s")
    if summary.get("status") != "stable" and summary.get("status_reason"):
        bits.append(str(summary["status_reason"])[:100])
    return ", ".join(bits)


def _execute(todo: list[Point], backend, state: _State, progress: _Progress) -> tuple[int, int]:
    """Run each run directory of ``todo`` once; rewrite the index after each. Returns (ran, failed)."""
    first: dict[Path, Point] = {}
    for p in todo:
        first.setdefault(p.run_dir, p)
    if not first:
        return 0, 0
    futures = {backend.submit(p, state.root): p for p in first.values()}
    ran = failed = 0
    try:
        while futures:
            done = backend.wait(list(futures), timeout=5.0)
            if not done:
                progress.tick(len(futures))
                continue
            for fut in done:
                point = futures.pop(fut)
                try:
                    out = fut.result()
                except Exception as exc:  # a dead worker, a cancelled task
                    out = {"ok": False, "error": "".join(traceback.format_exception(exc))}
                if out.get("ok"):
                    ran += 1
                    summary = out["summary"]
                    state.finish(point.run_dir, summary)
                    progress.finished(point, summary.get("status", "?"), _detail(summary))
                else:
                    failed += 1
                    state.failed[point.run_dir] = out.get("error", "")
                    err = out.get("error", "").strip().splitlines()
                    progress.finished(point, "failed", err[-1] if err else "")
                state.write()
    except KeyboardInterrupt:
        backend.abort(list(futures))
        raise
    return ran, failed


def _refine_round(state: _State, sweep: Sweep, registry: set[str],
                  selected: set[str] | None) -> list[Point]:
    """The refinement points to run next; those whose run is done join the index at once.

    ``selected``: the schemes this command runs (None: all); refinements of
    other schemes that are not done count as pending (``state.pending_refine``).
    """
    from psph_bench.runner import load_summary, run_dir_for

    needed: list[Point] = []
    state.pending_refine = 0
    groups: dict[tuple, Point] = {}
    for p in state.points:
        if not p.refined:
            groups.setdefault(p.group, p)
    parts = {pp.label: pp for pp in sweep.parts}
    for group, template in groups.items():
        part = parts[template.part]
        key = part.refine
        if not key or not any(a.name == key for a, _ in template.combo):
            continue
        mine = selected is None or template.scheme in selected
        if any(p.run_dir not in state.done for p in state.points
               if p.group == group and not p.refined):
            state.pending_refine += 0 if mine else 1
            continue  # this group's grid is not complete: refine it later
        for _ in range(256):  # each pass tests counts strictly inside an open edge
            progressed = blocked = False
            for value in refinement_candidates(state.group_rows(group), key):
                combo = [(a, value if a.name == key else v) for a, v in template.combo]
                order = (*template.order[:-1], float(value))
                p = _make_point(sweep, part, template.base, template.scheme, template.variant,
                                combo, True, order, registry)
                p.run_dir = run_dir_for(p.cfg, p.scheme, state.root)[0]
                if p.run_dir in state.failed:
                    continue  # a crashed run leaves its edge open (reported as failed)
                state.add_point(p)
                if p.run_dir not in state.done:
                    s = load_summary(p.run_dir)
                    if s is not None:
                        state.finish(p.run_dir, s)
                if p.run_dir in state.done:
                    progressed = True
                elif mine:
                    needed.append(p)
                    blocked = True
                else:
                    state.pending_refine += 1
                    blocked = True
            if blocked or not progressed:
                break
    return needed


def run_sweep(config: str | Path | None, neighbours: str | None = None,
              schemes: list[str] | tuple = (), overrides: list[str] | tuple = (),
              workers: int | None = None, scheduler: str | None = None,
              root: Path | None = None, quiet: bool = False) -> dict:
    """Expand a sweep, run what is not done, write ``results/sweeps/<name>/index.csv``.

    Parameters
    ----------
    config, neighbours, schemes, overrides : as :func:`load_sweep`
    workers : local worker processes (default: one per core)
    scheduler : a Dask scheduler address (then no local pool)
    root : the results root
    quiet : no progress output

    Returns
    -------
    dict : ``name``, ``index`` (path of index.csv), ``runs`` (runs this command
        considered: the selected grid points and refinements), ``ran``,
        ``skipped`` (already done), ``failed`` (unclassified errors: bugs),
        ``complete``, ``refined`` (refinement runs considered), ``failures``
        ({run_dir: last line of the error}).

    Raises
    ------
    ConfigError : bad input, before anything is written (exit 2).
    KeyboardInterrupt : after cancelling what had not run and writing the
        index of the finished runs (sweep.json: complete false).
    """
    from psph_bench.runner import load_summary, results_root

    root = results_root(root)
    if workers is not None and workers < 1:
        raise ConfigError("--workers", None, f"must be >= 1, got {workers}")
    if workers is not None and scheduler:
        raise ConfigError("--workers", None, "give --workers (local pool) or --scheduler "
                          "(Dask), not both")
    sweep = load_sweep(config, neighbours, schemes, overrides)
    registry = set(_schemes_registry())
    points = expand(sweep, root)
    selected = set(sweep.selected) or None
    mine = [p for p in points if selected is None or p.scheme in selected]
    if not mine:
        raise ConfigError("--scheme", None, f"sweep {sweep.name} runs none of "
                          f"{', '.join(sweep.selected)}")
    backend: Any = _DaskBackend(scheduler) if scheduler else None
    # Nothing has been written before this point.
    state = _State(sweep, root, points)
    for d in state.runs():
        s = load_summary(d)
        if s is not None:
            state.finish(d, s)
    my_runs = {p.run_dir for p in mine}
    todo = [p for p in mine if p.run_dir not in state.done]
    skipped = len(my_runs & set(state.done))
    ran = failed = 0
    state.write()
    try:
        with _Progress(sweep.name, quiet) as progress:
            n_todo = len({p.run_dir for p in todo})
            progress.add(n_todo)
            if todo and backend is None:
                backend = _LocalBackend(workers or os.cpu_count() or 1)
            progress.say(f"{len(my_runs)} runs: {skipped} already done, {n_todo} to run"
                         + (f" on {backend.where}" if todo else ""))
            r, f = _execute(todo, backend, state, progress)
            ran, failed = ran + r, failed + f
            while any(p.refine for p in sweep.parts):
                before = state.runs()
                nxt = _refine_round(state, sweep, registry, selected)
                fresh = {p.run_dir for p in state.points
                         if p.refined and (selected is None or p.scheme in selected)}
                fresh -= before | my_runs
                skipped += len(fresh & set(state.done))
                my_runs |= fresh
                if not nxt:
                    break
                if backend is None:
                    backend = _LocalBackend(workers or os.cpu_count() or 1)
                progress.add(len({p.run_dir for p in nxt}))
                progress.say(f"refining: {len(nxt)} run(s) at the stable-range edges")
                r, f = _execute(nxt, backend, state, progress)
                ran, failed = ran + r, failed + f
    except KeyboardInterrupt:
        state.interrupted = True
        state.write()
        if backend is not None:
            backend.close()
        raise
    finally:
        if backend is not None and not state.interrupted:
            backend.close()
    info = state.write(final=True)
    failures = {_rel(d, root): (e.strip().splitlines() or [""])[-1]
                for d, e in state.failed.items()}
    if failures and not quiet:
        for i, (d, e) in enumerate(state.failed.items()):
            if i == 0:
                print(f"run {_rel(d, root)} failed (a bug, not a stability outcome):\n{e}",
                      file=sys.stderr)
            else:
                print(f"run {_rel(d, root)} failed: {failures[_rel(d, root)]} "
                      f"(traceback in {_rel(d, root)}/error.txt)", file=sys.stderr)
    refined = {p.run_dir for p in state.points if p.refined} & my_runs
    return {"name": sweep.name, "index": str(state.dir / "index.csv"), "runs": len(my_runs),
            "ran": ran, "skipped": skipped, "failed": failed, "complete": info["complete"],
            "refined": len(refined), "failures": failures}


def collect(sweep: Sweep | str | Path, root: Path):
    """The index of a sweep from the run directories alone (nothing runs, nothing is written).

    Parameters
    ----------
    sweep : a :class:`Sweep` or the path of a sweep YAML
    root : the results root

    Returns
    -------
    pandas.DataFrame : the rows :func:`run_sweep` would write (completed runs,
        refinements included as far as they are done).
    """
    from psph_bench.runner import load_summary

    if not isinstance(sweep, Sweep):
        sweep = load_sweep(sweep)
    root = Path(root)
    state = _State(sweep, root, expand(sweep, root))
    for d in state.runs():
        s = load_summary(d)
        if s is not None:
            state.finish(d, s)
    if any(p.refine for p in sweep.parts):
        _refine_round(state, sweep, set(_schemes_registry()), selected=set())
    return _frame(state.rows(), sweep)


def index_path(root: Path, name: str) -> Path:
    """``<root>/sweeps/<name>/index.csv``."""
    return Path(root) / "sweeps" / name / "index.csv"
