"""Running what the report lacks (``psph report --run-missing``).

One entry point, :func:`run_missing`, on the sweeps package's executor and
progress display, the same ones ``psph sweep`` uses (local process pool, one
numba thread per worker; one task or one worker runs in this process).
"""

from __future__ import annotations

import sys

from psph_bench.config import ConfigError
from psph_bench.report.gathering import Gathered
from psph_bench.resources import check_tree
from psph_bench.sweeps import RunTask, run_sweep, run_tasks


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
    ConfigError : a sweep file is missing.

    The caller gathers again afterwards; nothing here reads or writes the
    report's outputs.
    """
    tasks = [RunTask(e.cfg, e.spec.scheme, g.root, label=e.spec.id, run_dir=e.run_dir, ref=e)
             for e in g.runs_to_do]
    check_tree(g.root, dirs=[t.run_dir for t in tasks])  # before any run writes
    if tasks:
        results = run_tasks(tasks, workers=workers, title="report", quiet=quiet)
        errors = [f"{r.task.ref.spec.command()}: {r.error_line}" for r in results if not r.ok]
        if errors:
            raise RuntimeError("runs crashed (not a stability outcome):\n  " + "\n  ".join(errors))
    for spec in g.sweeps_to_do:
        if not spec.path().exists():
            raise ConfigError(str(spec.path()), None, "sweep file not found")
        say(f"running {spec.command()}", quiet)
        out = run_sweep(spec.path(), root=g.root, workers=workers, quiet=quiet)
        say(f"sweep {out.get('name')}: {out.get('runs')} runs, {out.get('ran')} ran, "
            f"{out.get('failed')} failed", quiet)
