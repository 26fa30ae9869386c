"""One executor for many runs: a local process pool, a Dask cluster, or this process.

``psph sweep`` and ``psph report --run-missing`` hand their runs to the same
:class:`Executor` as :class:`RunTask` items (a resolved configuration, a
scheme, the results root) and get a :class:`RunResult` back for each, in the
order they finish, with one progress display
(:class:`~psph_bench.sweeps.progress.RunsProgress`)::

    with Executor(workers=2) as ex, RunsProgress("report") as bar:
        bar.add(len(tasks))
        for result in ex.run(tasks, bar):
            ...

or, all at once, :func:`run_tasks`. Backends (docs/outputs.md, "Sweeps"):

* local (default): a ``spawn`` process pool of ``workers`` processes (one
  per core by default), each with ``NUMBA_NUM_THREADS=1`` set before numba is
  imported; at most ``workers`` tasks are handed over at a time, so a run
  starts when it is submitted and Ctrl-C leaves the rest unstarted;
* Dask (``scheduler=ADDRESS``): every task submitted to a ``distributed``
  scheduler at once; a run counts as started when the scheduler says a
  worker is processing it;
* inline (``inline=True``): one run after the other in this process, with
  its numba threads (``run.threads``) as ``psph run`` has them.

Only :func:`run_task`, the configuration, the scheme name and the results
root travel; each worker writes its run directory itself. A run that raises
(a bug, not a stability outcome) is a failed result with its traceback, kept
beside the incomplete run as ``error.txt``; the other runs go on. On any
exception in the caller (Ctrl-C included) what has not finished is cancelled
and the workers are stopped: their run directories lack DONE and are redone
next time. This module imports no numba at module level.
"""

# lazy imports: the sweep package imports no numba at import time (psph sweep's argument checks
# and the report's planning stay fast); the runner and the scheme registry come in when a run
# needs them.
from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import signal
import sys
import time
import traceback
import uuid
from collections import deque
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from psph_bench import io
from psph_bench.config import ConfigError
from psph_bench.sweeps.progress import RunsProgress, detail

#: Seconds between checks on unfinished runs (progress heartbeat, Dask starts).
POLL_S = 5.0


@dataclass
class RunTask:
    """One run to do: ``run_one(cfg, scheme, root)`` somewhere.

    ``label`` is what the progress display shows; ``run_dir``, where the
    submitting process expects the run (computed when None): a worker whose
    code would write another directory refuses. ``ref`` is the caller's own
    handle (a sweep point, a report entry), returned in the result; it never
    travels.
    """

    cfg: dict
    scheme: str
    root: Path
    label: str = ""
    run_dir: Path | None = None
    ref: Any = None

    def expect(self) -> dict:
        # runner imports the solver (numba): imported here, see schema.schemes_registry.
        from psph_bench.runner import run_dir_for

        if self.run_dir is None:
            self.run_dir = run_dir_for(self.cfg, self.scheme, Path(self.root))[0]
        return {"hash": self.run_dir.name, "code_version": io.code_version()}


@dataclass
class RunResult:
    """What one :class:`RunTask` gave: the run's summary, or the error (a bug)."""

    task: RunTask
    ok: bool
    summary: dict | None = None
    error: str = ""

    @property
    def status(self) -> str:
        """The run's status, or ``failed`` for an unclassified error."""
        return str((self.summary or {}).get("status", "?")) if self.ok else "failed"

    @property
    def error_line(self) -> str:
        """The last line of the error (``ValueError: ...``); empty when ``ok``."""
        lines = self.error.strip().splitlines()
        return lines[-1] if lines else ""

    @property
    def note(self) -> str:
        return detail(self.summary or {}) if self.ok else self.error_line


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


def _run(cfg: dict, scheme: str, root: str, expect: dict | None) -> dict:
    # Imported here: a worker limits numba's threads before the solver imports numba.
    from psph_bench.runner import run_dir_for, run_one

    run_dir = run_dir_for(cfg, scheme, Path(root))[0]
    if expect is not None and run_dir.name != expect["hash"]:
        return {"ok": False, "error": (
            f"CodeVersionMismatch: this worker (code {io.code_version()}) would write run "
            f"{run_dir.name}, the caller expects {expect['hash']} (code "
            f"{expect['code_version']}); run the same code everywhere and rerun")}
    try:
        return {"ok": True, "summary": run_one(cfg, scheme, Path(root))}
    except Exception:
        err = traceback.format_exc()
        try:  # keep the traceback beside the incomplete run (redone next time)
            if run_dir.is_dir() and not (run_dir / "DONE").exists():
                io.atomic_write_text(run_dir / "error.txt", err)
        except Exception:  # pragma: no cover - the error itself matters more
            pass
        return {"ok": False, "error": err}


def run_task(cfg: dict, scheme: str, root: str, expect: dict | None = None) -> dict:
    """The task every worker runs (local pool and Dask alike): one run, written there.

    ``expect`` (``{"hash", "code_version"}`` of the submitting process): a
    worker whose code gives another run directory (another code version, e.g.
    a stale install on a cluster node) refuses to run rather than write a run
    the caller would not find.

    Returns ``{"ok": True, "summary": ...}`` or, for an unclassified error (a
    bug), ``{"ok": False, "error": traceback}``; the run directory then has no DONE.
    """
    _limit_threads()
    return _run(cfg, scheme, root, expect)


