"""One progress display for many runs (``psph sweep`` and ``psph report --run-missing``).

On a terminal: a rich bar (done/total, elapsed, how many run) with one
coloured line per finished run. Off a terminal: one plain line when each run
starts and one when it ends (``[<title>] start <run>``, ``[<title>] i/n <run>:
<status> (<detail>)``), and a heartbeat every :data:`HEARTBEAT_S` seconds
while nothing finishes. ``quiet`` silences both. An undefined metric is
shown as ``undefined``, never formatted as a number.
"""

from __future__ import annotations

import sys
import textwrap
import time

from psph_bench.sweeps.stability import finite

#: Seconds between plain progress lines while nothing finishes (no terminal).
HEARTBEAT_S = 60.0
#: Status colours on a terminal ("failed": an unclassified error, a bug).
COLOURS = {"stable": "green", "inaccurate": "yellow", "unstable": "red",
           "infeasible": "magenta", "timeout": "red", "failed": "bold red"}


def _number(v, fmt: str) -> str:
    return format(v, fmt) if finite(v) else "undefined"


def detail(summary: dict) -> str:
    """A run's summary in a few words: r2(rho) or the final order parameter, time, reason."""
    bits = []
    m = summary.get("metrics") or {}
    op = summary.get("order_parameter") or {}
    if "r2_rho" in m:
        bits.append(f"r2 rho {_number(m['r2_rho'], '.4f')}")
    if "final" in op:
        bits.append(f"order {_number(op['final'], '.2f')} %")
    if finite(summary.get("total_s")):
        bits.append(f"{summary['total_s']:.1f} s")
    if summary.get("status") != "stable" and summary.get("status_reason"):
        # Cut at a word, marked: a cut mid-number ("H = )") read as a broken message.
        bits.append(textwrap.shorten(str(summary["status_reason"]), 120, placeholder=" …"))
    return ", ".join(bits)


class RunsProgress:
    """Context manager: ``add(n)`` runs to do, ``started(label)``, ``finished(label, ...)``."""

    def __init__(self, title: str, quiet: bool = False):
        self.title = title
        self.quiet = quiet
        self.total = 0
        self.done = 0
        self.running = 0
        self.bar = None
        self.t0 = time.perf_counter()
        self.last = self.t0

    def __enter__(self):
        if not self.quiet and sys.stderr.isatty():
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
            )

            self.bar = Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                                MofNCompleteColumn(), TimeElapsedColumn(),
                                TextColumn("{task.fields[note]}"),
                                console=Console(stderr=True), transient=False)
            self.bar.__enter__()
            self.task = self.bar.add_task(self.title, total=0, note="")
        return self

    def say(self, msg: str) -> None:
        if self.quiet:
            return
        if self.bar is not None:
            self.bar.console.print(msg, highlight=False, markup=False)
        else:
            print(f"[{self.title}] {msg}", file=sys.stderr, flush=True)

    def add(self, n: int) -> None:
        self.total += n
        if self.bar is not None:
            self.bar.update(self.task, total=self.total)

    def started(self, label: str) -> None:
        self.running += 1
        if self.quiet:
            return
        if self.bar is not None:
            self.bar.update(self.task, note=f"{self.running} running")
        else:
            self.last = time.perf_counter()
            self.say(f"start {label}")

    def finished(self, label: str, status: str, note: str = "") -> None:
        self.done += 1
        self.running = max(self.running - 1, 0)
        self.last = time.perf_counter()
        if self.quiet:
            return
        tail = f" ({note})" if note else ""
        if self.bar is not None:
            from rich.text import Text

            self.bar.console.print(Text(f"{label}: ", end="")
                                   + Text(status, style=COLOURS.get(status, "")) + Text(tail))
            self.bar.update(self.task, completed=self.done, note=f"last: {status}")
        else:
            self.say(f"{self.done}/{self.total} {label}: {status}{tail}")

    def tick(self, unfinished: int) -> None:
        now = time.perf_counter()
        if self.quiet or self.bar is not None or now - self.last < HEARTBEAT_S:
            return
        self.last = now
        self.say(f"{self.done}/{self.total} done, {unfinished} running or queued "
                 f"({now - self.t0:.0f} s)")

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.__exit__(*exc)
        return False
