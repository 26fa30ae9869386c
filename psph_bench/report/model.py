"""The table model: a paper table (:class:`Table` of :class:`Row` cells), an
extra table (:class:`Extra`, a data frame with notes), and the number formats
the cells use. Pure data: the formats module writes them out."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from psph_bench import figures as figs


@dataclass
class Row:
    key: str  # machine name (r2, w_rt, ...)
    label: str  # markdown label
    tex: str  # LaTeX label
    better: str | None  # "larger" | "smaller" | "wider" | None (not ranked)
    cells: dict[str, dict]  # scheme -> {text, value, status, summary, label, paper, paper_text}

@dataclass
class Table:
    name: str  # table1 ... table6
    title: str
    cite: str
    caption: str
    schemes: list[str]
    rows: list[Row]
    verdicts: list[str] = field(default_factory=list)
    verdict: str = ""
    settings: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    figure: str | None = None


@dataclass
class Extra:
    name: str  # extra_<name>
    title: str
    df: pd.DataFrame
    notes: list[str] = field(default_factory=list)
    #: A figure (file name under figures/) shown right after the table, not among the others.
    figure: str | None = None
    #: A paragraph printed between the title and the table (what is measured).
    intro: str = ""
    #: A one-line verdict, repeated under "Verdicts at a glance".
    verdict: str = ""


def scheme_label(scheme: str) -> str:
    """The scheme's display name (its module's ``LABEL``)."""
    return figs.label(scheme)


def fmt_num(v: Any, spec: str = ".4g") -> str:
    if v is None:
        return "n/a"
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    if not math.isfinite(f):
        return "n/a"
    if spec == "int" or (spec == ".4g" and f.is_integer() and abs(f) < 1e6):
        return str(int(round(f)))
    return format(f, spec)

def fmt2(v: Any) -> str:
    return fmt_num(v, ".2f")

def fmt4(v: Any) -> str:
    return fmt_num(v, ".4f")

def extra_fmt(v: Any) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if f != 0 and (abs(f) < 1e-3 or abs(f) >= 1e5):
            return f"{f:.3e}"
        return f"{f:.4g}"
    return str(v)
