"""Progress for long work: a rich bar on a terminal, plain log lines otherwise.

Off a terminal every piece of work prints at least two lines, its start and
its end (with the time it took), and one line every ``every_s`` seconds in
between: a short run used to show only "0.0 %". Each line in between says
how long the rest would take at the rate since the first update (the first
step carries the numba compile, so it is left out of the rate): a run whose
step has collapsed (Taylor-Green at ``viscosity=1e300`` steps by about
1e-300) then says "about 1e+303 s left" instead of sitting at "0.0 %" until
its wall-clock guard.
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
            from rich.progress import BarColumn, TimeElapsedColumn, TimeRemainingColumn
            from rich.progress import Progress as RichProgress

            self._bar = RichProgress("[bold]{task.description}", BarColumn(),
                                     "{task.percentage:>5.1f}%", TimeElapsedColumn(),
                                     TimeRemainingColumn(), transient=True)
            self._bar.__enter__()
            self._task = self._bar.add_task(self.label, total=1.0)
        self._t0 = self._last = time.perf_counter()
        self._fraction = 0.0
        self._first: tuple[float, float] | None = None  # (time, fraction) at the first update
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
        if self._first is None:
            self._first = (now, fraction)
        if now - self._last >= self.every_s:
            self._last = now
            left = self.remaining_s(now)
            rest = "" if left is None else f", about {left:.3g} s left at this rate"
            note = f"{note} " if note else ""
            print(f"[{self.label}] {100 * fraction:5.1f} % {note}({now - self._t0:.0f} s{rest})",
                  file=sys.stderr, flush=True)

    def remaining_s(self, now: float) -> float | None:
        """Seconds to fraction 1 at the rate since the first update (the whole
        elapsed time while there has been one update only); None before any
        progress."""
        if self._first is None:
            return None
        t1, f1 = self._first
        t0, f0 = (t1, f1) if self._fraction > f1 else (self._t0, 0.0)
        done = self._fraction - f0
        if not done > 0:
            return None
        return (now - t0) / done * max(1.0 - self._fraction, 0.0)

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
