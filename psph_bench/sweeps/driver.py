"""``psph sweep``: validate, expand, run what is not done, refine, index (docs/outputs.md).

Order of work: the whole sweep is checked (:func:`~.schema.load_sweep`) and
expanded (:func:`~.expand.expand`, every point resolved), the executor made
(a Dask scheduler connected), and only then is anything created under the
results root, so bad input (exit 2) writes nothing. Runs whose directory
holds DONE are skipped (counted, no task); the rest go to one
:class:`~.execute.Executor`. After an interrupt (Ctrl-C cancels what has not
started, stops the workers, keeps every finished run) the index lists the
finished runs only and the same command finishes the rest, recomputing nothing.

Refinement (``refine: neighbours``): for each (part, config, scheme, variant,
other swept values) the contiguous range of ``stable`` counts around the best
one (:func:`~.stability.stable_range`) has each edge bisected on integer
counts between the last stable and the first non-stable count until they are
adjacent; those runs join the index with ``refined = True``.
"""

# lazy imports: the sweep package imports no numba at import time (psph sweep's argument checks
# and the report's planning stay fast); the runner and the scheme registry come in when a run
# needs them.
from __future__ import annotations

import sys
from pathlib import Path

from psph_bench.config import ConfigError
from psph_bench.resources import check_memory, check_tree
from psph_bench.sweeps.execute import Executor, RunTask, check_workers
from psph_bench.sweeps.expand import Point, expand, make_point, set_run_dirs
from psph_bench.sweeps.index import SweepState, frame, rel
from psph_bench.sweeps.progress import RunsProgress
from psph_bench.sweeps.schema import Sweep, load_sweep, schemes_registry
from psph_bench.sweeps.stability import refinement_candidates


def _execute(todo: list[Point], ex: Executor, state: SweepState,
             progress: RunsProgress) -> tuple[int, int]:
    """Run each run directory of ``todo`` once; rewrite the index after each. Returns (ran, failed)."""
    first: dict[Path, Point] = {}
    for p in todo:
        first.setdefault(p.run_dir, p)
    tasks = [RunTask(p.cfg, p.scheme, state.root, p.label, p.run_dir, p) for p in first.values()]
    ran = failed = 0
    for result in ex.run(tasks, progress):
        point = result.task.ref
        if result.ok:
            ran += 1
            state.finish(point.run_dir, result.summary)
        else:
            failed += 1
            state.failed[point.run_dir] = result.error
        state.write()
    return ran, failed


def _refine_round(state: SweepState, sweep: Sweep, registry: set[str],
                  selected: set[str] | None) -> list[Point]:
    """The refinement points to run next; those whose run is done join the index at once.

    ``selected``: the schemes this command runs (None: all); refinements of
    other schemes that are not done count as pending (``state.pending_refine``).
    """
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
                p = make_point(sweep, part, template.base, template.scheme, template.variant,
                               combo, True, order, registry)
                set_run_dirs([p], state.root)
                if p.run_dir in state.failed:
                    continue  # a crashed run leaves its edge open (reported as failed)
                state.add_point(p)
                if p.run_dir not in state.done:
                    state.load_done(p.run_dir)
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


def _results_path(root: str | Path | None) -> Path:
    """The results root as given, not created; without one the same default as
    ``psph run`` and ``psph report`` (:func:`runner.default_results_root`: the
    repository's ``results/`` inside the repository, ``./results`` outside it).
    The sweep kept the repository's ``results/`` from anywhere after the other
    commands had moved on, so a sweep run outside the repository wrote where
    ``psph report`` run beside it did not look."""
    from psph_bench.runner import default_results_root

    return Path(root) if root is not None else default_results_root()


def _failures(state: SweepState, root: Path, quiet: bool) -> dict[str, str]:
    """{run_dir: last error line}; unless quiet, the first traceback and a line per other (stderr)."""
    failures = {rel(d, root): (e.strip().splitlines() or [""])[-1]
                for d, e in state.failed.items()}
    for i, (d, e) in enumerate(state.failed.items() if not quiet else ()):
        if i == 0:
            print(f"run {rel(d, root)} failed (a bug, not a stability outcome):\n{e}",
                  file=sys.stderr)
        else:
            print(f"run {rel(d, root)} failed: {failures[rel(d, root)]} "
                  f"(traceback in {rel(d, root)}/error.txt)", file=sys.stderr)
    return failures


