"""Progress for long work: a rich bar on a terminal, plain log lines otherwise.

Off a terminal every piece of work prints at least two lines, its start and
its end (with the time it took), and one line every ``every_s`` seconds in
between: a short run used to show only "0.0 %".
"""

from __future__ import annotations

import sys
import time


class Progress:
    """Context manager; ``update(fraction)`` with fraction in [0, 1]."""

    def __init__(self, label: str, quiet: bool = False, every_s: float = 10.0):
        self.label = label
        self.quiet = quiet
        self.every_s = every_s
        self._bar = None
        self._last = 0.0

    def __enter__(self):
        if not self.quiet and sys.stderr.isatty():
            from rich.progress import BarColumn, TimeElapsedColumn
            from rich.progress import Progress as RichProgress

            self._bar = RichProgress("[bold]{task.description}", BarColumn(),
                                     "{task.percentage:>5.1f}%", TimeElapsedColumn(),
                                     transient=True)
            self._bar.__enter__()
            self._task = self._bar.add_task(self.label, total=1.0)
        self._t0 = self._last = time.perf_counter()
        self._fraction = 0.0
        if not self.quiet and self._bar is None:
            print(f"[{self.label}] started", file=sys.stderr, flush=True)
        return self

    def update(self, fraction: float, note: str = "") -> None:
        if self.quiet:
            return
        self._fraction = fraction
        if self._bar is not None:
            self._bar.update(self._task, completed=min(fraction, 1.0))
            return
        now = time.perf_counter()
        if now - self._last >= self.every_s:
            self._last = now
            print(f"[{self.label}] {100 * fraction:5.1f} % {note} ({now - self._t0:.0f} s)",
                  file=sys.stderr, flush=True)

    def __exit__(self, exc_type, exc, tb):
        if self._bar is not None:
            self._bar.__exit__(exc_type, exc, tb)
        elif not self.quiet:
            took = time.perf_counter() - self._t0
            end = ("done" if exc_type is None else
                   "interrupted" if issubclass(exc_type, KeyboardInterrupt) else "failed")
            print(f"[{self.label}] {end} at {100 * min(self._fraction, 1.0):.1f} % "
                  f"({took:.1f} s)", file=sys.stderr, flush=True)
        return False