class _Local:
    """A spawn process pool, fed at most ``workers`` tasks at a time."""

    def __init__(self, workers: int):
        self.workers = self.capacity = workers
        self.pool: cf.ProcessPoolExecutor | None = None
        self.where = f"{workers} local worker{'s' if workers != 1 else ''}"

    def submit(self, task: RunTask):
        if self.pool is None or getattr(self.pool, "_broken", False):
            if self.pool is not None:
                self.pool.shutdown(wait=False, cancel_futures=True)
            self.pool = cf.ProcessPoolExecutor(
                max_workers=self.workers, mp_context=multiprocessing.get_context("spawn"),
                initializer=_init_local_worker)
        return self.pool.submit(run_task, task.cfg, task.scheme, str(task.root), task.expect())

    def wait(self, futures, timeout: float) -> set:
        done, _ = cf.wait(futures, timeout=timeout, return_when=cf.FIRST_COMPLETED)
        return done

    def running(self, futures) -> set:
        return set(futures)

    def abort(self, futures) -> None:
        for f in futures:
            f.cancel()
        # The pool is let go first, so that an abort cut short by a second
        # Ctrl-C (or the same interrupt delivered twice, as `timeout -s INT`
        # does: to the process and to its group) leaves a later abort
        # nothing to do; a shut-down pool's _processes is None.
        pool, self.pool = self.pool, None
        if pool is not None:
            procs = list((getattr(pool, "_processes", None) or {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            for p in procs:  # running tasks: stop them (their run directories lack DONE)
                if p.is_alive():
                    p.terminate()
            for p in procs:
                p.join(timeout=5)

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=True)
            self.pool = None


class _Inline(_Local):
    """This process, one run at a time (its numba threads as configured)."""

    def __init__(self):
        self.capacity = 1
        self.pool = None
        self.where = "this process"

    def submit(self, task: RunTask):
        fut: cf.Future = cf.Future()
        fut.set_result(_run(task.cfg, task.scheme, str(task.root), task.expect()))
        return fut


class _Dask:
    """A Dask distributed scheduler; every task submitted at once."""

    capacity = None

    def __init__(self, address: str):
        try:
            from distributed import Client
        except ImportError:  # pragma: no cover - a declared dependency
            raise ConfigError("--scheduler", None, "needs dask.distributed "
                              "(pip install distributed)") from None
        _check_address(address)
        try:
            self.client = Client(address, timeout="5s", set_as_default=False)
        except Exception as exc:
            raise ConfigError("--scheduler", None,
                              f"cannot reach Dask scheduler at {address}: {exc}") from None
        self.where = f"Dask scheduler {address}"
        self.polled = 0.0
        try:
            if not self.client.scheduler_info().get("workers"):
                self.where += " (no workers connected yet: the runs wait for them)"
        except Exception:  # pragma: no cover - informational only
            pass

    def submit(self, task: RunTask):
        expect = task.expect()
        key = (f"psph-run-{task.cfg['_name']}-{task.scheme}-{expect['hash']}-"
               f"{uuid.uuid4().hex[:6]}")
        return self.client.submit(run_task, task.cfg, task.scheme, str(task.root), expect,
                                  key=key, pure=False)

    def wait(self, futures, timeout: float) -> set:
        deadline = time.monotonic() + timeout
        while True:  # poll: distributed.wait would look for a default client
            done = {f for f in futures if f.done()}
            if done or time.monotonic() >= deadline:
                return done
            time.sleep(0.05)

    def running(self, futures) -> set:
        """The futures a worker is processing (asked of the scheduler at most once a second)."""
        now = time.monotonic()
        if now - self.polled < 1.0:
            return set()
        self.polled = now
        try:
            keys = {k for ks in self.client.processing().values() for k in ks}
        except Exception:  # pragma: no cover - informational only
            return set()
        return {f for f in futures if f.key in keys or f.done()}

    def abort(self, futures) -> None:
        if self.client is None:
            return
        try:
            self.client.cancel(list(futures), force=True)
        finally:
            self.close()

    def close(self) -> None:
        client, self.client = self.client, None  # let go first, as _Local.abort does
        if client is not None:
            client.close()


def _check_address(address: str) -> None:
    """A malformed address is refused before a Client exists: a Client that
    failed to start still closed itself at exit, 10 s later, with a
    traceback after the error line ("garbage", "http://host:8786")."""
    from distributed.comm.addressing import parse_address, parse_host_port
    from distributed.comm.registry import get_backend

    try:
        scheme, loc = parse_address(address)
        get_backend(scheme)
        if scheme in ("tcp", "tls"):
            parse_host_port(loc)
    except (ValueError, TypeError) as exc:
        raise ConfigError("--scheduler", None, f"'{address}' is not a Dask scheduler address "
                          f"({exc}); give tcp://HOST:PORT") from None


#: The most local worker processes: one process per worker, and a count past a
#: C int (99999999999999999999) crashed the pool after the sweep's files were written.
MAX_WORKERS = 256


def check_workers(workers: int | None, scheduler: str | None) -> None:
    if workers is not None and not 1 <= workers <= MAX_WORKERS:
        raise ConfigError("--workers", None, f"must be in [1, {MAX_WORKERS}] (local "
                          f"processes), got {workers}")
    if scheduler is not None and not scheduler.strip():
        # "" is falsy: it ran the sweep on local workers, which an unreachable
        # or mistyped scheduler must never do.
        raise ConfigError("--scheduler", None, "is empty (give a Dask scheduler address, "
                          "tcp://HOST:PORT)")
    if workers is not None and scheduler:
        raise ConfigError("--workers", None, "give --workers (local pool) or --scheduler "
                          "(Dask), not both")


class Executor:
    """Runs :class:`RunTask` items on one backend; a context manager.

    Parameters
    ----------
    workers : local worker processes (default: one per core); not with ``scheduler``
    scheduler : a Dask scheduler address; connected here, so an unreachable
        one is bad input before anything is written
    inline : run in this process, one after the other (no pool)

    Raises
    ------
    ConfigError : ``workers`` < 1, both ``workers`` and ``scheduler``, or a
        scheduler that cannot be reached (exit 2).
    """

    def __init__(self, workers: int | None = None, scheduler: str | None = None,
                 inline: bool = False):
        check_workers(workers, scheduler)
        if scheduler:
            self.backend: Any = _Dask(scheduler)
        elif inline:
            self.backend = _Inline()
        else:
            self.backend = _Local(workers or os.cpu_count() or 1)
        self._inflight: dict[Any, RunTask] = {}

    @property
    def where(self) -> str:
        """Where the runs go, in words (``2 local workers``, ``Dask scheduler ADDRESS``)."""
        return self.backend.where

    def run(self, tasks: Iterable[RunTask],
            progress: RunsProgress | None = None) -> Iterator[RunResult]:
        """Run each task once; yield its result as it finishes (progress shown first)."""
        progress = progress or RunsProgress("runs", quiet=True)
        backend = self.backend
        queue = deque(tasks)
        inflight: dict[Any, RunTask] = {}
        self._inflight = inflight
        started: set = set()

        def start(fut) -> None:
            started.add(fut)
            progress.started(inflight[fut].label)

        try:
            while queue or inflight:
                while queue and (backend.capacity is None or len(inflight) < backend.capacity):
                    task = queue.popleft()
                    if backend.capacity is not None:
                        progress.started(task.label)
                    fut = backend.submit(task)
                    inflight[fut] = task
                    if backend.capacity is not None:
                        started.add(fut)
                done = backend.wait(list(inflight), timeout=POLL_S)
                for fut in backend.running(set(inflight) - started):
                    start(fut)
                if not done:
                    progress.tick(len(inflight) + len(queue))
                    continue
                for fut in done:
                    if fut not in started:
                        start(fut)
                    started.discard(fut)
                    task = inflight.pop(fut)
                    try:
                        out = fut.result()
                    except Exception as exc:  # a dead worker, a cancelled task
                        out = {"ok": False, "error": "".join(traceback.format_exception(exc))}
                    result = RunResult(task, bool(out.get("ok")), out.get("summary"),
                                       out.get("error", ""))
                    progress.finished(task.label, result.status, result.note)
                    yield result
        except BaseException:
            self.abort(list(inflight))
            raise

    def abort(self, futures=None) -> None:
        """Cancel what has not finished (default: every unfinished task) and stop the workers."""
        self.backend.abort(list(self._inflight if futures is None else futures))

    def close(self) -> None:
        self.backend.close()

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, exc_type, *exc) -> bool:
        if exc_type is not None:
            self.abort()
        else:
            self.close()
        return False


def run_tasks(tasks: Iterable[RunTask], workers: int | None = None,
              scheduler: str | None = None, inline: bool | None = None,
              title: str = "runs", quiet: bool = False) -> list[RunResult]:
    """Run every task with one progress display; the results in the order they finished.

    Parameters
    ----------
    tasks : the runs
    workers, scheduler : as :class:`Executor`; the local pool has at most one
        worker per task
    inline : run in this process; None: when there is one task or one worker
        (and no scheduler), as a single ``psph run`` would
    title : the progress display's name (``[title] ...`` lines off a terminal)
    quiet : no progress output

    Raises
    ------
    ConfigError : as :class:`Executor`.
    """
    check_workers(workers, scheduler)
    tasks = list(tasks)
    n = workers if workers is not None else (os.cpu_count() or 1)
    if inline is None:
        inline = not scheduler and (len(tasks) <= 1 or n <= 1)
    pool = None if scheduler else max(1, min(n, len(tasks)))
    with Executor(pool, scheduler, inline=inline) as ex, RunsProgress(title, quiet) as bar:
        bar.add(len(tasks))
        if tasks:
            bar.say(f"{len(tasks)} run{'s' if len(tasks) != 1 else ''} on {ex.where}")
        return list(ex.run(tasks, bar))