def run_sweep(config: str | Path | None, neighbours: str | None = None,
              schemes: list[str] | tuple = (), overrides: list[str] | tuple = (),
              workers: int | None = None, scheduler: str | None = None,
              root: str | Path | None = None, quiet: bool = False) -> dict:
    """Expand a sweep, run what is not done, write ``results/sweeps/<name>/index.csv``.

    Parameters
    ----------
    config, neighbours, schemes, overrides : as :func:`~.schema.load_sweep`
    workers : local worker processes (default: one per core)
    scheduler : a Dask scheduler address (then no local pool)
    root : the results root (default: :func:`runner.default_results_root`); created
        only once the sweep is valid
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
    # runner imports the solver (numba): imported here, see schema.schemes_registry.
    from psph_bench.runner import results_root

    check_workers(workers, scheduler)
    root = _results_path(root)
    sweep = load_sweep(config, neighbours, schemes, overrides)
    registry = set(schemes_registry())
    points = expand(sweep, root)
    selected = set(sweep.selected) or None
    mine = [p for p in points if selected is None or p.scheme in selected]
    if not mine:
        raise ConfigError("--scheme", None, f"sweep {sweep.name} runs none of "
                          f"{', '.join(sweep.selected)}")
    # a file where the tree needs a folder: refused before a cluster starts
    check_tree(root, dirs=[root / "sweeps" / sweep.name, *{p.run_dir for p in points}])
    if scheduler is None:  # a cluster's workers have their own memory
        for p in mine:  # every point before any runs: one too big refuses the sweep
            check_memory(p.cfg, (p.scheme,), f"sweep {sweep.name} ({p.label})")
    with Executor(workers, scheduler) as ex:
        root = results_root(root)  # nothing has been written before this point
        state = SweepState(sweep, root, points)
        state.load_done()
        my_runs = {p.run_dir for p in mine}
        todo = [p for p in mine if p.run_dir not in state.done]
        skipped = len(my_runs & set(state.done))
        ran = failed = 0
        state.write()
        try:
            with RunsProgress(f"sweep {sweep.name}", quiet) as progress:
                n_todo = len({p.run_dir for p in todo})
                progress.add(n_todo)
                progress.say(f"{len(my_runs)} runs: {skipped} already done, {n_todo} to run"
                             + (f" on {ex.where}" if todo else ""))
                r, f = _execute(todo, ex, state, progress)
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
                    progress.add(len({p.run_dir for p in nxt}))
                    progress.say(f"refining: {len(nxt)} run(s) at the stable-range edges")
                    r, f = _execute(nxt, ex, state, progress)
                    ran, failed = ran + r, failed + f
        except KeyboardInterrupt:
            ex.abort()
            state.interrupted = True
            state.load_done()  # a run may have finished after its result was last read
            state.write()
            raise
    info = state.write(final=True)
    failures = _failures(state, root, quiet)
    refined = {p.run_dir for p in state.points if p.refined} & my_runs
    return {"name": sweep.name, "index": str(state.dir / "index.csv"), "runs": len(my_runs),
            "ran": ran, "skipped": skipped, "failed": failed, "complete": info["complete"],
            "expected": info["expected"], "pending": info["pending"],
            "refined": len(refined), "failures": failures}


def collect(sweep: Sweep | str | Path, root: Path):
    """The index of a sweep from the run directories alone (nothing runs, nothing is written).

    Parameters
    ----------
    sweep : a :class:`~.schema.Sweep` or the path of a sweep YAML
    root : the results root

    Returns
    -------
    pandas.DataFrame : the rows :func:`run_sweep` would write (completed runs,
        refinements included as far as they are done).
    """
    if not isinstance(sweep, Sweep):
        sweep = load_sweep(sweep)
    root = Path(root)
    state = SweepState(sweep, root, expand(sweep, root))
    state.load_done()
    if any(p.refine for p in sweep.parts):
        _refine_round(state, sweep, set(schemes_registry()), selected=set())
    return frame(state.rows(), sweep)
