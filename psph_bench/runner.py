"""One run: a resolved configuration and a scheme -> a run directory.

``results/runs/<config>/<scheme>/<hash>/`` holds config.resolved.yaml,
snapshots, statistics.csv, log.txt, summary.json and, written last, DONE.
Every file goes to a temporary name first and is renamed into place, so a
directory without DONE is incomplete and is redone, never reused.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import time as _time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from psph_bench import config as config_mod
from psph_bench import io
from psph_bench.cases import CASES
from psph_bench.errors import ConfigError, RunOutcome, Timeout, Unstable
from psph_bench.kernels import KERNEL_GAMMA, KERNEL_IDS
from psph_bench.schemes import SCHEMES
from psph_bench.solver import Simulation

STAT_COLUMNS = ["step", "t", "dt", "E_kin", "E_int", "E_pot", "E_tot", "px", "py", "pz",
                "n_ngb_mean"]


def default_results_root(cwd: Path | None = None) -> Path:
    """The results root when ``--results`` is not given.

    The rule (docs/cli.md): paths on the command line are relative to the current
    directory, as for any command line tool, and so is the results root,
    ``./results``, with one exception: inside the repository (its root or any
    folder below it) it is the repository's ``results/``, where the curated
    results live and where ``make report`` writes. So ``psph run
    configs/sod.yaml`` in the repository and ``psph run ~/psph/configs/sod.yaml``
    in ``~/work`` both behave as they read: the first writes into the
    repository, the second into ``~/work/results``. (The earlier rule, the
    repository's results/ from anywhere, wrote into a folder the user was not
    looking at.)
    """
    cwd = (cwd or Path.cwd()).resolve()
    repo = config_mod.REPO_ROOT
    if (repo / "pyproject.toml").is_file() and (cwd == repo or repo in cwd.parents):
        return repo / "results"
    return cwd / "results"


def results_root(path: str | Path | None) -> Path:
    """The results root, checked writable but not created (ConfigError otherwise).

    Nothing is created here: the first run to write creates it, so a command
    refused for bad input leaves no empty results folder behind.
    """
    root = Path(path) if path is not None else default_results_root()
    probe = root
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        raise ConfigError("--results", None, f"results directory '{root}' is not writable: "
                          f"'{probe}' is not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise ConfigError("--results", None, f"results directory '{root}' is not writable: "
                          f"permission denied on '{probe}'")
    # os.access trusts the mode bits, which root passes everywhere; a
    # directory made and removed at once asks the filesystem itself (/proc,
    # a read-only mount, a full quota), so a refused root fails here, before
    # any run starts, not as a traceback at the first run directory.
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".psph-writable-", dir=probe))
    except OSError as exc:
        raise ConfigError("--results", None, f"results directory '{root}' is not writable: "
                          f"cannot make a directory in '{probe}' ({exc.strerror})") from None
    return root


def run_dir_for(cfg: dict, scheme: str, root: Path) -> tuple[Path, dict]:
    run_cfg = config_mod.for_scheme(cfg, scheme)
    h = config_mod.run_hash(run_cfg, io.source_hash())
    return root / "runs" / cfg["_name"] / scheme / h, run_cfg


def load_summary(run_dir: Path) -> dict | None:
    """The summary of a completed run (None unless DONE exists and the summary reads).

    A summary that is missing, truncated or not a JSON mapping (a disk filled,
    a hand edit) makes the run incomplete, as a missing DONE does: it is
    redone, where reading it was a traceback from ``psph run``.
    """
    if not (run_dir / "DONE").exists():
        return None
    try:
        summary = json.loads((run_dir / "summary.json").read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    return summary if isinstance(summary, dict) else None


@contextmanager
def compile_timer():
    """Accumulate numba compile time (seconds) in the yielded list.

    A function's compile triggers its callees' compiles inside it, and numba
    reports each; only the outermost interval counts, or the callees' time
    would count twice (it did: a short run then showed a negative loop time).
    """
    from numba.core import event

    acc = [0.0]

    class _Listener(event.Listener):
        def __init__(self):
            self.depth = 0
            self.t0 = 0.0

        def on_start(self, ev):
            if self.depth == 0:
                self.t0 = _time.perf_counter()
            self.depth += 1

        def on_end(self, ev):
            self.depth -= 1
            if self.depth == 0:
                acc[0] += _time.perf_counter() - self.t0

    listener = _Listener()
    event.register("numba:compile", listener)
    try:
        yield acc
    finally:
        event.unregister("numba:compile", listener)


def _state(sim: Simulation) -> dict:
    return {"x": sim.x.copy(), "v": sim.v.copy(), "m": sim.m.copy(), "e": sim.e.copy(),
            "H": sim.H.copy(), "rho": sim.rho.copy(), "P": sim.P.copy(), "t": sim.t,
            "step": sim.step_count}


def jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def run_one(cfg: dict, scheme: str, root: Path, force: bool = False,
            progress=None) -> dict:
    """Run ``scheme`` on the case of ``cfg`` (or return the finished run's summary).

    Returns the run's JSON summary (docs/cli.md). Classified outcomes (unstable,
    infeasible, timeout) are summaries too; anything else propagates (a bug).
    """
    run_dir, run_cfg = run_dir_for(cfg, scheme, root)
    # What a scene's glass start needs (cases/glass.py): the results root, where
    # glasses are cached, and the defaults it settles with, so that one glass
    # serves every variant of a scene. Private keys: no part of the run's hash.
    cfg = {**cfg, "_glass": {"root": str(root), "base": config_mod.defaults()}}
    if not force:
        done = load_summary(run_dir)
        if done is not None:
            done["reused"] = True
            return done
    if run_dir.exists():
        shutil.rmtree(run_dir)  # incomplete (no DONE) or --force: start clean
    run_dir.mkdir(parents=True)
    log_lines: list[str] = []

    def log(msg: str) -> None:
        log_lines.append(f"[{_time.strftime('%H:%M:%S')}] {msg}")

    io.atomic_write_text(run_dir / "config.resolved.yaml", config_mod.dump(run_cfg))
    case = CASES[cfg["case"]]
    sch = SCHEMES[scheme]
    dim = cfg["dimension"]
    kid = KERNEL_IDS[cfg["kernel"]]
    history: dict[str, list] = {c: [] for c in STAT_COLUMNS}
    snaps: list[str] = []
    n_out = int(cfg["output"]["snapshots"])
    t_end = float(cfg["t_end"])
    outputs = [t_end * k / (n_out - 1) for k in range(n_out)]
    status, reason, status_t = "stable", "", None
    metrics: dict = {}
    sim = None
    initial = None
    final = None
    diag: dict = {}
    loop_s = 0.0
    wall0 = _time.perf_counter()
    numbers: dict = {}

    def write_snap(s: Simulation, index: int, status_now: str, extra_attrs=None) -> None:
        name = io.snapshot_name(index)
        attrs = {"case": cfg["case"], "scheme": scheme, "status": status_now,
                 "step": s.step_count, "seed": cfg.get("seed", -1),
                 "phase_s": dict(s.phase_s), "code_version": io.code_version()}
        attrs.update(extra_attrs or {})
        io.write_snapshot(
            run_dir / name, x=s.x, v=s.v, m=s.m, H=s.H, e=s.e, rho=s.rho, P=s.P,
            ids=s.p.ids if s.p.ids is not None else np.arange(s.n), dim=dim,
            box_lo=s.box_lo, box_hi=s.box_hi, time=s.t, step=s.step_count,
            kernel_name=cfg["kernel"], kernel_gamma=KERNEL_GAMMA[(kid, dim)],
            n_ngb_target=s.n_ngb, eta=s.eta, cfl=cfg["time"]["cfl"], scheme_name=sch.LABEL,
            scheme_params=_scalar_params(s.params),
            config_flat=config_mod.flatten(run_cfg), run_attrs=jsonable(attrs),
            extra_fields=sch.snapshot_fields(s, s.params), run_name=f"{cfg['_name']}/{scheme}")
        if name not in snaps:
            snaps.append(name)

    def on_output(s: Simulation) -> None:
        nonlocal initial
        idx = len(snaps)
        if initial is None:
            initial = _state(s)
        if s.t < t_end * (1 - 1e-14):  # the final one waits for the status
            write_snap(s, idx, "running")

    rec_every = max(int(cfg["output"]["statistics_every"]), 1)
    record_cols: list[str] = []

    def record_row(s: Simulation, last: bool = False) -> None:
        """The case's per-step numbers (``case.record``) at the statistics
        cadence, NaN between; ``last`` fills the final row if it fell between."""
        if case.record is None:
            return
        due = last or s.step_count % rec_every == 0
        vals = case.record(s) if due else {}
        if not record_cols:  # the first row (the initial state, step 0) names them
            record_cols.extend(vals)
            for k in record_cols:
                history.setdefault(k, [])
        for k in record_cols:
            v = float(vals.get(k, math.nan))
            if last:
                history[k][-1] = v
            else:
                history[k].append(v)

    def on_step(s: Simulation) -> None:
        en = s.energies()
        mom = s.momentum()
        history["step"].append(s.step_count)
        history["t"].append(s.t)
        history["dt"].append(s.dt)
        for k in ("E_kin", "E_int", "E_pot", "E_tot"):
            history[k].append(en[k])
        for a, key in enumerate(("px", "py", "pz")):
            history[key].append(float(mom[a]) if a < dim else 0.0)
        history["n_ngb_mean"].append(s.neighbour_count()[0])
        record_row(s)
        if s.energy and s.tau == 0.0:
            err = abs(en["E_tot"] - s.E0) / max(abs(s.E0), 1e-300)
            if err > cfg["stability"]["energy_tol"]:
                raise Unstable(f"total energy off by {err:.2e} (stability.energy_tol "
                               f"{cfg['stability']['energy_tol']:g})", t=s.t)
        case.check_step(s, en, cfg)
        if progress is not None:
            progress(s.t / t_end)

    def _record_last(s: Simulation) -> None:
        # Only when the history's last row is this state (an outcome raised
        # inside a step leaves the state past it).
        if (record_cols and history["step"] and history["step"][-1] == s.step_count
                and not math.isfinite(history[record_cols[0]][-1])):
            record_row(s, last=True)

    particles = None
    with compile_timer() as compile_acc:
        try:
            particles = case.setup(cfg, scheme)
            sim = Simulation(cfg, sch, particles)
            on_step(sim)  # statistics row 0: the initial state
            # Read together: a compile between the two readings (on_step's
            # first call compiles the neighbour count) would be subtracted
            # from a loop it was never part of (a cold run showed -0.08 s).
            c_init = compile_acc[0]
            t_loop = _time.perf_counter()
            max_wall = float(cfg["run"]["max_wall_s"])
            # The guard counts run time, not compile time: a cold cache (a
            # new source hash compiles every kernel, minutes on a loaded
            # machine) must not turn a healthy run into a timeout.
            pre = (t_loop - wall0) - c_init

            def run_clock() -> float:
                return _time.perf_counter() - compile_acc[0]

            try:
                settled = case.settled
                sim.run(t_end, outputs, on_output, on_step,
                        max_wall_s=max(max_wall - pre, 0.0),
                        max_steps=int(cfg["time"]["max_steps"]),
                        stop=(lambda s: settled(history, cfg)) if settled else None,
                        clock=run_clock)
            except Timeout as out:
                if not out.reason.startswith("wall-clock guard"):
                    raise
                # The guard counts from the run's start; say so with the
                # configured value (the solver sees only what setup left).
                raise Timeout(f"wall-clock guard run.max_wall_s = {max_wall:g} s hit after "
                              f"{sim.step_count} steps ({pre:.3g} s of it before the first "
                              f"step; compile time, {compile_acc[0]:.3g} s, not counted)",
                              t=out.t, **out.numbers) from None
            finally:
                loop_s = _time.perf_counter() - t_loop - (compile_acc[0] - c_init)
            _record_last(sim)
            final = _state(sim)
            metrics = case.analyse(final, initial, cfg, history)
            ok, why = case.quality(metrics, cfg, history)
            status, reason = ("stable" if ok else "inaccurate"), why
        except RunOutcome as out:
            status, reason, status_t = out.status, out.reason, out.t
            numbers = out.numbers
            log(f"{status}: {reason}")
        compile_s = compile_acc[0]
    if sim is not None:
        diag = sim.scheme.diagnostics(sim, sim.params)
        if final is None:
            _record_last(sim)
            final = _state(sim)
        if initial is not None:
            try:
                if status in ("unstable", "timeout") and case.ANALYSE_PARTIAL:
                    metrics = case.analyse(final, initial, cfg, history)
            except Exception as exc:  # partial states may not analyse; say so
                log(f"analysis of the last state failed: {exc}")
        write_snap(sim, len(snaps), status, {"status_reason": reason,
                                             "metrics": _flat_metrics(metrics)})
    steps = sim.step_count if sim is not None else 0
    # A run that failed in its set-up has no sim; where its particles were
    # made (a pre-pass that failed), their count, not the count asked (a
    # lattice cut to Noh's disc holds a few more).
    n = (sim.n if sim is not None else len(particles.m) if particles is not None
         else int(cfg["particles"]["n"]))
    ngb_mean, ngb_std = sim.neighbour_count() if sim is not None else (float("nan"),) * 2
    summary = {
        "case": cfg["case"], "config": cfg["_name"], "scheme": scheme, "status": status,
        "status_reason": reason, "status_time": status_t, "run_dir": str(run_dir),
        "n_particles": n, "dimension": dim, "neighbours_target": float(cfg["neighbours"][scheme]),
        "neighbours_mean": ngb_mean, "neighbours_spread": ngb_std, "steps": steps,
        "t_end": t_end, "t_reached": sim.t if sim is not None else 0.0,
        "wall_s": loop_s, "compile_s": compile_s,
        "threads": sim.threads if sim is not None else None,
        "total_s": _time.perf_counter() - wall0,
        "particle_updates_per_s": n * steps / loop_s if loop_s > 0 and steps else None,
        "pairs_per_step": int(sim.nl.nbr.size) if sim is not None else None,
        "code_version": io.code_version(), "source_hash": io.source_hash(),
        "hash": run_dir.name,
        "phase_s": dict(sim.phase_s) if sim is not None else {},
        "dt_binding": dict(sim.dt_binding) if sim is not None else {},
        # Neighbour lists built, and kept across a step by the Verlet skin.
        "neighbour_lists": ({"built": sim.list_builds, "kept": sim.list_reuses}
                            if sim is not None else {}),
        "newton_iterations_per_particle_step": (sim.newton_iters / max(n * (steps + 1), 1)
                                                if sim is not None else None),
        "energy_error": _energy_error(history),
        # Walls push on a shock tube's gas, so momentum is conserved only
        # without walls (periodic boxes); there the drift is reported.
        "momentum_error": (_momentum_error(history, sim)
                           if sim is not None and not sim.p.walls else None),
        "diagnostics": diag, "numbers": numbers, "snapshots": snaps,
        "swept": cfg.get("_swept", {}),
    }
    summary.update(case.summary_fields(metrics))
    summary = jsonable(summary)
    _write_statistics(run_dir, history, int(cfg["output"]["statistics_every"]), record_cols)
    if case.RECORD_FILE and record_cols:
        _write_record(run_dir / case.RECORD_FILE, history, record_cols)
    log(f"{scheme} on {cfg['_name']}: {status} ({reason}); {steps} steps, "
        f"loop {loop_s:.3f} s, compile {compile_s:.2f} s")
    io.atomic_write_text(run_dir / "log.txt", "\n".join(log_lines) + "\n")
    io.atomic_write_text(run_dir / "summary.json", json.dumps(summary, indent=1))
    io.atomic_write_text(run_dir / "DONE", json.dumps(
        {"status": status, "reason": reason, "wall_s": loop_s, "compile_s": compile_s,
         "code_version": io.code_version()}) + "\n")
    return summary


def _scalar_params(params) -> dict:
    """The scheme's scalar parameters (arrays it precomputes stay out of attributes)."""
    items = params._asdict().items() if hasattr(params, "_asdict") else ()
    return {k: (v.item() if isinstance(v, np.generic) else v) for k, v in items
            if isinstance(v, (bool, int, float, str, np.generic))}


