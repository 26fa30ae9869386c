"""The plan: the runs (:class:`RunSpec`) and sweeps (:class:`SweepSpec`) the
report reads. Each study declares its own (``report.studies``); the default
plan is their union (:func:`psph_bench.report.studies.default_plan`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from psph_bench import config as config_mod
from psph_bench.config import CONFIG_DIR

SCHEME_ORDER = ("mpm", "gsph", "psph")
STATUSES = ("stable", "inaccurate", "unstable", "infeasible", "timeout")
#: Statuses that leave no measurement to put in a table.
NO_RESULT = frozenset({"unstable", "infeasible", "timeout"})
PAPER_VALUES = CONFIG_DIR / "paper_values.yaml"


@dataclass(frozen=True)
class RunSpec:
    """One run the report reads.

    Parameters
    ----------
    role : what the run feeds: ``"sod"`` (Tables 3-4, Figure 3), ``"blast"``
        (Tables 5-6, Figure 4), ``"settling"`` (Tables 1-2, Figure 2, g(r)).
    config : the case YAML, relative to ``configs/`` (or an absolute path).
    scheme : scheme name.
    overrides : ``--set`` items applied to the config.
    label : how the report names the setting when it stands in for another.
    fallback_for : ``id`` of the planned run this one stands in for; it is
        needed (and run) only when that run, and every stand-in listed before
        this one, has no result.
    side : for a run of a side study (PySPH parity, the dissipation studies,
        the scenes), the study's description of it; None for a run of the
        paper's suite.
    full_only : run only by the full build (``--full``); a default build reads
        it where it is done, or from the copy of its summary a full build
        committed under ``summaries/`` (the same hash: the same code), and
        otherwise lists it as not run without calling it missing.
    """

    role: str
    config: str
    scheme: str
    overrides: tuple[str, ...] = ()
    label: str = ""
    fallback_for: str | None = None
    side: Any = None  # a side study's run (ParityRun, StudyRun, SceneRun); None: the paper's suite
    full_only: bool = False

    @property
    def id(self) -> str:
        base = f"{self.role}/{self.scheme}"
        return f"{base}[{self.label}]" if self.fallback_for else base

    def path(self) -> Path:
        p = Path(self.config)
        return p if p.is_absolute() else CONFIG_DIR / p

    def command(self, here: bool = False) -> str:
        """The ``psph run`` line that makes this run: its config relative to the
        repository (the report's form), or, ``here``, usable as printed from
        the current directory (the missing-run list's)."""
        sets = "".join(f" --set {o}" for o in self.overrides)
        return f"psph run {rel_config(self.path(), here)} --scheme {self.scheme}{sets}"


@dataclass(frozen=True)
class SweepSpec:
    """One sweep the report reads (``role``: ``table1``, ``fine``, ``tradeoff``, ``extremes``)."""

    role: str
    config: str
    full_only: bool = False

    def path(self) -> Path:
        p = Path(self.config)
        return p if p.is_absolute() else CONFIG_DIR / p

    def command(self, here: bool = False) -> str:
        return f"psph sweep {rel_config(self.path(), here)}"

@dataclass(frozen=True)
class Plan:
    runs: tuple[RunSpec, ...]
    sweeps: tuple[SweepSpec, ...] = ()
    paper: Path = PAPER_VALUES

def rel_config(p: Path, here: bool = False) -> str:
    """``p`` relative to the repository root, or, ``here``, to the current
    directory (absolute when it lies outside it), so that a printed command
    runs as printed from where the user is."""
    base = Path.cwd().resolve() if here else config_mod.REPO_ROOT
    try:
        return str(p.resolve().relative_to(base))
    except ValueError:
        return str(p.resolve()) if here else str(p)


def suite_runs(case: str) -> list[RunSpec]:
    """The paper-suite run of every scheme on ``case`` (``sod``, ``blast``)."""
    return [RunSpec(case, f"{case}.yaml", s) for s in SCHEME_ORDER]


def settling_runs() -> list[RunSpec]:
    """Settling at Table 1's counts, its stand-ins, and the shared start.

    Settling runs at Table 1's counts (the settling config's ``neighbours``),
    twice: from the raw random start (role ``settling``: Tables 1-2, Figure 2)
    and with ``shared_start: true`` (role ``settling_shared``: every scheme from
    P-SPH's pre-passed positions, the controlled comparison docs/schemes.md
    asks the report to show beside it). P-SPH's 25 neighbours is infeasible
    with ``eps_unit: support`` (the lattice check admits about 12.3-22.3 in 2D
    at eps = 0.45: ``schemes.psph.feasible_range(2)``), so two stand-ins
    follow: the same count with ``eps_unit: spacing`` and 18, inside the count
    range the lattice check admits, with the default reading.
    """
    runs = [RunSpec("settling", "settling.yaml", s) for s in SCHEME_ORDER]
    runs += [
        RunSpec(
            "settling",
            "settling.yaml",
            "psph",
            ("psph.eps_unit=spacing",),
            label="eps_unit: spacing",
            fallback_for="settling/psph",
        ),
        RunSpec(
            "settling",
            "settling.yaml",
            "psph",
            ("schemes=[psph]", "neighbours={psph: 18}"),
            label="N_ngb 18",
            fallback_for="settling/psph",
        ),
    ]
    runs += [
        # P-SPH's pre-pass does not converge at its Table 1 count (25 is
        # inside the hard core on the lattice): the shared start is P-SPH's
        # pre-pass at 15, the count it settles at in the neighbour sweep.
        RunSpec("settling_shared", "settling.yaml", s, ("shared_start=true", "neighbours.psph=15"),
                label="shared start: P-SPH pre-pass at N_ngb 15")
        for s in SCHEME_ORDER
    ]
    return runs


#: The sweeps of the default suite (the last three only with ``--full``).
TABLE1_SWEEP = SweepSpec("table1", "sweeps/neighbours.yaml")
FINE_SWEEP = SweepSpec("fine", "sweeps/neighbours_fine.yaml", full_only=True)
TRADEOFF_SWEEP = SweepSpec("tradeoff", "sweeps/tradeoff.yaml", full_only=True)
EXTREMES_SWEEP = SweepSpec("extremes", "sweeps/extremes.yaml", full_only=True)
