"""Expansion: every point of a sweep resolved (and so validated) before anything runs.

Each point is resolved with :func:`psph_bench.config.load`; an error names
the layer that set the offending key (``--set``, the sweep file's ``set``,
``grid`` or ``variants``) and the point, so bad input (exit 2) is refused
before any directory exists.
"""

# lazy imports: the sweep package imports no numba at import time (psph sweep's argument checks
# and the report's planning stay fast); the runner and the scheme registry come in when a run
# needs them.
from __future__ import annotations

import itertools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from psph_bench import config as config_mod
from psph_bench.config import CASE_KEYS, ConfigError
from psph_bench.sweeps.schema import (
    NO_VARIANT,
    Axis,
    Part,
    Sweep,
    applies,
    schemes_registry,
    where,
)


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


def _resolve(sweep: Sweep, base: Path, scheme: str, entries: list[tuple[str, Any, str, str]],
             swept: dict) -> dict:
    """config.load of one point; ``entries`` = (dotted key, value, source, key as reported)."""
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
        found = find(exc.key)
        if found is None:
            src = sweep.source if exc.source == "sweep" else exc.source
            raise ConfigError(src, exc.key, f"{exc.problem} (sweep {sweep.name}: the run "
                              f"{scheme}, {point})") from None
        raise ConfigError(found[0], found[1], f"{exc.problem} (the run {scheme} of {base.name}, "
                          f"{point})") from None
    for k, (src, shown) in origin.items():
        top = k.split(".", 1)[0]
        for case, keys in CASE_KEYS.items():
            if case != cfg["case"] and top in keys and top not in CASE_KEYS.get(cfg["case"], ()):
                raise ConfigError(src, shown, f"does not apply to case '{cfg['case']}' "
                                  f"({base.name})")
    cfg["_swept"] = dict(swept)
    return cfg


def make_point(sweep: Sweep, part: Part, base: Path, scheme: str, variant: tuple[str, dict],
               combo: list[tuple[Axis, Any]], refined: bool, order: tuple,
               registry: set[str]) -> Point:
    """The resolved :class:`Point` of one grid combination (a refinement too)."""
    pre = where(part.label)
    entries: list[tuple[str, Any, str, str]] = []
    for k, v in part.set.items():
        if applies(k, scheme, registry) and k not in sweep.cli_set:
            entries.append((k, v, sweep.source, f"{pre}set.{k}"))
    for k, v in variant[1].items():
        entries.append((k, v, sweep.source, f"{pre}variants.{scheme}.{variant[0]}.{k}"))
    swept: dict = {} if part.label is None else {"part": part.label}
    for axis, value in combo:
        swept[axis.name] = value
        for k, v in axis.overrides(scheme, value).items():
            shown = (f"{pre}grid.{axis.name}.{value}.{k}" if axis.kind == "named"
                     else f"{pre}grid.{axis.name}")
            if axis.option:  # a command-line axis: its errors name the option, no file key
                entries.append((k, v, axis.option, None))
            else:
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


def set_run_dirs(points: list[Point], root: Path) -> None:
    """Each point's run directory under ``root`` (nothing is created)."""
    # runner imports the solver (numba): imported here, see schemes_registry.
    from psph_bench.runner import run_dir_for

    for p in points:
        p.run_dir = run_dir_for(p.cfg, p.scheme, root)[0]


def expand(sweep: Sweep, root: Path | None = None) -> list[Point]:
    """Every grid point of the sweep (all schemes), resolved; with ``root``, its run directory.

    Points of different parts may share a run (Sod at CFL 0.3 is also Sod at
    pressure ratio 10): the run is done once and indexed once per point.
    Nothing is written.
    """
    registry = set(schemes_registry())
    points: list[Point] = []
    for pi, part in enumerate(sweep.parts):
        for bi, base in enumerate(part.bases):
            if part.schemes is None:
                schemes = list(config_mod.load_yaml(base).get("schemes")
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
                        points.append(make_point(sweep, part, base, scheme, variant,
                                                 list(combo), False, order, registry))
    if root is not None:
        set_run_dirs(points, root)
    return points
