"""``psph score``: the suite's metrics for any code's snapshot.

A snapshot is scored by the case's own analysis (``CASES[case].analyse``,
the function the runner calls on a run's final state), against the case's
exact solution at the snapshot's time and with the case's window, so a
score and a run's own metrics are one computation. Everything that can be
wrong with the input (the file, the case, the match between the two) is a
:class:`~psph_bench.config.ConfigError`, raised before anything is printed.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import numpy as np

from psph_bench import config as config_mod
from psph_bench.analysis.scenes import AMPLITUDE_FLOOR, mode_amplitude, taylor_green_amplitude
from psph_bench.cases import CASES
from psph_bench.cases.scene_box import BOX
from psph_bench.config import ConfigError
from psph_bench.errors import Infeasible
from psph_bench.exact import noh as exact_noh
from psph_bench.exact import taylor_green as exact_tg
from psph_bench.peers.readers import Snapshot, read

#: A snapshot time this close (relative) to the case's t_end is t_end itself:
#: the suite's last step lands on t_end to round-off, and its run's metrics
#: were computed at t_end.
T_MATCH = 1e-9
#: Relative tolerance of the domain / box comparison.
BOX_TOL = 1e-6
#: The riemann metrics in table order (summary.json's ``metrics`` keys).
#: The cases psph score knows, and the rows its table prints for each (the
#: riemann rows in table order: summary.json's ``metrics`` keys).
SCORED = ("riemann", "settling", "taylor_green", "noh", "sedov", "kelvin_helmholtz", "gresho",
          "square")
#: The cases whose metrics are fits over time: their files are one run's
#: snapshots, scored together as one series (one result for all of them).
SERIES = ("kelvin_helmholtz",)
GRESHO_ROWS = ("l1_vphi", "l1_vphi_core", "max_vr", "l1_vphi_rest")
SQUARE_ROWS = ("v_rms", "l1_p", "escaped", "escaped_strict", "n_dense")
KH_ROWS = ("growth_rate", "growth_rate_linear", "growth_rate_ratio", "fit_window",
           "mode_amplitude_initial", "mode_amplitude_final")
TG_ROWS = ("decay_rate", "decay_rate_exact", "decay_rate_error", "l1_u", "max_density_error")
NOH_ROWS = ("plateau_rho", "plateau_rho_exact", "plateau_rho_error", "centre_min_rho",
            "centre_mean_rho", "l1_rho_preshock", "shock_radius", "shock_radius_exact",
            "shock_radius_error")
SEDOV_ROWS = ("shock_radius", "shock_radius_front", "shock_radius_exact", "shock_radius_error",
              "shock_radius_front_error", "peak_rho_ratio", "l1_rho")
#: The start's description a scene's analysis adds from the case file (its
#: lattice or glass, the suite's disc edge): true of a suite run, not of a
#: peer's snapshot, so a score leaves it out.
SUITE_START_KEYS = ("lattice", "glass", "clean_radius", "l1_vphi_initial")


def _noh_radii(cfg: dict, t: float) -> tuple[float, float]:
    gamma = float(cfg["gamma"])
    return (exact_noh.shock_radius(t, gamma, CASES["noh"].U0),
            CASES["noh"].preshock_window(t, gamma)[1])


def _sedov_radii(cfg: dict, t: float) -> tuple[float, float]:
    rs = float(CASES["sedov"].exact(cfg).shock_radius(t))
    return rs, 1.2 * rs


#: The scenes centred on the origin: (exact shock radius, outermost radius
#: the metrics read) at time t. A peer's own domain may differ from the
#: case's (PySPH's Noh fills [-1, 1]^2 with a free edge, its Sedov the
#: ndspmhd lattice on about [-0.51, 0.52]^2), so the check is that the
#: snapshot surrounds the origin out to the shock, not that it lies in a box.
CENTRED = {"noh": _noh_radii, "sedov": _sedov_radii}
RIEMANN_ROWS = ("l1_rho", "l1_u", "l1_p", "l1_e", "r2_rho", "r2_u", "w_rt_rho", "w_cd_rho",
                "w_sw_rho", "w_rt_u", "w_cd_u", "w_sw_u", "precursor", "entropy_error")


def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def load_case(case: str | Path, overrides: list[str] | None = None) -> dict:
    """The case configuration, checked to be one ``psph score`` can score."""

    cfg = config_mod.load(case, overrides or [])
    if cfg["case"] not in SCORED:
        raise ConfigError(str(case), "case", f"psph score cannot score case '{cfg['case']}' "
                          f"(it scores {', '.join(SCORED)} cases)")
    if cfg["case"] == "riemann":
        try:
            CASES["riemann"].exact(cfg)
        except Infeasible as exc:
            raise ConfigError(str(case), "left/right", f"no exact solution to score "
                              f"against: {exc.reason}") from None
    return cfg


def _check_arrays(snap: Snapshot, path: str) -> None:
    """Every field a number per particle (ConfigError if not): densities cut
    to 10 entries for 90 particles, or stored as strings, reached the
    metrics and crashed there (IndexError, ValueError)."""
    n = snap.n
    for name in ("pos", "vel", "rho", "p", "u", "m", "h", "H"):
        a = getattr(snap, name)
        if a is None:
            continue
        a = np.asarray(a)
        if a.dtype.kind not in "fiu":
            raise ConfigError(path, None, f"its {name} field holds {a.dtype} values, not numbers")
        want = (n, snap.dim) if name in ("pos", "vel") else (n,)
        if a.shape != want:
            raise ConfigError(path, None, f"its {name} field has shape {a.shape}, but the file "
                                          f"has {n} particles in {snap.dim}D (shape {want})")


def _check_match(snap: Snapshot, cfg: dict, path: str) -> list[str]:
    """Dimension and domain of the snapshot against the case (ConfigError if not)."""
    notes: list[str] = []
    dim = int(cfg["dimension"])
    src = cfg["_source"]
    if snap.dim != dim:
        raise ConfigError(path, None, f"a {snap.dim}D snapshot, but the case {src} is {dim}D")
    if cfg["case"] in CENTRED:
        return notes + _check_centred(snap, cfg, path)
    if cfg["case"] == "riemann":
        lo, hi = (np.array([v], dtype=float) for v in cfg["domain"])
        what = f"the case's domain [{cfg['domain'][0]:g}, {cfg['domain'][1]:g}]"
    else:
        box = cfg["box"] if cfg["case"] == "settling" else BOX
        lo, hi = np.zeros(dim), np.asarray(box, dtype=float)
        what = f"the case's box {[float(b) for b in box]}"
    tol = BOX_TOL * float(np.max(hi - lo))
    if snap.box is not None:
        blo, bhi = (np.asarray(b, dtype=float) for b in snap.box)
        if np.any(np.abs(blo - lo) > tol) or np.any(np.abs(bhi - hi) > tol):
            shown = " x ".join(f"[{a:g}, {b:g}]" for a, b in zip(blo, bhi, strict=True))
            raise ConfigError(path, None, f"the snapshot's box {shown} is not {what}")
    else:
        notes.append("the file states no box: checked that every particle lies in the domain")
    x = snap.pos
    if np.any(x < lo - tol) or np.any(x > hi + tol):
        raise ConfigError(path, None, f"particles lie outside {what} (they span "
                          f"[{float(x.min()):.4g}, {float(x.max()):.4g}])")
    return notes


def _without_suite_start(metrics: dict) -> dict:
    """The metrics less SUITE_START_KEYS (the suite's start, not the file's)."""
    return {k: v for k, v in metrics.items() if k not in SUITE_START_KEYS}


def _snapshot_time(snap: Snapshot, cfg: dict, path: str) -> float:
    """The snapshot's time (> 0), the case's t_end where it matches to T_MATCH."""
    t = snap.time
    if not (t is not None and t > 0):
        raise ConfigError(path, None, f"snapshot at t = {t}: the initial state has "
                          "nothing to score")
    t_end = float(cfg["t_end"])
    return t_end if abs(t - t_end) <= T_MATCH * t_end else float(t)


def _check_centred(snap: Snapshot, cfg: dict, path: str) -> list[str]:
    """A centred scene's snapshot must surround the origin beyond the exact
    shock (ConfigError if not); short of the metrics' outer radius it is
    scored with a note (PySPH's Noh: its free edge is at 0.4 on the axes by
    t = 0.6, inside the pre-shock window's 0.6)."""
    t = _snapshot_time(snap, cfg, path)
    rs, r_out = CENTRED[cfg["case"]](cfg, t)
    reach = _reach(snap.pos)
    if not reach > rs:
        raise ConfigError(path, None, f"the particles fill only r < {reach:.4g} about the "
                          f"origin in every direction, inside the exact shock radius {rs:.4g} "
                          f"at t = {t:g}: the case '{cfg['case']}' is centred on the origin")
    if reach < r_out:
        return [f"the particles fill r < {reach:.4g} about the origin in every direction "
                f"(the file's free edge), inside the metrics' outer radius {r_out:.4g}: the "
                "annuli beyond hold the particles of some directions only"]
    return []


#: Sectors of the angle in which the reach of a centred snapshot is taken.
REACH_SECTORS = 36


def _reach(x: np.ndarray) -> float:
    """The radius about the origin that the particles fill in every direction:
    the least, over REACH_SECTORS sectors of the angle, of the farthest
    particle in the sector (0 where a sector is empty)."""
    r = np.hypot(x[:, 0], x[:, 1])
    k = ((np.arctan2(x[:, 1], x[:, 0]) + np.pi) / (2.0 * np.pi) * REACH_SECTORS).astype(int)
    far = np.zeros(REACH_SECTORS)
    np.maximum.at(far, np.clip(k, 0, REACH_SECTORS - 1), r)
    return float(far.min())


def _thermo(snap: Snapshot, gamma: float, path: str) -> tuple[np.ndarray, np.ndarray, list]:
    if snap.rho is None:
        raise ConfigError(path, None, "snapshot has no densities")
    notes = []
    p, u = snap.p, snap.u
    if p is None and u is None:
        raise ConfigError(path, None, "snapshot has neither pressures nor internal energies")
    if p is None:
        p = (gamma - 1.0) * snap.rho * u
        notes.append(f"no pressures in the file: P = (gamma - 1) rho e with the case's gamma {gamma:g}")
    if u is None:
        u = p / ((gamma - 1.0) * snap.rho)
        notes.append(f"no internal energies in the file: e = P / ((gamma - 1) rho), gamma {gamma:g}")
    return p, u, notes


def score_snapshot(snap: Snapshot, cfg: dict, path: str) -> dict:
    """The case's metrics of one snapshot (the JSON object ``psph score --json`` prints)."""

    notes = list(snap.notes) + _check_match(snap, cfg, path)
    case = CASES[cfg["case"]]
    out = {"file": path, "reader": snap.reader, "code": snap.code, "time": snap.time,
           "dimension": snap.dim, "n_particles": snap.n, "config": cfg["_name"],
           "case_file": cfg["_source"], "case": cfg["case"]}
    if cfg["case"] == "riemann":
        t_end = float(cfg["t_end"])
        t = snap.time
        if not t > 0:
            raise ConfigError(path, None, f"snapshot at t = {t:g}: the initial state has "
                              "nothing to score")
        if abs(t - t_end) <= T_MATCH * t_end:
            t = t_end
        p, u, more = _thermo(snap, float(cfg["gamma"]), path)
        notes += more
        at_t = copy.deepcopy(cfg)
        at_t["t_end"] = t
        final = {"x": snap.pos, "v": snap.vel, "rho": snap.rho, "P": p, "e": u, "m": snap.m,
                 "H": snap.H}
        metrics = case.analyse(final, None, at_t, {})
        out["t_exact"] = t
        out["window"] = list(case.window(cfg))
    elif cfg["case"] == "taylor_green":
        metrics, more = _score_taylor_green(snap, cfg, path)
        notes += more
    elif cfg["case"] in CENTRED:
        metrics, more = _score_centred(snap, cfg, path)
        notes += more
    elif cfg["case"] == "square":
        metrics, more = _score_square(snap, cfg, path)
        notes += more
    elif cfg["case"] == "gresho":
        _snapshot_time(snap, cfg, path)
        # The vortex is steady: its metrics read the state alone (the run's
        # own start, l1_vphi_initial, is not in the file and is left out).
        state = {"x": snap.pos, "v": snap.vel}
        metrics = CASES["gresho"].analyse(state, state, cfg, {})
    else:
        v2 = np.sum(snap.vel**2, axis=1)
        ke = float(0.5 * np.sum(snap.m * v2))
        state = {"x": snap.pos}
        metrics = case.analyse(state, state, cfg, {"E_kin": [ke]})
        # One snapshot: no start and no history (the run's initial and raw
        # order parameters and its kinetic-energy peak are not in the file).
        op = metrics["order_parameter"]
        op.pop("initial", None)
        op.pop("raw", None)
        metrics.pop("ke_peak", None)
        notes.append("one snapshot: the order parameter of this state, no initial value")
    out["metrics"] = _without_suite_start(metrics)
    out["notes"] = notes
    return _jsonable(out)


def _score_centred(snap: Snapshot, cfg: dict, path: str) -> tuple[dict, list[str]]:
    """Noh's or Sedov's metrics at the snapshot's time (the case's own analysis)."""
    t = _snapshot_time(snap, cfg, path)
    p, u, notes = _thermo(snap, float(cfg["gamma"]), path)
    final = {"x": snap.pos, "v": snap.vel, "rho": snap.rho, "P": p, "e": u, "m": snap.m,
             "H": snap.H, "t": t}
    # Noh's analysis reads its lattice spacing from the masses, sqrt(m / rho0).
    metrics = CASES[cfg["case"]].analyse(final, {"m": snap.m}, cfg, {})
    if cfg["case"] == "sedov":
        dr = 1.0 / math.sqrt(snap.n)
        own = math.sqrt(float(np.median(snap.m)) / CASES["sedov"].RHO0)
        if abs(own - dr) > 1e-6 * dr:
            notes.append(f"radial bins 1/sqrt(N) = {dr:.4g} wide, as for the case's unit box "
                         f"(this file's spacing sqrt(m/rho0) is {own:.4g})")
    return metrics, notes


def _score_square(snap: Snapshot, cfg: dict, path: str) -> tuple[dict, list[str]]:
    """The square's metrics (the case's own analysis). With equal masses the
    dense particles are known only by their order: the file must hold the
    case's start, particle for particle in its order (make peers starts PySPH
    from it, and PySPH keeps the order it is given). With ``masses: unequal``
    they are the heavier ones, in any order (a code's own hydrostatic box)."""
    _snapshot_time(snap, cfg, path)
    n_start = CASES["square"].positions(cfg)[0].shape[0]
    if snap.n != n_start:
        why = ("the score is made against that start" if cfg["masses"] == "unequal" else
               "the square's dense particles are known by their order in that start")
        raise ConfigError(path, None, f"{snap.n} particles, but the case's start has "
                          f"{n_start}: {why} (--set particles.n=N for the start the file "
                          "holds)")
    p, u, notes = _thermo(snap, float(cfg["gamma"]), path)
    final = {"x": snap.pos, "v": snap.vel, "P": p}
    if cfg["masses"] == "unequal":
        final["dense"] = CASES["square"].dense_by_mass(np.asarray(snap.m, dtype=float))
        notes.append("dense particles taken by their mass (above the geometric mean of "
                     "rho_in / N and rho_out / N)")
    else:
        notes.append("dense particles taken by their order: the file's particles must be the "
                     "case's start in its order")
    return CASES["square"].analyse(final, None, cfg, {}), notes


def _score_taylor_green(snap: Snapshot, cfg: dict, path: str) -> tuple[dict, list[str]]:
    """The vortex's metrics at the snapshot's time (the case's own analysis).

    One file holds one time, so the decay rate is the two-point one between
    the exact start (amplitude U at t = 0, where every code starts) and this
    state's amplitude; a run's own metric fits its whole recorded series.
    """
    t = snap.time
    if not t > 0:
        raise ConfigError(path, None, f"snapshot at t = {t:g}: the initial state has "
                          "nothing to score")
    if snap.rho is None:
        raise ConfigError(path, None, "snapshot has no densities")
    tg = CASES["taylor_green"]
    v0 = exact_tg.velocity(snap.pos, 0.0, tg.U, 1.0)
    amplitude = taylor_green_amplitude(snap.pos, snap.vel, snap.m)
    history = {"t": [0.0, t],
               "amplitude": [tg.U, amplitude],
               "E_kin": [0.5 * float(np.sum(snap.m * np.sum(v0 * v0, axis=1))),
                         0.5 * float(np.sum(snap.m * np.sum(snap.vel**2, axis=1)))],
               "max_density_error": [float(np.max(np.abs(snap.rho / tg.RHO0 - 1.0)))]}
    final = {"x": snap.pos, "v": snap.vel, "rho": snap.rho, "t": t}
    metrics = tg.analyse(final, None, cfg, history)
    notes = ["one snapshot: the decay rate between the exact start (A = U at t = 0) "
             "and this state's amplitude"]
    if not amplitude >= AMPLITUDE_FLOOR * tg.U:  # the case's fit gives no rate: say why
        notes.append(f"the amplitude is {amplitude / tg.U:.3g} U at t = {t:g}, below the "
                     f"decay fit's floor of {AMPLITUDE_FLOOR:g} U (the exact one is "
                     f"{math.exp(metrics['decay_rate_exact'] * t):.3g} U): no decay rate; "
                     "the vortex is lost")
    return metrics, notes


def score_series(snaps: list[tuple[str, Snapshot]], cfg: dict) -> dict:
    """One run's snapshots scored as one series (Kelvin--Helmholtz: the mode
    amplitude of each, McNally et al.'s M, and the case's own fit of its
    growth over the linear phase). Snapshots after the case's t_end are left
    out, as a suite run stops there; the result names every file used."""
    t_end = float(cfg["t_end"])
    snaps = sorted(snaps, key=lambda ps: ps[1].time)
    used = [(p, s) for p, s in snaps if s.time <= t_end * (1.0 + T_MATCH)]
    if len(used) < 3:
        raise ConfigError(snaps[-1][0], None, f"{len(used)} snapshot(s) at t <= t_end = "
                          f"{t_end:g}: a growth rate needs a series (give every output of the run)")
    for p, s in used:
        if s.rho is None:
            raise ConfigError(p, None, "snapshot has no densities")
    history = {"t": [s.time for _, s in used],
               "mode_amplitude": [mode_amplitude(s.pos, s.vel, s.m, s.rho) for _, s in used]}
    path, last = used[-1]
    metrics = CASES[cfg["case"]].analyse({"x": last.pos, "t": last.time}, None, cfg, history)
    notes = list(last.notes) + _check_match(last, cfg, path)
    notes.append(f"a series of {len(used)} snapshots, t = {used[0][1].time:g} to "
                 f"{last.time:g}: the growth rate is fitted to their mode amplitudes (a "
                 "suite run fits one per step)")
    if len(used) < len(snaps):
        notes.append(f"{len(snaps) - len(used)} snapshot(s) after t_end = {t_end:g} left out")
    return _jsonable({"file": path, "files": [p for p, _ in used], "reader": last.reader,
                      "code": last.code, "time": last.time, "dimension": last.dim,
                      "n_particles": last.n, "config": cfg["_name"],
                      "case_file": cfg["_source"], "case": cfg["case"],
                      "metrics": _without_suite_start(metrics),
                      "notes": notes})


def score_files(files: list[str | Path], case: str | Path,
                overrides: list[str] | None = None) -> list[dict]:
    """Score every file against the case; every input is checked before any is
    scored. A series case (SERIES) scores all the files together: one result."""
    if not files:
        raise ConfigError("FILE", None, "give at least one snapshot file")
    cfg = load_case(case, overrides)
    snaps = [(str(f), read(f)) for f in files]
    for path, snap in snaps:  # all mismatches before any work
        _check_arrays(snap, path)
        _check_match(snap, cfg, path)
        if cfg["case"] == "riemann":
            _thermo(snap, float(cfg["gamma"]), path)
    if cfg["case"] in SERIES:
        return [score_series(snaps, cfg)]
    return [score_snapshot(snap, cfg, path) for path, snap in snaps]


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


#: The rows of each case with one metric per row (settling's are nested).
ROWS = {"riemann": RIEMANN_ROWS, "taylor_green": TG_ROWS, "noh": NOH_ROWS, "sedov": SEDOV_ROWS,
        "kelvin_helmholtz": KH_ROWS, "gresho": GRESHO_ROWS, "square": SQUARE_ROWS}


def format_table(results: list[dict]) -> str:
    """Metrics as rows, one column per file."""
    if not results:
        return ""
    case = results[0]["case"]
    if case in ROWS:
        rows = [(k, [r["metrics"].get(k) for r in results]) for k in ROWS[case]]
    else:
        rows = [("order_parameter", [r["metrics"]["order_parameter"]["final"] for r in results]),
                ("order_floor", [r["metrics"]["order_parameter"]["floor"] for r in results]),
                ("ke", [r["metrics"]["ke_final"] for r in results])]
    head = [("file", [Path(r["file"]).name for r in results]),
            ("code", [f"{r['code']} ({r['reader']})" for r in results]),
            ("t", [r["time"] for r in results]),
            ("N", [r["n_particles"] for r in results])]
    table = head + rows
    w0 = max(len(k) for k, _ in table)
    cols = [max(len(_fmt(v[i])) for _, v in table) for i in range(len(results))]
    lines = [f"case {results[0]['config']} ({results[0]['case_file']})"
             + (f", window [{results[0]['window'][0]:g}, {results[0]['window'][1]:g}]"
                if "window" in results[0] else "")]
    for k, vals in table:
        lines.append(f"{k:<{w0}s}  " + "  ".join(f"{_fmt(v):>{c}s}"
                                                 for v, c in zip(vals, cols, strict=True)))
    for r in results:
        for n in r["notes"]:
            lines.append(f"note ({Path(r['file']).name}): {n}")
    return "\n".join(lines)


def format_json(results: list[dict]) -> str:
    """One JSON object per file, one per line (as ``psph run --json``)."""
    return "\n".join(json.dumps(r) for r in results)