def _flat_metrics(metrics: dict) -> dict:
    """The run's numbers for the final snapshot's /psph attributes (nested dicts
    such as the order parameter flatten there; profiles and width details stay
    in summary.json)."""
    return {k: v for k, v in (metrics or {}).items()
            if not isinstance(v, list) and k not in ("widths", "gr")}


def _energy_error(history: dict):
    E = history["E_tot"]
    if len(E) < 2 or E[0] == 0:
        return None
    return abs(E[-1] - E[0]) / abs(E[0])


def _momentum_error(history: dict, sim):
    if sim is None or not history["px"]:
        return None
    p = np.array([history["px"], history["py"], history["pz"]]).T
    scale = float(np.sum(sim.m * np.sqrt(np.sum(sim.v**2, axis=1)))) or 1.0
    return float(np.max(np.abs(p - p[0]))) / scale


def _write_statistics(run_dir: Path, history: dict, every: int = 1,
                      extra: list[str] | tuple = ()) -> None:
    """statistics.csv: every ``every``-th step and always the last (the run's
    checks see every step; the file keeps what output.statistics_every asks).
    ``extra`` are the case's recorded columns (``case.record``), after the
    standard ones."""
    cols = STAT_COLUMNS + [c for c in extra if c not in STAT_COLUMNS]
    rows = [",".join(cols)]
    n = len(history["t"])
    for i in range(n):
        if i % max(every, 1) and i != n - 1:
            continue
        rows.append(",".join(repr(float(history[c][i])) for c in cols))
    io.atomic_write_text(run_dir / "statistics.csv", "\n".join(rows) + "\n")


def _write_record(path: Path, history: dict, cols: list[str]) -> None:
    """The case's recorded series alone: step, t and its columns, recorded rows only."""
    rows = [",".join(["step", "t"] + cols)]
    for i in range(len(history["t"])):
        vals = [float(history[c][i]) for c in cols]
        if all(math.isfinite(v) for v in vals):
            rows.append(",".join([str(int(history["step"][i])), repr(float(history["t"][i]))]
                                 + [repr(v) for v in vals]))
    io.atomic_write_text(path, "\n".join(rows) + "\n")
