"""Running what the report lacks (``psph report --run-missing``): one entry
point, :func:`run_missing`, so that its executor can be swapped for the
sweeps package's shared one without touching the rest of the report."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from psph_bench.config import ConfigError
from psph_bench.report.gathering import Gathered
from psph_bench.runner import run_one


def _init_worker() -> None:  # pragma: no cover - runs in a spawned worker
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")

def _run_task(cfg: dict, scheme: str, root: str) -> str:  # pragma: no cover - worker
    return run_one(cfg, scheme, Path(root))["status"]

def say(msg: str, quiet: bool) -> None:
    if not quiet:
        print(f"[report] {msg}", file=sys.stderr, flush=True)

def run_missing(g: Gathered, workers: int | None = None, quiet: bool = False) -> None:
    """Run what :func:`~psph_bench.report.gathering.gather` found missing, then return.

    Parameters
    ----------
    g : the gathered state; its ``runs_to_do`` (planned runs without DONE)
        and ``sweeps_to_do`` (sweeps with runs not done) are run.
    workers : local worker processes (default: one per core); 1 runs in this
        process.
    quiet : no progress lines on stderr.

    Raises
    ------
    RuntimeError : a run crashed (a bug, not a stability outcome); the other
        runs are finished first.
    ConfigError : a sweep cannot be run (sweep module or file missing).

    The caller gathers again afterwards; nothing here reads or writes the
    report's outputs. (Its own process pool, until the sweeps package offers
    one executor for both.)
    """
    todo = g.runs_to_do
    n_workers = workers if workers is not None else (os.cpu_count() or 1)
    if len(todo) > 1 and n_workers > 1:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        say(f"running {len(todo)} missing runs on {min(n_workers, len(todo))} workers", quiet)
        with ProcessPoolExecutor(
            max_workers=min(n_workers, len(todo)),
            mp_context=mp.get_context("spawn"),
            initializer=_init_worker,
        ) as pool:
            futs = {pool.submit(_run_task, e.cfg, e.spec.scheme, str(g.root)): e for e in todo}
            errors = []
            for fut, e in futs.items():
                try:
                    say(f"{e.spec.id}: {fut.result()}", quiet)
                except Exception as exc:  # a bug in a run: finish the others, then report
                    errors.append(f"{e.spec.command()}: {type(exc).__name__}: {exc}")
            if errors:
                raise RuntimeError(
                    "runs crashed (not a stability outcome):\n  " + "\n  ".join(errors)
                )
    else:
        for e in todo:
            say(f"running {e.spec.command()}", quiet)
            s = run_one(e.cfg, e.spec.scheme, g.root)
            say(f"{e.spec.id}: {s['status']} ({s['status_reason']})", quiet)
    if g.sweeps_to_do:
        try:
            from psph_bench.sweep import run_sweep  # optional module
        except ImportError as exc:
            raise ConfigError(
                "psph report",
                None,
                f"the sweep module is not available ({exc}); cannot run "
                + ", ".join(s.config for s in g.sweeps_to_do),
            ) from None
        for spec in g.sweeps_to_do:
            if not spec.path().exists():
                raise ConfigError(str(spec.path()), None, "sweep file not found")
            say(f"running {spec.command()}", quiet)
            out = run_sweep(spec.path(), root=g.root, workers=workers, quiet=quiet)
            say(
                f"sweep {out.get('name')}: {out.get('runs')} runs, {out.get('ran')} ran, "
                f"{out.get('failed')} failed",
                quiet,
            )
