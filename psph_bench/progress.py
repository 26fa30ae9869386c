"""Progress for long work: a rich bar on a terminal, plain log lines otherwise."""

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
        self._t0 = time.perf_counter()
        return self

    def update(self, fraction: float, note: str = "") -> None:
        if self.quiet:
            return
        if self._bar is not None:
            self._bar.update(self._task, completed=min(fraction, 1.0))
            return
        now = time.perf_counter()
        if now - self._last >= self.every_s:
            self._last = now
            print(f"[{self.label}] {100 * fraction:5.1f} % {note} ({now - self._t0:.0f} s)",
                  file=sys.stderr, flush=True)

    def __exit__(self, *exc):
        if self._bar is not None:
            self._bar.__exit__(*exc)
        return False
