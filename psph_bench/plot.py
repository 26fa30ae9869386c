"""``psph plot``: finished runs drawn as the report draws its figures.

A riemann run: density and velocity against the exact solution, one panel per
run (Figure 3's layout). A settling run: its start and its settled state
(Figure 2's layout). A scene run (``scene_figures.SCENE_FIGURES``): Gresho's v_phi(r),
rho(r) and P(r) against the exact profile; Sedov's rho(r) against the
self-similar solution; the square's and Kelvin-Helmholtz's density maps, the
latter with the mode amplitude of every run against linear theory. Several runs of one problem go side by side, each titled
by what sets it apart (scheme, and every configuration key that differs), so the
runs of a resolution or CFL sweep compare at a glance. Runs of different
problems (another gamma, t_end or initial state) are refused, not overlaid.

Reads only completed run directories (``DONE`` present) and changes nothing
in them; the figure is written whole or not at all.
"""

# lazy imports: psph plot validates its arguments before importing the scheme registry (numba)
# and matplotlib.
from __future__ import annotations

import json
import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from psph_bench import config as config_mod
from psph_bench import io
from psph_bench.config import ConfigError

#: Keys that decide which problem a riemann run solves: runs drawn together
#: must agree on them (the exact solution is drawn once).
PROBLEM_KEYS = {"riemann": ("gamma", "t_end", "domain", "x0", "left", "right"),
                "settling": ("box",), "gresho": ("gamma", "t_end"),
                "square": ("gamma", "t_end"), "kelvin_helmholtz": ("gamma", "t_end"),
                "sedov": ("gamma", "t_end", "energy")}
#: Keys never shown as a difference between runs (bookkeeping, not physics).
QUIET = ("schemes", "run.", "output.")


@dataclass
class Run:
    path: Path
    summary: dict
    cfg: dict

    @property
    def scheme(self) -> str:
        return str(self.summary["scheme"])

    def snapshot(self, which: int) -> dict | None:
        names = self.summary.get("snapshots") or []
        if not names:  # a run that wrote none (infeasible): the exact curves alone
            return None
        p = self.path / names[which]
        if not p.exists():  # listed but gone: drawing the exact curves alone hid it
            raise ConfigError(str(p), None, "snapshot missing from a finished run directory "
                                            "(summary.json lists it); rerun with --force")
        try:
            return io.read_snapshot(p)
        except (OSError, KeyError) as exc:  # truncated or not HDF5, a dataset missing
            raise ConfigError(str(p), None, f"unreadable snapshot in a finished run "
                                            f"directory: {exc}") from None


def load(path: Path) -> Run:
    """A completed run directory (ConfigError otherwise)."""
    if not (path / "DONE").is_file():
        raise ConfigError(str(path), None, "not a completed run directory (no DONE file)")
    try:
        summary = json.loads((path / "summary.json").read_text())
        cfg = yaml.safe_load((path / "config.resolved.yaml").read_text())
    except yaml.YAMLError as exc:
        # one line, as every refusal is: the YAML error's own text spans five
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        raise ConfigError(str(path / "config.resolved.yaml"), None,
                          f"unreadable run configuration{where}") from None
    except (OSError, ValueError) as exc:
        raise ConfigError(str(path), None, f"unreadable run directory: {exc}") from None
    for name, got in (("summary.json", summary), ("config.resolved.yaml", cfg)):
        if not isinstance(got, dict):  # truncated to nothing, or not a mapping
            raise ConfigError(str(path / name), None, "a finished run's file that is not a "
                                                      f"mapping (got {type(got).__name__})")
    return Run(path, summary, cfg)


def _differences(runs: list[Run]) -> list[str]:
    """Per run, the configuration keys that differ between the runs, wrapped
    for a panel title. A scheme's own section (``mpm.*``, ...) is compared only
    among that scheme's runs, and the neighbour count only as the run's own."""
    from psph_bench.schemes import SCHEMES

    flats = []
    for r in runs:
        f = {k: v for k, v in config_mod.flatten(r.cfg, ".").items()
             if not k.startswith(QUIET) and not k.startswith("neighbours.")
             and not any(k.startswith(f"{o}.") for o in SCHEMES if o != r.scheme)}
        f["neighbours"] = r.cfg.get("neighbours", {}).get(r.scheme)
        flats.append(f)

    def varied(k: str) -> bool:
        owner = k.partition(".")[0] if k.partition(".")[0] in SCHEMES else None
        vals = {json.dumps(f[k], sort_keys=True) for r, f in zip(runs, flats, strict=True)
                if k in f and (owner is None or r.scheme == owner)}
        return len(vals) > 1

    keys = [k for k in sorted({k for f in flats for k in f}) if varied(k)]
    return [textwrap.fill(", ".join(f"{k} {f[k]}" for k in keys if k in f), 46)
            for f in flats]


