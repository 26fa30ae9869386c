"""Run outcomes the suite classifies (docs/metrics.md, "Statuses").

A scheme or the driver raises one of these; the runner turns it into the
run's status with its reason and time. Anything else is a bug (exit 1).
Bad input is :class:`ConfigError` (exit 2), raised before anything is written.
"""

from __future__ import annotations


class ConfigError(ValueError):
    """Bad input: names the source (file, ``--set``, option), the key and the problem."""

    def __init__(self, source: str, key: str | None, problem: str):
        self.source, self.key, self.problem = source, key, problem
        where = f"{source}: " if source else ""
        at = f"key '{key}': " if key else ""
        super().__init__(f"{where}{at}{problem}")


class RunOutcome(Exception):
    status = "unstable"

    def __init__(self, reason: str, t: float | None = None, **numbers):
        super().__init__(reason)
        self.reason = reason
        self.t = t
        self.numbers = numbers


class Infeasible(RunOutcome):
    """The configuration cannot be set up (stated with its numbers)."""

    status = "infeasible"


class Unstable(RunOutcome):
    """The run broke: non-finite state, hard-core breach, energy error..."""

    status = "unstable"


class Timeout(RunOutcome):
    """The per-run wall-clock guard ``run.max_wall_s`` was hit."""

    status = "timeout"
