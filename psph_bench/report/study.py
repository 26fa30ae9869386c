"""What a study is, and what it can add to the report.

A study (one paper table, a figure, or one of the suite's own studies) is a
:class:`Study`: the runs and sweeps it needs (its part of the plan) and a
``build`` function that reads them from the gathered results and adds its
tables, extra tables, figures and files to a :class:`Build`. The registry,
in REPORT.md's order, is ``psph_bench.report.studies.STUDIES``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from psph_bench import figures as figs
from psph_bench.report.gathering import Gathered
from psph_bench.report.model import Extra, Table
from psph_bench.report.plan import RunSpec, SweepSpec


@dataclass
class Build:
    """Everything the studies render, in memory, before anything is written."""

    g: Gathered
    paper: dict
    tables: dict[str, Table] = field(default_factory=dict)
    extras: list[Extra] = field(default_factory=list)
    figures: dict[str, str] = field(default_factory=dict)  # file name -> caption
    files: dict[str, bytes] = field(default_factory=dict)  # path under the root -> bytes
    notes: list[str] = field(default_factory=list)

    @property
    def roles(self) -> set[str]:
        """The run roles the plan lists (a study renders only where its runs are planned)."""
        return {s.role for s in self.g.plan.runs}

    def table(self, t: Table) -> None:
        self.tables[t.name] = t

    def extra(self, x: Extra | None) -> None:
        if x is not None:
            self.extras.append(x)

    def figure(self, name: str, fig, caption: str) -> None:
        self.files[f"figures/{name}"] = figs.png_bytes(fig)
        self.figures[name] = caption

    def file(self, rel: str, data: bytes) -> None:
        self.files[rel] = data

    def csv(self, rel: str, df) -> None:
        self.files[rel] = df.to_csv(index=False, lineterminator="\n").encode()

    def note(self, text: str) -> None:
        self.notes.append(text)


@dataclass(frozen=True)
class Study:
    """One study: its name, the runs and sweeps it reads, and how it renders."""

    name: str
    build: Callable[[Build], None]
    runs: tuple[RunSpec, ...] = ()
    sweeps: tuple[SweepSpec, ...] = ()