def _check_same_problem(runs: list[Run], keys: tuple[str, ...]) -> None:
    first = runs[0]
    for r in runs[1:]:
        for k in keys:
            if r.cfg.get(k) != first.cfg.get(k):
                raise ConfigError(str(r.path), k, f"{r.cfg.get(k)!r} differs from "
                                  f"{first.cfg.get(k)!r} in {first.path}: psph plot draws "
                                  "runs of one problem together")


def figure(runs: list[Run]):
    """The figure for these runs (all riemann or all settling, one problem)."""
    from psph_bench import figures, scene_figures
    from psph_bench.cases import shock_tube as riemann

    cases = {r.summary.get("case") for r in runs}
    if len(cases) > 1:
        names = ", ".join(sorted(map(str, cases)))
        raise ConfigError(str(runs[-1].path), "case",
                          f"runs of different cases ({names}) cannot share a figure")
    case = cases.pop()
    if case in PROBLEM_KEYS:  # refused before any snapshot is read
        _check_same_problem(runs, PROBLEM_KEYS[case])
    diffs = _differences(runs) if len(runs) > 1 else [""] * len(runs)
    if case in scene_figures.SCENE_FIGURES:
        return _scene_figure(runs, diffs, case)
    panels: list[dict] = []
    for r, sub in zip(runs, diffs, strict=True):
        s = r.summary
        panel: dict[str, Any] = {"scheme": r.scheme, "title": figures.label(r.scheme),
                                 "subtitle": sub, "status": s["status"],
                                 "reason": s.get("status_reason", ""), "used_status": s["status"]}
        if s["status"] != "stable" and s.get("status_reason") and s.get("snapshots"):
            # (a run without snapshots shows its reason in the empty panel)
            why = f"{s['status']}: {s['status_reason']}"
            panel["subtitle"] = "\n".join(filter(None, [sub, textwrap.shorten(why, 70)]))
        if case == "riemann":
            last = r.snapshot(-1)
            if last is not None:
                panel.update(x=last["x"][:, 0], rho=last["rho"], u=last["v"][:, 0],
                             time=float(last["time"]))
            panel["metrics"] = s.get("metrics") or {}
        elif case == "settling":
            first, last = r.snapshot(0), r.snapshot(-1)
            op = s.get("order_parameter") or {}
            panel.update(box=tuple(float(b) for b in r.cfg["box"]),
                         x0=None if first is None else first["x"],
                         x1=None if last is None else last["x"],
                         sig0=op.get("initial"), sig1=op.get("final"),
                         n_ngb=s.get("neighbours_target"), n=s.get("n_particles"))
        else:
            raise ConfigError(str(r.path), "case", f"psph plot cannot draw case {case!r}")
        panels.append(panel)
    name = runs[0].summary.get("config", case)
    if case == "settling":
        return figures.fig_settling(panels, f"{name}: start and settled state")
    cfg = runs[0].cfg
    # A run that stopped early (unstable, timeout) left its last snapshot before
    # t_end: the exact solution is drawn at the snapshots' time when they agree.
    times = {p["time"] for p in panels if p.get("time") is not None}
    t = times.pop() if len(times) == 1 else float(cfg["t_end"])
    for p in panels:
        if p.get("time") is not None and abs(p["time"] - t) > 1e-12 * max(t, 1.0):
            p["subtitle"] = "\n".join(filter(None, [p["subtitle"], f"snapshot at t = {p['time']:.4g}"]))
    info = {"sol": riemann.exact(cfg), "t": t, "x0": float(cfg["x0"]),
            "domain": tuple(cfg["domain"]), "window": riemann.window(cfg),
            "gamma": cfg["gamma"], "name": name}
    return figures.fig_shock(panels, info, name)


def _scene_figure(runs: list[Run], diffs: list[str], case: str):
    """A scene's drawing (``scene_figures.SCENE_FIGURES``), one panel per run."""
    from psph_bench import figures, scene_figures
    from psph_bench.cases import CASES
    from psph_bench.report.panels import scene_panel

    panels = []
    for r, sub in zip(runs, diffs, strict=True):
        n = r.summary.get("n_particles")
        side = int(round(n ** 0.5)) if n else None
        res = f"{side}²" if side and side * side == n else f"N = {n}"
        panels.append(scene_panel(r.summary, r.path, r.cfg, figures.label(r.scheme),
                                  ", ".join(filter(None, [res, sub.replace(chr(10), ' ')]))))
    # The case's own name ("Gresho-Chan vortex"), not the config's file stem.
    title = CASES[case].DESCRIPTION.split(",")[0].split(" (")[0]
    title = title[:1].upper() + title[1:]
    name = runs[0].summary.get("config", case)
    if name != case:
        title += f" ({name})"
    return scene_figures.SCENE_FIGURES[case](panels, scene_figures.scene_info(runs[0].cfg),
                                             title)
