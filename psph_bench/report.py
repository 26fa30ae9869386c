"""``psph report``: Tables 1-6, the extra tables, the figures and REPORT.md.

The report is driven by a small declarative :class:`Plan` (the runs and
sweeps it reads; :func:`default_plan` is the suite's). :func:`build_report`

1. gathers what exists: each planned run's directory (``runner.run_dir_for``
   + ``runner.load_summary``: only directories with DONE count) and each
   planned sweep's ``results/sweeps/<name>/index.csv``;
2. with anything missing, returns the list and writes nothing (the CLI exits
   2), unless ``run_missing``: then it runs what is missing (``runner.run_one``,
   ``sweep.run_sweep``) and gathers again;
3. reads every input (summaries, snapshots, sweep rows), renders every table
   and figure in memory, and only then writes them all, each atomically, so a
   failure never leaves a half-updated set.

A planned run that has no result (``infeasible``, ``unstable``, ``timeout``)
keeps its status in the table cell; where the plan names a stand-in
(``RunSpec.fallback_for``, e.g. P-SPH with ``eps_unit: spacing`` for the
infeasible 25-neighbour settling run), or the neighbour sweep has a stable
count nearby, that value is shown beside it, labelled as such.

Every committed cell can be traced: the tables' CSV files name the summary
(``results/summaries/<config>/<scheme>/<hash>.json``, a copy of the run's
summary.json) each value came from.
"""

from __future__ import annotations

import json
import math
import os
import re
import sys
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pandas as pd
import yaml

from psph_bench import config as config_mod
from psph_bench import io
from psph_bench.config import CONFIG_DIR, ConfigError

SCHEME_ORDER = ("mpm", "gsph", "psph")
PARITY = "pysph_"  # role prefix of the runs on PySPH's own set-ups
# MPM settings run beside the default on PySPH's set-ups: role suffix ->
# (label, overrides). The suite's MPM default is the paper's C4 kernel at
# N_ngb 6 with PySPH's alpha_u = 0.1; PySPH 1.0b2's own MPM adds a Gaussian
# kernel at h = 1.2 dx (N_ngb = 7.2 in 1D) and its alpha switch.
PARITY_SETTINGS = {
    "switch": ("Morris-Monaghan switch", ("mpm.switch=morris_monaghan",)),
    "cullen_dehnen": ("Cullen-Dehnen switch", ("mpm.switch=cullen_dehnen",)),
    "price2008": ("Price 2008's α_u = 1", ("mpm.alpha_u=1.0",)),
    "gaussian": ("PySPH's kernel (Gaussian, h = 1.2 dx)",
                 ("kernel=gaussian", "neighbours.mpm=7.2")),
    # PySPH's discretisation whole: its kernel and its dissipation kernel average.
    "pysph_form": ("PySPH's kernel and dissipation average (hbar)",
                   ("kernel=gaussian", "neighbours.mpm=7.2", "mpm.dissipation_kernel=hbar")),
}
STUDY = "dissipation_"  # role prefix of the dissipation studies' runs


class Study(NamedTuple):
    """One dissipation parameter run at each of its values on both shock tubes
    at the paper's gamma, everything else at its default: a default's evidence."""

    label: str                  # the parameter as the table names it
    keys: dict[str, str]        # scheme -> its config key
    values: tuple               # the values run
    design: Any = None          # schemes.md's value (the same for every scheme)


#: The studies behind the dissipation defaults (extra_dissipation): the
#: conductivity coefficient (mpm.alpha_u 0.1, psph.alpha_u 1) and MPM's
#: kernel average in the dissipation terms (mpm.dissipation_kernel mean).
STUDIES = (
    Study("α_u", {"mpm": "mpm.alpha_u", "psph": "psph.alpha_u"}, (0.1, 0.3, 1.0), 1.0),
    Study("dissipation kernel", {"mpm": "mpm.dissipation_kernel"}, ("mean", "hbar"), "mean"),
)
#: A default leaves schemes.md's value only for one that lowers L1(rho) by more
#: than this fraction on both shock tubes, stable on both: the bar that keeps
#: a one-percent difference from rewriting the design.
STUDY_DEPART = 0.05
#: A metric whose values over the study differ by at most this fraction is a tie.
STUDY_TIE = 0.001
#: The metrics the study compares (lower is better for each) and their labels.
STUDY_METRICS = {
    "l1_rho": "L1 ρ", "l1_u": "L1 u", "l1_p": "L1 P", "l1_e": "L1 e",
    "entropy_error": "entropy", "w_rt_rho": "W_rt ρ", "w_cd_rho": "W_cd ρ",
    "w_sw_rho": "W_sw ρ", "precursor": "precursor",
}
STATUSES = ("stable", "inaccurate", "unstable", "infeasible", "timeout")
#: Statuses that leave no measurement to put in a table.
NO_RESULT = frozenset({"unstable", "infeasible", "timeout"})
PAPER_VALUES = CONFIG_DIR / "paper_values.yaml"


# ---------------------------------------------------------------------------
# The plan
# ---------------------------------------------------------------------------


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
    """

    role: str
    config: str
    scheme: str
    overrides: tuple[str, ...] = ()
    label: str = ""
    fallback_for: str | None = None

    @property
    def id(self) -> str:
        base = f"{self.role}/{self.scheme}"
        return f"{base}[{self.label}]" if self.fallback_for else base

    def path(self) -> Path:
        p = Path(self.config)
        return p if p.is_absolute() else CONFIG_DIR / p

    def command(self) -> str:
        sets = "".join(f" --set {o}" for o in self.overrides)
        return f"psph run {_rel_config(self.path())} --scheme {self.scheme}{sets}"


@dataclass(frozen=True)
class SweepSpec:
    """One sweep the report reads (``role``: ``table1``, ``fine``, ``tradeoff``, ``extremes``)."""

    role: str
    config: str
    full_only: bool = False

    def path(self) -> Path:
        p = Path(self.config)
        return p if p.is_absolute() else CONFIG_DIR / p

    def command(self) -> str:
        return f"psph sweep {_rel_config(self.path())}"


@dataclass(frozen=True)
class Plan:
    runs: tuple[RunSpec, ...]
    sweeps: tuple[SweepSpec, ...] = ()
    paper: Path = PAPER_VALUES


def default_plan() -> Plan:
    """The default suite: every scheme on sod, blast and settling, and the sweeps.

    Settling runs at Table 1's counts (the settling config's ``neighbours``),
    twice: from the raw random start (role ``settling``: Tables 1-2, Figure 2)
    and with ``shared_start: true`` (role ``settling_shared``: every scheme from
    P-SPH's pre-passed positions, the controlled comparison schemes.md asks the
    report to show beside it). P-SPH's 25 neighbours is infeasible with
    ``eps_unit: support`` (the lattice check admits about 12.3-22.3 in 2D at
    eps = 0.45: ``schemes.psph.feasible_range(2)``), so two stand-ins follow:
    the same count with ``eps_unit: spacing`` and 18, inside the count range
    the lattice check admits, with the default reading.
    """
    runs: list[RunSpec] = []
    for case in ("sod", "blast"):
        runs += [RunSpec(case, f"{case}.yaml", s) for s in SCHEME_ORDER]
    # PySPH's own set-ups (gamma 1.4): the accuracy targets of the solvers,
    # and MPM beside its default with the settings that separate it from
    # PySPH's MPM (PARITY_SETTINGS), one at a time.
    for case in ("sod", "blast"):
        runs += [RunSpec(f"{PARITY}{case}", f"{case}.yaml", s, ("gamma=1.4",))
                 for s in SCHEME_ORDER]
        runs += [RunSpec(f"{PARITY}{case}_{key}", f"{case}.yaml", "mpm", ("gamma=1.4", *sets),
                         label=label) for key, (label, sets) in PARITY_SETTINGS.items()]
    # The dissipation studies behind the defaults (extra_dissipation).
    for case in ("sod", "blast"):
        runs += [RunSpec(f"{STUDY}{case}_{key}={v}", f"{case}.yaml", s, (f"{key}={v}",),
                         label=f"{st.label} = {_study_value(v)}")
                 for st in STUDIES for s, key in st.keys.items() for v in st.values]
    runs += [RunSpec("settling", "settling.yaml", s) for s in SCHEME_ORDER]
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
    sweeps = (
        SweepSpec("table1", "sweeps/neighbours.yaml"),
        SweepSpec("fine", "sweeps/neighbours_fine.yaml", full_only=True),
        SweepSpec("tradeoff", "sweeps/tradeoff.yaml", full_only=True),
        SweepSpec("extremes", "sweeps/extremes.yaml", full_only=True),
    )
    return Plan(tuple(runs), sweeps)


def _rel_config(p: Path) -> str:
    try:
        return str(p.resolve().relative_to(config_mod.REPO_ROOT))
    except ValueError:
        return str(p)


# ---------------------------------------------------------------------------
# Gathering
# ---------------------------------------------------------------------------


@dataclass
class Entry:
    """A planned run: its resolved configuration, directory and summary (None until DONE)."""

    spec: RunSpec
    cfg: dict
    run_cfg: dict
    run_dir: Path
    summary: dict | None

    @property
    def status(self) -> str | None:
        return None if self.summary is None else self.summary.get("status")

    @property
    def has_result(self) -> bool:
        return self.summary is not None and self.status not in NO_RESULT

    def describe(self) -> str:
        return f"{self.spec.command()}  (-> {self.run_dir})"


@dataclass
class Source:
    """Where a table value comes from: a finished run's summary."""

    summary: dict
    run_dir: Path
    label: str = ""  # "" for the planned run itself; else the stand-in's name
    origin: str = ""  # the command that reproduces it

    @property
    def status(self) -> str:
        return str(self.summary.get("status"))

    @property
    def summary_ref(self) -> str:
        return summary_relpath(self.summary)


@dataclass
class Pick:
    """The value source chosen for one scheme in one role."""

    scheme: str
    primary: Entry
    used: Source | None

    @property
    def substituted(self) -> bool:
        return self.used is not None and bool(self.used.label)


@dataclass
class SweepData:
    spec: SweepSpec
    name: str
    index: Path
    rows: pd.DataFrame  # the index, one row per run, plus a `_summary` column of dicts
    swept: list[str]  # the swept columns (those before `config` in the index)


@dataclass
class Gathered:
    plan: Plan
    root: Path
    full: bool
    entries: dict[str, Entry]
    sweeps: dict[str, SweepData]
    missing: list[str]
    runs_to_do: list[Entry]
    sweeps_to_do: list[SweepSpec]


def summary_relpath(summary: dict) -> str:
    """Where the report copies a run's summary: ``summaries/<config>/<scheme>/<hash>.json``."""
    return f"summaries/{summary['config']}/{summary['scheme']}/{summary['hash']}.json"


def _resolve_run_dir(path: str | Path, root: Path) -> Path:
    """A run directory named in an index or summary, relocated under ``root`` if moved."""
    p = Path(str(path))
    if p.exists():
        return p
    parts = p.parts
    if "runs" in parts:
        i = len(parts) - 1 - parts[::-1].index("runs")
        q = root.joinpath(*parts[i:])
        if q.exists():
            return q
    if not p.is_absolute():
        q = root / p
        if q.exists():
            return q
    return p


def _sweep_name(path: Path) -> str:
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError):
        data = {}
    name = data.get("name") if isinstance(data, dict) else None
    return str(name) if name else path.stem


#: Index columns that are not swept values (psph_bench.sweep's layout).
_INDEX_LEAD = ("part", "config", "scheme", "variant")
_INDEX_STATUS = ("refined", "status", "status_reason", "status_time")


def _swept_columns(cols: list[str]) -> list[str]:
    """The swept columns of an index: ``part``/``variant`` and those between the lead and status."""
    out = [c for c in ("part", "variant") if c in cols]
    stop = min((cols.index(c) for c in _INDEX_STATUS if c in cols), default=len(cols))
    out += [c for c in cols[:stop] if c not in _INDEX_LEAD]
    return out


def _load_index(spec: SweepSpec, root: Path) -> tuple[SweepData | None, str | None]:
    """The sweep's rows (current code version) with each row's summary, or why it is missing.

    With :mod:`psph_bench.sweep` available the grid is expanded for the current
    code version (``sweep.expand``): every point must have a finished run, and
    a sweep that refines its ranges must say ``complete`` in its sweep.json;
    the rows are ``sweep.collect``'s (what ``run_sweep`` writes to index.csv).
    Without it, the index file is read and each row's run must be DONE and from
    the current code version.
    """
    path = spec.path()
    if not path.exists():
        return None, f"{spec.command()}  (sweep file {_rel_config(path)} does not exist)"
    current = io.code_version()
    current_src = io.source_hash()
    try:
        from psph_bench import sweep as sweep_mod
    except ImportError:
        sweep_mod = None
    if sweep_mod is not None and all(
        hasattr(sweep_mod, n) for n in ("load_sweep", "expand", "collect")
    ):
        sw = sweep_mod.load_sweep(path)
        name = sw.name
        index = root / "sweeps" / name / "index.csv"
        points = sweep_mod.expand(sw, root)
        dirs = list(dict.fromkeys(p.run_dir for p in points))
        undone = [d for d in dirs if not (Path(d) / "DONE").exists()]
        if undone:
            return None, (
                f"{spec.command()}  ({len(undone)} of {len(dirs)} runs not done for "
                f"code version {current})"
            )
        if any(getattr(p, "refine", None) for p in sw.parts):
            info_path = index.parent / "sweep.json"
            try:
                complete = bool(json.loads(info_path.read_text()).get("complete"))
            except (OSError, json.JSONDecodeError):
                complete = False
            if not complete:
                return None, f"{spec.command()}  (range refinement not complete: {info_path})"
        df = sweep_mod.collect(sw, root)
    else:
        name = _sweep_name(path)
        index = root / "sweeps" / name / "index.csv"
        if not index.exists():
            return None, f"{spec.command()}  (no index at {index})"
        df = pd.read_csv(index, keep_default_na=False, na_values=[""])
    df = df.reset_index(drop=True)
    summaries: list[dict | None] = []
    stale = undone_n = 0
    for _, row in df.iterrows():
        rd = row.get("run_dir")
        s = _load_done(_resolve_run_dir(rd, root)) if isinstance(rd, str) and rd else None
        if s is None:
            undone_n += 1
        elif s.get("source_hash", current_src) != current_src:
            stale += 1
        summaries.append(s)
    if undone_n or stale or df.empty:
        why = []
        if df.empty:
            why.append("no finished run in the index")
        if undone_n:
            why.append(f"{undone_n} of {len(df)} indexed runs not done")
        if stale:
            why.append(f"{stale} of {len(df)} runs from another code version than {current}")
        return None, f"{spec.command()}  ({'; '.join(why)}; index {index})"
    df = df.copy()
    df["_summary"] = summaries
    return SweepData(spec, name, index, df, _swept_columns(list(df.columns))), None


def _load_done(run_dir: Path) -> dict | None:
    from psph_bench.runner import load_summary

    try:
        return load_summary(run_dir)
    except (OSError, json.JSONDecodeError):
        return None


def gather(plan: Plan, root: Path, full: bool) -> Gathered:
    """Everything the report reads that exists now, and what is missing."""
    from psph_bench.runner import run_dir_for

    entries: dict[str, Entry] = {}
    for spec in plan.runs:
        cfg = config_mod.load(spec.path(), list(spec.overrides))
        if spec.scheme not in cfg["neighbours"]:
            raise ConfigError(
                str(spec.path()), "neighbours", f"no target neighbour count for '{spec.scheme}'"
            )
        run_dir, run_cfg = run_dir_for(cfg, spec.scheme, root)
        entries[spec.id] = Entry(spec, cfg, run_cfg, run_dir, _load_done(run_dir))
    missing: list[str] = []
    to_do: list[Entry] = []
    for e in entries.values():
        if e.spec.fallback_for is None:
            if e.summary is None:
                to_do.append(e)
        elif _fallback_needed(e, plan, entries) and e.summary is None:
            to_do.append(e)
    missing += [e.describe() for e in to_do]
    sweeps: dict[str, SweepData] = {}
    sweeps_to_do: list[SweepSpec] = []
    for spec in plan.sweeps:
        if spec.full_only and not full:
            continue
        data, why = _load_index(spec, root)
        if data is None:
            missing.append(str(why))
            sweeps_to_do.append(spec)
        else:
            sweeps[spec.role] = data
    return Gathered(plan, root, full, entries, sweeps, missing, to_do, sweeps_to_do)


def _fallback_needed(e: Entry, plan: Plan, entries: dict[str, Entry]) -> bool:
    """A stand-in is needed when its primary and every earlier stand-in ran without result."""
    primary = entries.get(e.spec.fallback_for or "")
    if primary is None:
        raise ConfigError(
            "report plan",
            e.spec.id,
            f"stands in for '{e.spec.fallback_for}', which the plan does not list",
        )
    if primary.summary is None or primary.has_result:
        return False
    for other in plan.runs:
        if other.id == e.spec.id:
            return True
        if other.fallback_for == e.spec.fallback_for:
            o = entries[other.id]
            if o.summary is None or o.has_result:
                return False
    return True


# ---------------------------------------------------------------------------
# Running what is missing
# ---------------------------------------------------------------------------


def _init_worker() -> None:  # pragma: no cover - runs in a spawned worker
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")


def _run_task(cfg: dict, scheme: str, root: str) -> str:  # pragma: no cover - worker
    from psph_bench.runner import run_one

    return run_one(cfg, scheme, Path(root))["status"]


def _say(msg: str, quiet: bool) -> None:
    if not quiet:
        print(f"[report] {msg}", file=sys.stderr, flush=True)


def _run_missing(g: Gathered, workers: int | None, quiet: bool) -> None:
    from psph_bench.runner import run_one

    todo = g.runs_to_do
    n_workers = workers if workers is not None else (os.cpu_count() or 1)
    if len(todo) > 1 and n_workers > 1:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        _say(f"running {len(todo)} missing runs on {min(n_workers, len(todo))} workers", quiet)
        with ProcessPoolExecutor(
            max_workers=min(n_workers, len(todo)),
            mp_context=mp.get_context("spawn"),
            initializer=_init_worker,
        ) as pool:
            futs = {pool.submit(_run_task, e.cfg, e.spec.scheme, str(g.root)): e for e in todo}
            errors = []
            for fut, e in futs.items():
                try:
                    _say(f"{e.spec.id}: {fut.result()}", quiet)
                except Exception as exc:  # a bug in a run: finish the others, then report
                    errors.append(f"{e.spec.command()}: {type(exc).__name__}: {exc}")
            if errors:
                raise RuntimeError(
                    "runs crashed (not a stability outcome):\n  " + "\n  ".join(errors)
                )
    else:
        for e in todo:
            _say(f"running {e.spec.command()}", quiet)
            s = run_one(e.cfg, e.spec.scheme, g.root)
            _say(f"{e.spec.id}: {s['status']} ({s['status_reason']})", quiet)
    if g.sweeps_to_do:
        try:
            from psph_bench.sweep import run_sweep
        except ImportError as exc:
            raise ConfigError(
                "psph report",
                None,
                f"the sweep module is not available ({exc}); cannot run "
                + ", ".join(s.config for s in g.sweeps_to_do),
            ) from None
        for spec in g.sweeps_to_do:
            if not spec.path().exists():
                raise ConfigError(str(spec.path()), None, "sweep file not found")
            _say(f"running {spec.command()}", quiet)
            out = run_sweep(spec.path(), root=g.root, workers=workers, quiet=quiet)
            _say(
                f"sweep {out.get('name')}: {out.get('runs')} runs, {out.get('ran')} ran, "
                f"{out.get('failed')} failed",
                quiet,
            )


# ---------------------------------------------------------------------------
# Picking the value source per scheme
# ---------------------------------------------------------------------------


def _source(e: Entry) -> Source:
    assert e.summary is not None
    return Source(
        e.summary, e.run_dir, e.spec.label if e.spec.fallback_for else "", e.spec.command()
    )


def schemes_in(g: Gathered, role: str) -> list[str]:
    seen = [s.scheme for s in g.plan.runs if s.role == role and s.fallback_for is None]
    order = [s for s in SCHEME_ORDER if s in seen] + [s for s in seen if s not in SCHEME_ORDER]
    return list(dict.fromkeys(order))


def pick(g: Gathered, role: str, scheme: str) -> Pick:
    primary = g.entries[f"{role}/{scheme}"]
    if primary.has_result:
        return Pick(scheme, primary, _source(primary))
    for spec in g.plan.runs:
        if spec.fallback_for == primary.spec.id:
            e = g.entries[spec.id]
            if e.has_result:
                return Pick(scheme, primary, _source(e))
    if role == "settling" and "table1" in g.sweeps:
        sub = _nearest_sweep_run(
            g.sweeps["table1"], scheme, float(primary.cfg["neighbours"][scheme]), g.root
        )
        if sub is not None:
            return Pick(scheme, primary, sub)
    return Pick(scheme, primary, None)


def _nearest_sweep_run(sw: SweepData, scheme: str, target: float, root: Path) -> Source | None:
    rows = sw.rows[(sw.rows["scheme"] == scheme) & (sw.rows["status"] == "stable")]
    if rows.empty or "neighbours" not in rows:
        return None
    if "variant" in rows:
        main = _main_variant(list(dict.fromkeys(rows["variant"].fillna("").astype(str))))
        same = rows[rows["variant"].fillna("").astype(str) == main]
        rows = same if not same.empty else rows
    dist = (rows["neighbours"].astype(float) - target).abs()
    row = rows.loc[dist.idxmin()]
    variant = (
        f", {row['variant']}"
        if isinstance(row.get("variant"), str) and row["variant"] not in ("", "default")
        else ""
    )
    label = f"N_ngb {_fmt_num(row['neighbours'])}{variant}, nearest stable count in the sweep"
    s = row["_summary"]
    return Source(s, _resolve_run_dir(row["run_dir"], root), label, sw.spec.command())


# ---------------------------------------------------------------------------
# Table model and writers
# ---------------------------------------------------------------------------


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


def scheme_label(scheme: str) -> str:
    from psph_bench.schemes import SCHEMES

    mod = SCHEMES.get(scheme)
    return getattr(mod, "LABEL", scheme.upper()) if mod is not None else scheme.upper()


def _md_escape(s: str) -> str:
    return str(s).replace("|", "\\|").replace("\n", " ")


def markdown_table(
    header: list[str], rows: Iterable[list[Any]], align: list[str] | None = None
) -> str:
    """A GitHub-flavoured markdown table (no dependency on tabulate)."""
    align = align or ["l"] + ["r"] * (len(header) - 1)
    sep = {"l": ":---", "r": "---:", "c": ":---:"}
    out = [
        "| " + " | ".join(_md_escape(h) for h in header) + " |",
        "| " + " | ".join(sep[a] for a in align) + " |",
    ]
    for r in rows:
        out.append("| " + " | ".join(_md_escape(_cell_str(c)) for c in r) + " |")
    return "\n".join(out) + "\n"


def _cell_str(c: Any) -> str:
    if c is None:
        return ""
    if isinstance(c, float):
        if not math.isfinite(c):
            return ""
        return f"{c:.4g}"
    return str(c)


_TEX_REPL = [
    ("\\", r"\textbackslash{}"),
    ("&", r"\&"),
    ("%", r"\%"),
    ("$", r"\$"),
    ("#", r"\#"),
    ("_", r"\_"),
    ("{", r"\{"),
    ("}", r"\}"),
    ("~", r"\textasciitilde{}"),
    ("^", r"\^{}"),
]
_TEX_UNICODE = {
    "–": "--",
    "—": "---",
    "×": r"$\times$",
    "≥": r"$\geq$",
    "≤": r"$\leq$",
    "ς": r"$\varsigma$",
    "ρ": r"$\rho$",
    "²": r"$^2$",
    "→": r"$\to$",
    "σ": r"$\sigma$",
    "δ": r"$\delta$",
    "ε": r"$\varepsilon$",
    "·": r"$\cdot$",
    "𝒩": r"$\mathcal{N}$",
}


def tex_escape(s: str) -> str:
    out = str(s)
    if out.startswith("$") and out.endswith("$"):
        return out  # already LaTeX
    for a, b in _TEX_REPL:
        out = out.replace(a, b) if a != "\\" else out.replace(a, "\x00")
    out = out.replace("\x00", r"\textbackslash{}")
    for a, b in _TEX_UNICODE.items():
        out = out.replace(a, b)
    return out


def latex_table(t: Table) -> str:
    cols = "l" + "rr" * len(t.schemes)
    lines = [
        f"% {t.cite}: measured by psph-bench beside the paper's value",
        "% needs \\usepackage{booktabs}",
        r"\begin{table}[ht]",
        r"\centering",
        rf"\begin{{tabular}}{{{cols}}}",
        r"\toprule",
    ]
    lines.append(
        " & "
        + " & ".join(rf"\multicolumn{{2}}{{c}}{{{tex_escape(scheme_label(s))}}}" for s in t.schemes)
        + r" \\"
    )
    lines.append(
        " ".join(rf"\cmidrule(lr){{{2 + 2 * i}-{3 + 2 * i}}}" for i in range(len(t.schemes)))
    )
    lines.append(" & " + " & ".join("measured & paper" for _ in t.schemes) + r" \\")
    lines.append(r"\midrule")
    for r in t.rows:
        cells = []
        for s in t.schemes:
            c = r.cells[s]
            cells += [tex_escape(c["text"]), tex_escape(c["paper_text"])]
        lines.append(f"{r.tex} & " + " & ".join(cells) + r" \\")
    lines += [
        r"\bottomrule",
        r"\end{tabular}",
        rf"\caption{{{tex_escape(t.title)}. {tex_escape(t.cite)}. {tex_escape(t.verdict)}}}",
        rf"\label{{tab:{t.name}}}",
        r"\end{table}",
        "",
    ]
    return "\n".join(lines)


def table_markdown(t: Table) -> str:
    header = ["quantity"]
    for s in t.schemes:
        header += [f"{scheme_label(s)} measured", f"{scheme_label(s)} paper"]
    body = []
    for r in t.rows:
        line: list[Any] = [r.label]
        for s in t.schemes:
            line += [r.cells[s]["text"], r.cells[s]["paper_text"]]
        body.append(line)
    return markdown_table(header, body)


def _rel_run_dir(p: str, root: Path | None) -> str:
    if not p or root is None:
        return p or ""
    try:
        return Path(p).resolve().relative_to(Path(root).resolve()).as_posix()
    except ValueError:
        return p


def table_csv(t: Table, root: Path | None = None) -> str:
    """The table in long form: one row per cell, with the summary and run it came from.

    ``run_dir`` is relative to the results root ``root`` (given), like ``summary``.
    """
    recs = []
    for r in t.rows:
        for s in t.schemes:
            c = r.cells[s]
            recs.append(
                {
                    "table": t.name,
                    "quantity": r.key,
                    "scheme": s,
                    "measured": c.get("value"),
                    "paper": c.get("paper"),
                    "cell": c["text"],
                    "paper_cell": c.get("paper_text"),
                    "status": c.get("status"),
                    "stand_in": c.get("label") or "",
                    "summary": c.get("summary") or "",
                    "run_dir": _rel_run_dir(c.get("run_dir") or "", root),
                    "code_version": c.get("code_version") or "",
                }
            )
    return pd.DataFrame.from_records(recs).to_csv(index=False, lineterminator="\n")


def table_file_markdown(t: Table) -> str:
    parts = [f"# {t.title}\n", f"{t.cite}: *{t.caption}*\n", table_markdown(t)]
    parts.append(f"\n**Verdict.** {t.verdict}\n")
    parts += [f"* {v}" for v in t.verdicts]
    if t.notes:
        parts.append("\nNotes:\n")
        parts += [f"* {n}" for n in t.notes]
    if t.settings:
        parts.append("\nRun settings:\n")
        parts += [f"* {s}" for s in t.settings]
    return "\n".join(parts) + "\n"


# ---------------------------------------------------------------------------
# Cells and rankings
# ---------------------------------------------------------------------------


def _fmt_num(v: Any, spec: str = ".4g") -> str:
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


def make_cell(
    p: Pick,
    getter: Callable[[dict], Any],
    fmt: Callable[[Any], str],
    paper: Any = None,
    paper_fmt: Callable[[Any], str] | None = None,
    tag: bool = True,
) -> dict:
    """One table cell: the measured text (status / stand-in labelled), its value and trace."""
    paper_fmt = paper_fmt or fmt
    base = {"paper": paper, "paper_text": paper_fmt(paper) if paper is not None else "—"}
    prim = p.primary
    pstatus = prim.status or "missing"
    if p.used is None:
        reason = (prim.summary or {}).get("status_reason", "")
        return {
            **base,
            "text": pstatus,
            "value": None,
            "status": pstatus,
            "reason": reason,
            "summary": summary_relpath(prim.summary) if prim.summary else "",
            "run_dir": str(prim.run_dir),
            "code_version": (prim.summary or {}).get("code_version"),
        }
    s = p.used.summary
    try:
        value = getter(s)
    except (KeyError, TypeError, IndexError):
        value = None
    if isinstance(value, float) and not math.isfinite(value):
        value = None
    text = fmt(value) if value is not None else "n/a"
    if tag and p.used.status == "inaccurate":
        text += " (inaccurate)"
    if p.substituted:
        text = f"{pstatus}; {text} [{p.used.label}]"
    return {
        **base,
        "text": text,
        "value": value,
        "status": p.used.status,
        "label": p.used.label,
        "summary": p.used.summary_ref,
        "run_dir": str(p.used.run_dir),
        "code_version": s.get("code_version"),
        "primary_status": pstatus,
    }


def ranking(values: dict[str, float | None], better: str) -> list[str]:
    """Schemes with a value, best first."""
    have = {k: v for k, v in values.items() if v is not None}
    sign = -1.0 if better in ("larger", "wider") else 1.0
    return sorted(have, key=lambda k: sign * float(have[k]))


def _order_text(order: list[str], values: dict[str, float | None], fmt) -> str:
    return ", then ".join(f"{scheme_label(s)} ({fmt(values[s])})" for s in order)


def judge(t: Table, fmts: dict[str, Callable[[Any], str]]) -> None:
    """Per-row and per-table verdicts: does the paper's ranking of the schemes hold?"""
    holds = judged = psph_best = 0
    lines = []
    for r in t.rows:
        if r.better is None:
            continue
        fmt = fmts.get(r.key, _fmt_num)
        paper = {s: r.cells[s].get("paper") for s in t.schemes}
        meas = {s: r.cells[s].get("value") for s in t.schemes}
        p_order = ranking(paper, r.better)
        m_order = ranking(meas, r.better)
        word = {
            "larger": "larger is better",
            "smaller": "smaller is better",
            "wider": "wider is better",
        }[r.better]
        lacking = [s for s in t.schemes if meas[s] is None]
        stand = [s for s in t.schemes if r.cells[s].get("label")]
        tag = f" (stand-in values for {', '.join(scheme_label(s) for s in stand)})" if stand else ""
        if not lacking:
            judged += 1
            if m_order == p_order:
                holds += 1
                lines.append(
                    f"{r.label} ({word}): the paper's ranking holds — measured "
                    f"{_order_text(m_order, meas, fmt)}{tag}."
                )
            else:
                lines.append(
                    f"{r.label} ({word}): the paper's ranking does **not** hold — paper "
                    f"{_order_text(p_order, paper, fmt)}; measured "
                    f"{_order_text(m_order, meas, fmt)}{tag}."
                )
            if m_order and m_order[0] == "psph":
                psph_best += 1
        else:
            why = ", ".join(f"{scheme_label(s)} {r.cells[s]['text']}" for s in lacking)
            sub_p = [s for s in p_order if s in m_order]
            if len(m_order) >= 2:
                agree = "agrees" if m_order == sub_p else "disagrees"
                lines.append(
                    f"{r.label} ({word}): cannot be judged in full ({why}); among the "
                    f"measured schemes the order {agree} with the paper — measured "
                    f"{_order_text(m_order, meas, fmt)}{tag}."
                )
            else:
                lines.append(f"{r.label} ({word}): cannot be judged ({why}).")
    ranked = [r for r in t.rows if r.better is not None]
    p_order = (
        ranking({s: ranked[0].cells[s].get("paper") for s in t.schemes}, ranked[0].better)
        if ranked
        else []
    )
    paper_rank = ", then ".join(scheme_label(s) for s in p_order)
    if judged == 0:
        verdict = (
            f"The paper's ranking ({paper_rank}) cannot be checked: not every scheme has "
            "a measured value (see the cells)."
        )
    elif holds == judged == len(ranked):
        verdict = f"The paper's ranking ({paper_rank}) holds in every row."
    elif judged == 1:
        verdict = (
            f"The paper's ranking ({paper_rank}) {'holds' if holds else 'does not hold'}"
            f" in the one row that can be judged"
            f"{'' if holds else '; P-SPH is ' + ('best there' if psph_best else 'not best there')}."
        )
    elif holds == 0:
        verdict = (
            f"The paper's ranking ({paper_rank}) holds in none of the {judged} rows "
            f"that can be judged; P-SPH is best in {psph_best} of them."
        )
    else:
        verdict = (
            f"The paper's ranking ({paper_rank}) holds in {holds} of the {judged} rows "
            f"that can be judged; P-SPH is best in {psph_best} of them."
        )
    if judged < len(ranked) and judged:
        verdict += f" {len(ranked) - judged} row(s) cannot be judged."
    t.verdict = verdict
    t.verdicts = lines


# ---------------------------------------------------------------------------
# Paper tables
# ---------------------------------------------------------------------------


def load_paper(path: Path = PAPER_VALUES) -> dict:
    try:
        return yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(str(path), None, f"cannot read the paper's values: {exc}") from None


def _f4(v: Any) -> str:
    return _fmt_num(v, ".4f")


def _f2(v: Any) -> str:
    return _fmt_num(v, ".2f")


def _fw(v: Any) -> str:
    return _fmt_num(v, ".4f")


_SHOCK_ROWS = (
    ("r2", "r²", r"$r^2$", "larger", "r2_{f}", _f4),
    ("w_rt", "W_rt (rarefaction tail)", r"$W_\mathrm{rt}$", "smaller", "w_rt_{f}", _fw),
    ("w_cd", "W_cd (contact)", r"$W_\mathrm{cd}$", "smaller", "w_cd_{f}", _fw),
    ("w_sw", "W_sw (shock)", r"$W_\mathrm{sw}$", "smaller", "w_sw_{f}", _fw),
)


def _metric_getter(key: str) -> Callable[[dict], Any]:
    return lambda s: (s.get("metrics") or {}).get(key)


def shock_table(g: Gathered, paper: dict, name: str, role: str) -> Table:
    pv = paper[name]
    fld = pv["field"]
    schemes = schemes_in(g, role)
    picks = {s: pick(g, role, s) for s in schemes}
    what = "density" if fld == "rho" else "velocity"
    case = "Sod's shock tube" if role == "sod" else "blast wave"
    rows = []
    for key, label, tex, better, mkey, fmt in _SHOCK_ROWS:
        lab = label
        if key == "w_cd" and fld == "u":
            lab = "W_cd (contact; FWHM of the velocity blip)"
        cells = {
            s: make_cell(picks[s], _metric_getter(mkey.format(f=fld)), fmt, pv.get(key, {}).get(s))
            for s in schemes
        }
        rows.append(Row(key, lab, tex, better, cells))
    t = Table(
        name,
        f"Table {name[-1]}: {case}, {what}",
        pv["cite"],
        pv["caption"].strip(),
        schemes,
        rows,
        figure="fig3_sod.png" if role == "sod" else "fig4_blast.png",
    )
    judge(t, {k: f for k, *_, f in _SHOCK_ROWS})
    t.settings = run_settings(g, role)
    t.notes = [
        f"Widths in the case's length unit, fitted over the particles of each wave's interval "
        f"inside the evaluation window (metrics.md): W = 2.563 σ of the Gaussian that, convolved "
        f"with the exact {what}, fits the particles."
    ]
    if fld == "u":
        t.notes.append(
            "The exact velocity is flat across the contact, so the velocity W_cd is "
            "the full width at half maximum of the velocity blip there (metrics.md)."
        )
    return t


def settling_rows_table2(g: Gathered, paper: dict) -> Table:
    pv = paper["table2"]
    schemes = schemes_in(g, "settling")
    picks = {s: pick(g, "settling", s) for s in schemes}
    used = paper["table1"]["used"]

    def op(key):
        return lambda s: (s.get("order_parameter") or {}).get(key)

    rows = [
        Row(
            "order_parameter",
            "ς final (% of d_l)",
            r"$\varsigma$ final (\%)",
            "smaller",
            {
                s: make_cell(picks[s], op("final"), _f2, pv["order_parameter"].get(s), _fmt_num)
                for s in schemes
            },
        ),
        Row(
            "order_parameter_initial",
            "ς initial (% of d_l)",
            r"$\varsigma$ initial (\%)",
            None,
            {s: make_cell(picks[s], op("initial"), _f2, tag=False) for s in schemes},
        ),
        Row(
            "floor",
            "lattice floor ς (best lattice in the box)",
            r"floor $\varsigma$ (\%)",
            None,
            {s: make_cell(picks[s], op("floor"), _f2, tag=False) for s in schemes},
        ),
        Row(
            "floor_row_aligned",
            "floor ς, row-aligned hexagonal",
            r"floor, row-aligned (\%)",
            None,
            {s: make_cell(picks[s], op("floor_row_aligned"), _f2, tag=False) for s in schemes},
        ),
    ]
    if "settling_shared" in {r.role for r in g.plan.runs}:
        shared = {
            s: pick(g, "settling_shared", s) if f"settling_shared/{s}" in g.entries else None
            for s in schemes
        }
        rows.append(
            Row(
                "order_parameter_shared",
                "ς final, shared start (P-SPH's pre-pass)",
                r"$\varsigma$ final, shared start (\%)",
                None,
                {
                    s: (
                        make_cell(shared[s], op("final"), _f2)
                        if shared[s] is not None
                        else {"text": "—", "value": None, "paper": None, "paper_text": "—"}
                    )
                    for s in schemes
                },
            )
        )
    rows += [
        Row(
            "neighbours",
            "N_ngb (target)",
            r"$N_\mathrm{ngb}$",
            None,
            {
                s: make_cell(
                    picks[s], lambda x: x.get("neighbours_target"), _fmt_num, used.get(s), tag=False
                )
                for s in schemes
            },
        ),
    ]
    t = Table(
        "table2",
        "Table 2: settling, order parameter ς",
        pv["cite"],
        pv["caption"].strip(),
        schemes,
        rows,
        figure="fig2_settling.png",
    )
    judge(t, {"order_parameter": _f2})
    t.settings = run_settings(g, "settling") + run_settings(g, "settling_shared")
    t.notes = [
        "ς = 100/(s d_l) Σ_k |d_l − d_k| over the distinct 6-nearest-neighbour pairs (periodic "
        "images included), in percent of the hexagonal spacing d_l = sqrt(2A/(√3 N)); the paper "
        "does not state the unit of its values.",
        "The floor is the lowest ς any lattice of the same N reaches in the periodic box: no "
        "perfect hexagonal lattice of N sites fits the 5:3 box, so 0 is out of reach; the "
        "row-aligned hexagonal floor is the stretched lattice metrics.md describes.",
    ]
    return t


def _table1_sweep_cells(g: Gathered, schemes: list[str]) -> tuple[dict, dict]:
    """Per scheme: {variant: (lo, hi, best)} from the Table-1 sweep (empty if none)."""
    out: dict[str, dict] = {s: {} for s in schemes}
    refs: dict[str, dict] = {s: {} for s in schemes}
    sw = g.sweeps.get("table1")
    if sw is None:
        return out, refs
    for (s, variant), rows in _groups(sw, schemes):
        out[s][variant] = stable_range(rows)
        refs[s][variant] = rows
    return out, refs


def _groups(sw: SweepData, schemes: list[str]):
    df = sw.rows
    var = "variant" if "variant" in df.columns else None
    for s in schemes + [x for x in df["scheme"].unique() if x not in schemes]:
        sub = df[df["scheme"] == s]
        if sub.empty:
            continue
        if var is None:
            yield (s, ""), sub
        else:
            for v in dict.fromkeys(sub[var].fillna("").astype(str)):
                yield (s, v), sub[sub[var].fillna("").astype(str) == v]


def stable_range(rows: pd.DataFrame) -> tuple[Any, Any, Any]:
    """(lo, hi, best) neighbour counts of one scheme's sweep rows.

    Uses ``psph_bench.sweep.stable_range`` when the sweep module provides it
    (the sweep owns the definition); otherwise the same rule here: the
    contiguous range of ``stable`` counts around the best one (lowest final
    order parameter, read from each row's summary).
    """
    recs = [{k: v for k, v in r.items() if k != "_summary"} for r in rows.to_dict("records")]
    try:
        from psph_bench.sweep import stable_range as _sr
    except ImportError:
        _sr = None
    if _sr is not None:
        return tuple(_sr(recs))  # type: ignore[return-value]
    df = rows.copy()
    df["_n"] = df["neighbours"].astype(float)
    df = df.sort_values("_n")
    ok = (df["status"] == "stable").to_numpy()
    if not ok.any():
        return (None, None, None)
    sig = np.array([_sigma_final(s) for s in df["_summary"]], dtype=float)
    sig = np.where(ok & np.isfinite(sig), sig, np.inf)
    ib = int(np.argmin(sig)) if np.isfinite(sig).any() else int(np.flatnonzero(ok)[0])
    lo = hi = ib
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    while hi < len(ok) - 1 and ok[hi + 1]:
        hi += 1
    n = df["_n"].to_numpy()
    return (n[lo], n[hi], n[ib])


def _sigma_final(s: Any) -> float:
    try:
        v = s["order_parameter"]["final"]
        return float(v) if v is not None else float("nan")
    except (KeyError, TypeError):
        return float("nan")


def _range_text(r: tuple) -> str:
    lo, hi, _ = r
    if lo is None:
        return "none stable"
    return f"{_fmt_num(lo)}–{_fmt_num(hi)}"


def table1(g: Gathered, paper: dict) -> Table:
    pv = paper["table1"]
    schemes = [
        s
        for s in SCHEME_ORDER
        if s in set(schemes_in(g, "settling"))
        or ("table1" in g.sweeps and s in set(g.sweeps["table1"].rows["scheme"]))
    ]
    ranges, _ = _table1_sweep_cells(g, schemes)
    has_sweep = "table1" in g.sweeps
    rng_cells: dict[str, dict] = {}
    best_cells: dict[str, dict] = {}
    width_cells: dict[str, dict] = {}
    ref = g.sweeps["table1"].index if has_sweep else None
    for s in schemes:
        p_lo, p_hi = pv["stable_range"].get(s, [None, None])
        variants = ranges.get(s, {})
        if not has_sweep:
            txt = best = "no sweep"
            main = (None, None, None)
        elif not variants:
            txt = best = "not swept"
            main = (None, None, None)
        else:
            main_key = _main_variant(list(variants))
            main = variants[main_key]
            variants = {main_key: main, **{k: v for k, v in variants.items() if k != main_key}}
            if len(variants) == 1:
                txt = _range_text(main)
                best = _fmt_num(main[2]) if main[2] is not None else "—"
            else:
                txt = "; ".join(f"{_range_text(r)} ({v or 'default'})" for v, r in variants.items())
                best = "; ".join(
                    f"{_fmt_num(r[2]) if r[2] is not None else '—'} ({v or 'default'})"
                    for v, r in variants.items()
                )
        width = (float(main[1]) - float(main[0])) if main[0] is not None else None
        common = {
            "status": "stable" if main[0] is not None else "none",
            "summary": str(ref.relative_to(g.root)) if ref is not None else "",
            "run_dir": "",
            # The versions of the scheme's sweep runs, not this report's code.
            "code_version": _sweep_scheme_versions(g.sweeps["table1"], s) if has_sweep else "",
        }
        rng_cells[s] = {
            **common,
            "text": txt,
            "value": None,
            "paper": None,
            "paper_text": f"{p_lo}–{p_hi}",
            "lo": main[0],
            "hi": main[1],
        }
        best_cells[s] = {**common, "text": best, "value": main[2], "paper": None, "paper_text": "—"}
        width_cells[s] = {
            **common,
            "text": _fmt_num(width) if width is not None else "—",
            "value": width,
            "paper": p_hi - p_lo,
            "paper_text": str(p_hi - p_lo),
        }
    rows = [
        Row("stable_range", "stable range N_i", r"$N_i$", None, rng_cells),
        Row("range_width", "range width (max − min)", r"width", "wider", width_cells),
        Row("best", "best count (lowest ς final)", r"best", None, best_cells),
    ]
    if "settling" in {s.role for s in g.plan.runs}:
        used_cells = {}
        for s in schemes:
            if f"settling/{s}" not in g.entries:
                used_cells[s] = {
                    "text": "—",
                    "value": None,
                    "paper": pv["used"].get(s),
                    "paper_text": _fmt_num(pv["used"].get(s)),
                }
                continue
            p = pick(g, "settling", s)
            c = make_cell(
                p, lambda x: x.get("neighbours_target"), _fmt_num, pv["used"].get(s), tag=False
            )
            st = p.primary.status
            if not p.substituted and p.used is not None:
                c["text"] = f"{c['text']} ({st})"
            elif p.used is None:
                c["text"] = f"{_fmt_num(p.primary.cfg['neighbours'][s])} ({st})"
            used_cells[s] = c
        rows.append(Row("used", "count used 𝒩_i (status)", r"$\mathcal{N}_i$", None, used_cells))
    t = Table(
        "table1",
        "Table 1: settling, stable neighbour range",
        pv["cite"],
        pv["caption"].strip(),
        schemes,
        rows,
        figure="fig_table1.png" if has_sweep else None,
    )
    judge(t, {"range_width": _fmt_num})
    covers = []
    for s in schemes:
        p_lo, p_hi = pv["stable_range"].get(s, [None, None])
        variants = ranges.get(s, {})
        if not variants:
            covers.append(
                f"{scheme_label(s)}: not measured ({rng_cells[s]['text']}); the paper "
                f"claims {p_lo}–{p_hi}."
            )
            continue
        for v, r in variants.items():
            name = scheme_label(s) + (f" ({v})" if len(variants) > 1 else "")
            if r[0] is None:
                covers.append(f"{name}: no stable count measured; the paper claims {p_lo}–{p_hi}.")
                continue
            word = "covers" if float(r[0]) <= p_lo and float(r[1]) >= p_hi else "does not cover"
            covers.append(
                f"{name}: the measured range {_range_text(r)} {word} the paper's {p_lo}–{p_hi}."
            )
    t.verdicts += covers
    if has_sweep:
        sw = g.sweeps["table1"]
        counts = (
            sorted({float(v) for v in sw.rows["neighbours"]}) if "neighbours" in sw.rows else []
        )
        t.settings = [
            f"sweep `{sw.spec.command()}`: {len(sw.rows)} runs, neighbour counts "
            f"{', '.join(_fmt_num(c) for c in counts)}; index "
            f"`{sw.index.relative_to(g.root)}`"
        ] + _sweep_versions(sw)
    t.settings += run_settings(g, "settling")
    t.notes = [
        "The range is the contiguous run of `stable` counts around the best count "
        "(lowest final ς); `stable` means ran to t_end, not unstable, settled "
        "(final KE ≤ 1e-3 of its peak) and ordered (ς final < ς initial); metrics.md.",
        "The ranking row compares range widths (max − min count).",
    ]
    return t


def _main_variant(variants: list[str]) -> str:
    for pref in ("", "default", "support", "eps_unit=support", "eps_unit: support"):
        if pref in variants:
            return pref
    for v in variants:
        if "support" in v:
            return v
    return variants[0]


def _sweep_scheme_versions(sw: SweepData, scheme: str) -> str:
    """The code versions of one scheme's runs in a sweep, joined."""
    rows = sw.rows[sw.rows["scheme"] == scheme]["_summary"]
    return ", ".join(sorted({str(s.get("code_version")) for s in rows if s}))


def _sweep_versions(sw: SweepData) -> list[str]:
    vs = sorted({str(s.get("code_version")) for s in sw.rows["_summary"] if s})
    return [f"code version {', '.join(vs)}"] if vs else []


def run_settings(g: Gathered, role: str) -> list[str]:
    """One line per run feeding a role: config, N, neighbours, t_end, gamma, code version, trace."""
    out = []
    for spec in g.plan.runs:
        if spec.role != role:
            continue
        e = g.entries[spec.id]
        if e.summary is None:
            if spec.fallback_for is None:
                out.append(f"{spec.id}: not run")
            continue
        s, c = e.summary, e.cfg
        extra = ""
        if c["case"] == "settling":
            extra = (
                f", box {c['box'][0]:g} × {c['box'][1]:g}, damping_time "
                f"{c['damping_time']:g}, shared_start {c['shared_start']}, seed {c['seed']}"
            )
        elif c["case"] == "riemann":
            extra = (
                f", left (ρ, u, p) = ({c['left']['rho']:g}, {c['left']['u']:g}, "
                f"{c['left']['p']:g}), right ({c['right']['rho']:g}, {c['right']['u']:g}, "
                f"{c['right']['p']:g}), window {_window(c)}"
            )
        tag = f" [stand-in: {spec.label}]" if spec.fallback_for else ""
        out.append(
            f"{scheme_label(spec.scheme)}{tag}: `{spec.command()}` — {s['status']}; "
            f"N = {s.get('n_particles')}, N_ngb target {_fmt_num(s.get('neighbours_target'))} "
            f"(measured mean {_fmt_num(s.get('neighbours_mean'), '.3g')}), t_end "
            f"{_fmt_num(s.get('t_end'), 'g')}, γ = {c['gamma']:g}, kernel {c['kernel']}{extra}; "
            f"code {s.get('code_version')}; summary `{summary_relpath(s)}`"
        )
    return out


def _window(c: dict) -> str:
    lo, hi = c["domain"]
    f = c["analysis"]["window_fraction"]
    return f"[{lo + f * (hi - lo):g}, {hi - f * (hi - lo):g}]"


# ---------------------------------------------------------------------------
# Extra tables
# ---------------------------------------------------------------------------


@dataclass
class Extra:
    name: str  # extra_<name>
    title: str
    df: pd.DataFrame
    notes: list[str] = field(default_factory=list)

    def markdown(self, level: str = "#") -> str:
        header = list(self.df.columns)
        align = ["r" if pd.api.types.is_numeric_dtype(self.df[c]) else "l" for c in header]
        body = [[_extra_fmt(v) for v in row] for row in self.df.itertuples(index=False)]
        parts = [f"{level} {self.title}\n", markdown_table(header, body, align or None)]
        if self.notes:
            parts.append("")
            parts += [f"* {n}" for n in self.notes]
        return "\n".join(parts) + "\n"


def _extra_fmt(v: Any) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if f != 0 and (abs(f) < 1e-3 or abs(f) >= 1e5):
            return f"{f:.3e}"
        return f"{f:.4g}"
    return str(v)


def _suite_sources(g: Gathered, parity: bool = False) -> list[tuple[RunSpec, Entry]]:
    """Runs with a result: the paper's suite, or (parity=True) the PySPH set-ups.

    The conductivity study's runs are neither (extra_dissipation reads them)."""
    return [
        (spec, g.entries[spec.id]) for spec in g.plan.runs
        if g.entries[spec.id].summary is not None and spec.role.startswith(PARITY) == parity
        and not spec.role.startswith(STUDY)
    ]


def extra_parity(g: Gathered, paper: dict) -> Extra | None:
    """L1(rho) on PySPH's set-ups against PySPH 1.0b2, and at the paper's gamma."""
    ref = paper.get("pysph_parity")
    recs = []
    for parity in (True, False):
        for spec, e in _suite_sources(g, parity):
            s = e.summary
            if s.get("case") != "riemann":
                continue
            case, _, key = spec.role.removeprefix(PARITY).partition("_")
            l1 = (s.get("metrics") or {}).get("l1_rho")
            pysph = target = verdict = None
            same, own = {}, {}
            if parity and ref:
                # PySPH 1.0b2 itself run with this row's setting, at up to four time steps.
                measured = ref.get("measured", {}).get(case, {}).get(spec.scheme, {})
                same = measured.get(key or "default", {})
                if not spec.label:  # PySPH's own scheme at a refined step
                    own = measured.get("own", {})
            if parity and ref and not spec.label:
                pysph = ref["l1_rho"].get(case, {}).get(spec.scheme)
                target = ref["target"].get(case, {}).get(spec.scheme)
                if target is not None:
                    verdict = ("no result" if l1 is None
                               else "met" if l1 <= target else "missed")
            recs.append({
                "case": case,
                "γ": float(config_mod.load(spec.path(), list(spec.overrides))["gamma"]),
                "scheme": scheme_label(spec.scheme),
                "setting": spec.label or "default",
                "status": s["status"],
                "L1 ρ": l1,
                "PySPH 1.0b2": pysph,
                "PySPH 1.0b2, its dt/40": own.get("dt_fortieth"),
                "target (≤)": target,
                "verdict": verdict,
                "PySPH, same setting, its dt": same.get("dt_default"),
                "PySPH, same setting, dt/4": same.get("dt_quarter"),
                "PySPH, same setting, dt/10": same.get("dt_tenth"),
                "PySPH, same setting, dt/40": same.get("dt_fortieth"),
                "summary": summary_relpath(s),
            })
    if not recs:
        return None
    return Extra(
        "parity",
        "Extra: accuracy against PySPH 1.0b2 on its own set-ups (and at the paper's γ)",
        pd.DataFrame.from_records(recs),
        [f"{ref['cite']}: Sod 640 + 80 equal-mass particles at t = 0.15, blast wave 400 "
         "particles at t = 0.0075, L1(ρ) over [−0.4, 0.4]; PySPH's GSPH figure is without its "
         "hybrid blend and with ADKE conduction, which the suite's default GSPH lacks."
         if ref else "No PySPH reference values in paper_values.yaml.",
         "Rows at γ = 1.46 are the paper-suite runs of Tables 3-6 (no PySPH figure exists).",
         "The switch rows are MPM with mpm.switch = morris_monaghan or cullen_dehnen (α "
         "between 0.1 and 1); the default keeps α = 1 (schemes.md).",
         *(ref.get("measured", {}).get("notes", []) if ref else [])],
    )


def _study_value(v):
    return f"{v:g}" if isinstance(v, float) else str(v)


def _study_of(spec: RunSpec) -> tuple[Study, str, object]:
    """The study a study run belongs to, its key and its value (typed as the study's)."""
    key, _, raw = spec.overrides[0].partition("=")
    st = next(st for st in STUDIES if st.keys.get(spec.scheme) == key)
    return st, key, type(st.values[0])(raw)


def _study_verdict(grp: pd.DataFrame, scheme: str, key: str) -> str:
    """Whether the default keeps schemes.md's value or leaves it, against STUDY_DEPART."""
    st = next(st for st in STUDIES if key in st.keys.values())
    design = _study_value(st.design)
    default = grp.loc[grp["default"] == "yes", "value"]
    default = default.iloc[0] if len(default) else None

    def gain(v: str) -> dict[str, float] | None:
        """Per case, the fractional L1(rho) drop from the design value to v (None: unusable)."""
        out = {}
        for case, c in grp.groupby("case", sort=False):
            a, b = c[c["value"] == design], c[c["value"] == v]
            if a.empty or b.empty or (b["status"] != "stable").any():
                return None
            out[case] = 1.0 - float(b["L1 ρ"].iloc[0]) / float(a["L1 ρ"].iloc[0])
        return out

    def said(d: dict[str, float]) -> str:
        return " and ".join(f"{-x:+.1%} on {case}" for case, x in d.items())

    gains = {v: gain(v) for v in grp["value"].unique() if v != design}
    clears = {v: d for v, d in gains.items() if d and min(d.values()) > STUDY_DEPART}
    head = f"{scheme}, {key}: the default {default}"
    if default != design:
        d = gains.get(default)
        why = (f"changes L1 ρ by {said(d)} against schemes.md's {design}" if d else
               "has no stable comparison on both tubes")
        ok = default in clears
        return (f"{head} leaves schemes.md's {design}: it {why}"
                + ("" if ok else f", short of the {STUDY_DEPART:.0%} bar on both tubes") + ".")
    if clears:
        v, d = max(clears.items(), key=lambda kv: min(kv[1].values()))
        return (f"{head} is schemes.md's, but {v} changes L1 ρ by {said(d)}, past the "
                f"{STUDY_DEPART:.0%} bar on both tubes: the default should move.")
    best = {v: d for v, d in gains.items() if d}
    tail = ""
    if best:
        v, d = max(best.items(), key=lambda kv: min(kv[1].values()))
        tail = f" (the best, {v}: {said(d)})"
    return (f"{head} keeps schemes.md's value: no other value stable on both tubes lowers "
            f"L1 ρ by more than {STUDY_DEPART:.0%} on both{tail}.")


def extra_dissipation(g: Gathered) -> Extra | None:
    """The dissipation studies: each parameter of STUDIES at each of its values
    on both shock tubes, per scheme.

    The notes count, per case, scheme and parameter, at which value each metric
    is lowest: the evidence for the defaults (mpm.alpha_u, psph.alpha_u,
    mpm.dissipation_kernel), read from the runs rather than typed in."""
    recs = []
    for spec in g.plan.runs:
        e = g.entries[spec.id]
        if not spec.role.startswith(STUDY) or e.summary is None:
            continue
        s = e.summary
        st, key, value = _study_of(spec)
        default = config_mod.get(config_mod.load(spec.path()), key)
        m = s.get("metrics") or {}
        recs.append({
            "case": spec.role.removeprefix(STUDY).partition("_")[0],
            "scheme": scheme_label(spec.scheme),
            "parameter": key,
            "value": _study_value(value),
            "default": "yes" if value == default else "",
            "status": s["status"],
            "r² ρ": m.get("r2_rho"),
            **{label: m.get(k) for k, label in STUDY_METRICS.items()},
            "summary": summary_relpath(s),
        })
    if not recs:
        return None
    df = pd.DataFrame.from_records(recs)
    notes = [
        "Each parameter at each value on the paper-suite configs (γ = 1.46), everything else "
        "at its default: " + "; ".join(
            f"{', '.join(st.keys.values())} at {', '.join(map(_study_value, st.values))}"
            for st in STUDIES)
        + ". Every metric here is an error (lower is better). mpm.dissipation_kernel: the "
        "kernel gradient of the viscosity and conductivity terms, mean = ½(F_i(H_i)/Ω_i + "
        "F_j(H_j)/Ω_j) (schemes.md, Phantom), hbar = F(r, (H_i + H_j)/2) without Ω (PySPH).",
    ]
    for (case, scheme, key), grp in df.groupby(["case", "scheme", "parameter"], sort=False):
        best: dict[str, list[str]] = {}
        same = []
        for label in STUDY_METRICS.values():
            col = grp[label].astype(float)
            if not col.notna().any():
                continue
            lo, hi = col.min(), col.max()
            if hi - lo <= STUDY_TIE * max(abs(hi), abs(lo)):
                same.append(label)  # no dependence on the parameter worth the name
            else:
                best.setdefault(grp.loc[col.idxmin(), "value"], []).append(label)
        n = sum(len(v) for v in best.values())
        parts = [f"{v} on {len(ls)} ({', '.join(ls)})" for v, ls in
                 sorted(best.items(), key=lambda kv: -len(kv[1]))]
        if same:
            parts.append(f"within {STUDY_TIE:.1%} at every value: {', '.join(same)}")
        weak = grp[grp["status"] != "stable"]
        tail = ("" if weak.empty else "; not stable at " + ", ".join(
            f"{r['value']} ({r['status']}, r² ρ = {_extra_fmt(r['r² ρ'])})"
            for _, r in weak.iterrows()))
        spread = ""
        if "L1 ρ" in grp and grp["L1 ρ"].notna().sum() > 1:
            l1 = grp["L1 ρ"].astype(float)
            spread = f" L1 ρ spans {l1.min():.4g}-{l1.max():.4g} ({l1.max() / l1.min() - 1:.1%})."
        notes.append(f"{case}, {scheme}, {key}: of the {n} metrics that it moves, the lowest at "
                     + "; ".join(parts) + tail + "." + spread)
    notes += [_study_verdict(grp, scheme, key) for (scheme, key), grp in
              df.groupby(["scheme", "parameter"], sort=False)]
    return Extra(
        "dissipation",
        "Extra: the dissipation studies behind the defaults (α_u, MPM's kernel average)",
        df,
        notes,
    )


def extra_l1(g: Gathered) -> Extra:
    recs = []
    for spec, e in _suite_sources(g):
        s = e.summary
        if s.get("case") != "riemann":
            continue
        m = s.get("metrics") or {}
        recs.append(
            {
                "case": s["config"],
                "scheme": scheme_label(spec.scheme),
                "status": s["status"],
                "N": s.get("n_particles"),
                "L1 ρ": m.get("l1_rho"),
                "L1 u": m.get("l1_u"),
                "L1 p": m.get("l1_p"),
                "L1 e": m.get("l1_e"),
                "entropy L1 (P/ρ^γ)": m.get("entropy_error"),
                "precursor": m.get("precursor"),
                "summary": summary_relpath(s),
            }
        )
    return Extra(
        "l1",
        "Extra: L1 errors, entropy error and precursor per case and scheme",
        pd.DataFrame.from_records(recs),
        [
            "L1(f) = mean |f_i − f_exact(x_i)| over the particles in the evaluation window; "
            "entropy: L1 of P/ρ^γ on the plateaus and the fan; precursor: distance from the "
            "exact shock to the farthest unshocked particle with |u − u_exact| > 1 % of the "
            "post-shock velocity (whole domain minus a strip H_max at each wall)."
        ],
    )


def extra_features(g: Gathered) -> Extra:
    recs = []
    for spec, e in _suite_sources(g):
        s = e.summary
        if s.get("case") != "riemann":
            continue
        widths = (s.get("metrics") or {}).get("widths") or {}
        for fld in ("rho", "u"):
            for w in widths.get(fld) or []:
                recs.append(
                    {
                        "case": s["config"],
                        "scheme": scheme_label(spec.scheme),
                        "field": fld,
                        "wave": w.get("wave"),
                        "x": w.get("x"),
                        "W": w.get("width"),
                        "σ": w.get("sigma"),
                        "δ": w.get("delta"),
                        "δ (spacings)": w.get("delta_spacings"),
                        "method": w.get("method"),
                        "blip amplitude": w.get("blip_amplitude"),
                        "particles": w.get("n_points"),
                    }
                )
    return Extra(
        "features",
        "Extra: fitted feature widths and position errors",
        pd.DataFrame.from_records(recs),
        [
            "W = 2.563 σ; δ is the fitted shift of the feature (its position error), also "
            "in dense-side particle spacings; method `blip` marks a flat exact field "
            "(velocity at the contact): W is then the FWHM of the blip."
        ],
    )


def extra_cost(g: Gathered) -> Extra:
    recs = []
    for spec, e in _suite_sources(g):
        s = e.summary
        recs.append(
            {
                "config": s["config"],
                "scheme": scheme_label(spec.scheme),
                "setting": spec.label or "",
                "status": s["status"],
                "N": s.get("n_particles"),
                "N_ngb": s.get("neighbours_target"),
                "N_ngb measured": s.get("neighbours_mean"),
                "steps": s.get("steps"),
                "wall_s": s.get("wall_s"),
                "compile_s": s.get("compile_s"),
                "particle updates/s": s.get("particle_updates_per_s"),
                "summary": summary_relpath(s),
            }
        )
    for role, sw in g.sweeps.items():
        ss = [x for x in sw.rows["_summary"] if x]
        recs.append(
            {
                "config": f"sweep {sw.name}",
                "scheme": "all",
                "setting": role,
                "status": ", ".join(
                    f"{k} {v}"
                    for k, v in pd.Series([x["status"] for x in ss]).value_counts().items()
                ),
                "N": None,
                "N_ngb": None,
                "N_ngb measured": None,
                "steps": sum(int(x.get("steps") or 0) for x in ss),
                "wall_s": sum(float(x.get("wall_s") or 0.0) for x in ss),
                "compile_s": sum(float(x.get("compile_s") or 0.0) for x in ss),
                "particle updates/s": None,
                "summary": str(sw.index.relative_to(g.root)),
            }
        )
    return Extra(
        "cost",
        "Extra: cost per run",
        pd.DataFrame.from_records(recs),
        [
            "wall_s is the solver loop (compile excluded); compile_s the numba compile "
            "time; particle updates/s = N × steps / wall_s. Sweep rows give totals."
        ],
    )


def extra_settling(g: Gathered) -> Extra:
    recs = []
    for spec, e in _suite_sources(g):
        s = e.summary
        if s.get("case") != "settling":
            continue
        op = s.get("order_parameter") or {}
        st = s.get("settling") or {}
        ratio = (
            st.get("ke_final") / st["ke_peak"]
            if st.get("ke_peak") and st.get("ke_final") is not None
            else None
        )
        start = "shared start" if e.cfg.get("shared_start") else "raw start"
        recs.append(
            {
                "scheme": scheme_label(spec.scheme),
                "setting": start + (f", {spec.label}" if spec.label else ""),
                "status": s["status"],
                "N_ngb": s.get("neighbours_target"),
                "ς raw (%)": op.get("raw"),
                "ς initial (%)": op.get("initial"),
                "ς final (%)": op.get("final"),
                "floor (%)": op.get("floor"),
                "floor row-aligned (%)": op.get("floor_row_aligned"),
                "KE final/peak": ratio,
                "reason": s.get("status_reason"),
                "summary": summary_relpath(s),
            }
        )
    return Extra(
        "settling",
        "Extra: every settling run, with its start and floor",
        pd.DataFrame.from_records(recs),
        [
            "ς raw: the seeded random positions; ς initial: the start the scheme ran from "
            "(after P-SPH's hard-core pre-pass with shared_start); floor: the most regular "
            "lattice of N sites that fits the periodic box."
        ],
    )


def extra_sweep(sw: SweepData) -> Extra:
    cols = [c for c in sw.swept if c in sw.rows.columns]
    recs = []
    for _, r in sw.rows.iterrows():
        s = r["_summary"] or {}
        op = s.get("order_parameter") or {}
        m = s.get("metrics") or {}
        rec = {c: r[c] for c in cols}
        rec.update(
            {
                "config": r.get("config"),
                "scheme": r.get("scheme"),
                "status": r.get("status"),
                "reason": s.get("status_reason"),
                "wall_s": s.get("wall_s"),
            }
        )
        if op:
            rec["ς final (%)"] = op.get("final")
        if m:
            rec["L1 ρ"] = m.get("l1_rho")
            rec["r² ρ"] = m.get("r2_rho")
        rec["summary"] = summary_relpath(s) if s else ""
        recs.append(rec)
    return Extra(
        f"sweep_{sw.name}",
        f"Extra: sweep `{sw.name}` ({len(recs)} runs)",
        pd.DataFrame.from_records(recs),
        [f"From `{sw.index.name}` of `{sw.spec.command()}`."],
    )


def sweep_frame(sw: SweepData) -> pd.DataFrame:
    """The sweep rows with the numbers the trade-off and convergence tables need."""
    recs = []
    for _, r in sw.rows.iterrows():
        s = r["_summary"] or {}
        m = s.get("metrics") or {}
        rec = {c: r[c] for c in sw.swept}
        rec.update(
            {
                "config": s.get("config", r.get("config")),
                "scheme": s.get("scheme", r.get("scheme")),
                "status": s.get("status", r.get("status")),
                "N": s.get("n_particles"),
                "wall_s": s.get("wall_s"),
                "steps": s.get("steps"),
                "l1_rho": m.get("l1_rho"),
                "l1_u": m.get("l1_u"),
                "l1_p": m.get("l1_p"),
                "l1_e": m.get("l1_e"),
                "r2_rho": m.get("r2_rho"),
                "r2_u": m.get("r2_u"),
                "compile_s": s.get("compile_s"),
                "summary": summary_relpath(s) if s else "",
            }
        )
        recs.append(rec)
    return pd.DataFrame.from_records(recs)


def pareto_mask(cost: np.ndarray, err: np.ndarray) -> np.ndarray:
    """Points no other point beats in both cost and error (the Pareto front)."""
    cost = np.asarray(cost, float)
    err = np.asarray(err, float)
    ok = np.isfinite(cost) & np.isfinite(err)
    mask = np.zeros(cost.shape, bool)
    for i in np.flatnonzero(ok):
        dominated = ok & (cost <= cost[i]) & (err <= err[i]) & ((cost < cost[i]) | (err < err[i]))
        mask[i] = not dominated.any()
    return mask


def extra_tradeoff(sw: SweepData) -> tuple[Extra, Extra, pd.DataFrame]:
    df = sweep_frame(sw)
    ran = df[df["status"].isin(["stable", "inaccurate"])].copy()
    ran["pareto"] = False
    for _cfg, sub in ran.groupby("config"):
        ran.loc[sub.index, "pareto"] = pareto_mask(
            sub["wall_s"].to_numpy(float), sub["l1_rho"].to_numpy(float)
        )
    cols = [c for c in sw.swept if c not in ("config", "scheme")]
    trade = ran[
        cols
        + [
            "config",
            "scheme",
            "status",
            "N",
            "steps",
            "wall_s",
            "l1_rho",
            "l1_u",
            "r2_rho",
            "r2_u",
            "compile_s",
            "pareto",
            "summary",
        ]
    ]
    # Convergence: slope of log L1 against log N within each group of the other swept values.
    n_like = [c for c in cols if _is_resolution(c)]
    keys = ["config", "scheme"] + [c for c in cols if c not in n_like]
    recs = []
    for k, sub in ran.groupby(keys, dropna=False):
        sub = sub[np.isfinite(sub["N"].astype(float))]
        if sub["N"].nunique() < 2:
            continue
        rec = dict(zip(keys, k if isinstance(k, tuple) else (k,), strict=True))
        rec["N range"] = f"{int(sub['N'].min())}–{int(sub['N'].max())}"
        rec["points"] = len(sub)
        for f in ("l1_rho", "l1_u", "l1_p", "l1_e"):
            y = sub[f].astype(float).to_numpy()
            x = sub["N"].astype(float).to_numpy()
            ok = np.isfinite(y) & (y > 0)
            rec[f"slope {f}"] = (
                float(np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)[0])
                if np.unique(x[ok]).size >= 2
                else None
            )
        recs.append(rec)
    conv = Extra(
        "convergence",
        "Extra: convergence slopes d log L1 / d log N",
        pd.DataFrame.from_records(recs),
        [
            "Least-squares slope of log L1 against log N over the runs that finished "
            "(stable or inaccurate) within each group of the other swept values; "
            "first order gives −1."
        ],
    )
    tr = Extra(
        "tradeoff",
        "Extra: speed–accuracy trade-off (L1 ρ against loop wall time)",
        trade.reset_index(drop=True),
        ["pareto: no other run of the same case is both faster and more accurate."],
    )
    return tr, conv, ran


#: L1(rho) levels of the time-to-accuracy table, per case (Sod's errors are
#: ~10x smaller than the blast wave's at the same N).
L1_LEVELS = {"sod": (1e-2, 5e-3, 2e-3, 1e-3), "blast": (1e-1, 5e-2, 3e-2, 2e-2)}


def extra_time_to_accuracy(ran: pd.DataFrame) -> Extra:
    """Loop wall time each scheme needs to reach given L1(rho) levels.

    Per case and scheme, over every neighbour count of the trade-off sweep,
    the cheapest run at or below each level; an interpolated time (log-log
    between the two runs of one neighbour count that bracket the level) is
    given beside it. "not reached" means no run got there.
    """
    recs = []
    for (cfg, scheme), sub in ran.groupby(["config", "scheme"]):
        for lev in L1_LEVELS.get(str(cfg), (1e-2, 5e-3, 2e-3)):
            ok = sub[sub["l1_rho"].astype(float) <= lev]
            interp = None
            for _k, grp in sub.groupby([c for c in sub.columns if c == "neighbours"] or
                                       ["config"]):
                g = grp.sort_values("N")
                e = g["l1_rho"].astype(float).to_numpy()
                w = g["wall_s"].astype(float).to_numpy()
                for a in range(len(g) - 1):
                    if e[a] > lev >= e[a + 1] and e[a + 1] > 0 and w[a] > 0:
                        f = np.log(lev / e[a]) / np.log(e[a + 1] / e[a])
                        t = float(np.exp(np.log(w[a]) + f * np.log(w[a + 1] / w[a])))
                        interp = t if interp is None else min(interp, t)
            if len(ok):
                best = ok.loc[ok["wall_s"].astype(float).idxmin()]
                fastest = float(best["wall_s"])
                how = f"N {int(best['N'])}" + (
                    f", N_ngb {best['neighbours']:g}" if "neighbours" in best else "")
            else:
                fastest, how = None, "not reached"
            recs.append({"config": cfg, "scheme": scheme, "L1 ρ level": lev,
                         "fastest run (s)": fastest, "that run": how,
                         "interpolated (s)": interp})
    return Extra(
        "time_to_accuracy",
        "Extra: loop wall time to reach an L1(ρ) level (trade-off sweep)",
        pd.DataFrame.from_records(recs),
        ["Fastest run of any neighbour count with L1(ρ) at or below the level, and the "
         "time interpolated log-log between the two resolutions of one neighbour count "
         "that bracket it (the smaller over neighbour counts). Compile time excluded."],
    )


def extra_throughput(root: Path) -> Extra | None:
    """The newest ``make bench`` JSON (results/bench/<date>.json), as a table."""
    files = sorted((root / "bench").glob("*.json"))
    if not files:
        return None
    doc = json.loads(files[-1].read_text())
    recs = []
    for r in doc.get("rows", []):
        if "error" in r:
            continue
        recs.append({
            "case": r["case"], "scheme": r["scheme"], "N": r["n_particles"],
            "threads": r["threads"], "cache": r["cache"], "steps": r["steps"],
            "updates/s": r["particle_updates_per_s"],
            "pairs/s": r["pair_interactions_per_s"], "compile_s": r["compile_s"],
            **{f"{k} (s)": v for k, v in r.get("phase_s", {}).items()},
            "I/O per snapshot (s)": r.get("io_s_per_snapshot"),
        })
    return Extra(
        "throughput",
        f"Extra: throughput (`make bench`, {files[-1].name}, code {doc.get('code_version')})",
        pd.DataFrame.from_records(recs),
        ["Particle updates/s = N x steps / solver-loop seconds, compile excluded; pairs/s the "
         "same for listed pairs; each row a fresh process. 'cold' = an empty numba cache; "
         "the phases are neighbour search, density-H solve, force, integration."],
    )


def extra_scene_cost(root: Path) -> Extra | None:
    path = root / "tables" / "scene_cost.csv"
    if not path.exists():
        return None
    return Extra(
        "scene_cost_report",
        "Extra: model only what a scene requires (`make bench`)",
        pd.read_csv(path),
        ["Cost of one call of the scene's specialised path against a path that evaluates "
         "terms the scene does not need, on the scene's own state; `identical`: the "
         "results agree bit for bit where the extra terms are zero."],
    )


def tradeoff_csv(trade: pd.DataFrame) -> pd.DataFrame:
    """results/tables/tradeoff.csv: case, scheme, n_particles, neighbours, steps,
    wall_s, compile_s, l1_rho, l1_u, r2_rho, r2_u, pareto, summary."""
    df = pd.DataFrame({
        "case": trade["config"], "scheme": trade["scheme"], "n_particles": trade["N"],
        "neighbours": trade["neighbours"] if "neighbours" in trade else None,
        "steps": trade["steps"], "wall_s": trade["wall_s"], "compile_s": trade["compile_s"],
        "l1_rho": trade["l1_rho"], "l1_u": trade["l1_u"], "r2_rho": trade["r2_rho"],
        "r2_u": trade["r2_u"], "pareto": trade["pareto"], "summary": trade["summary"]})
    return df.sort_values(["case", "scheme", "neighbours", "n_particles"]).reset_index(drop=True)


def stability_tables(sw: SweepData) -> dict[str, pd.DataFrame]:
    """results/tables/stability_<sweep>[_<part>].csv: every run's status and reason."""
    rows = sw.rows.drop(columns=["_summary"])
    keep = [c for c in ("part", "config", "scheme", "variant", *sw.swept, "status",
                        "status_reason", "status_time", "steps", "wall_s", "run_dir")
            if c in rows.columns]
    keep = list(dict.fromkeys(keep))
    out = {}
    groups = rows.groupby("part") if "part" in rows.columns else [(None, rows)]
    for part, sub in groups:
        name = f"stability_{sw.name}" + (f"_{part}" if part else "")
        cols = [c for c in keep if sub[c].notna().any()]
        out[name] = sub[cols].reset_index(drop=True)
    return out


def _is_resolution(c: str) -> bool:
    c = c.lower()
    return c in ("n", "particles.n", "particles", "resolution", "n_particles") or c.endswith(".n")


# ---------------------------------------------------------------------------
# Gathering the numbers the figures need
# ---------------------------------------------------------------------------


def _snap(src: Source, which: int) -> dict | None:
    names = src.summary.get("snapshots") or []
    if not names:
        return None
    p = src.run_dir / names[which]
    if not p.exists():
        return None
    return io.read_snapshot(p)


def _panel_title(p: Pick) -> tuple[str, str]:
    lab = scheme_label(p.scheme)
    if p.used is None:
        return lab, ""
    if p.substituted:
        return f"{lab} [{p.used.label}]", (
            f"stands in for N_ngb "
            f"{_fmt_num(p.primary.cfg['neighbours'][p.scheme])}: "
            f"{p.primary.status}"
        )
    return lab, ""


def settling_panels(g: Gathered, role: str = "settling") -> list[dict]:
    out = []
    for s in schemes_in(g, role):
        p = pick(g, role, s)
        title, sub = _panel_title(p)
        c = p.primary.cfg
        d: dict[str, Any] = {
            "scheme": s,
            "title": title,
            "subtitle": sub,
            "box": tuple(float(b) for b in c["box"]),
            "status": p.primary.status,
            "reason": (p.primary.summary or {}).get("status_reason", ""),
        }
        if p.used is not None:
            first, last = _snap(p.used, 0), _snap(p.used, -1)
            op = p.used.summary.get("order_parameter") or {}
            st = p.used.summary.get("settling") or {}
            d.update(
                {
                    "x0": None if first is None else first["x"],
                    "x1": None if last is None else last["x"],
                    "sig0": op.get("initial"),
                    "sig1": op.get("final"),
                    "used_status": p.used.status,
                    "n_ngb": p.used.summary.get("neighbours_target"),
                    "gr": st.get("gr"),
                    "n": p.used.summary.get("n_particles"),
                }
            )
        out.append(d)
    return out


def shock_panels(g: Gathered, role: str) -> tuple[list[dict], dict]:
    from psph_bench.cases import shock_tube as riemann_case

    schemes = schemes_in(g, role)
    cfg = g.entries[f"{role}/{schemes[0]}"].cfg
    sol = riemann_case.exact(cfg)
    info = {
        "sol": sol,
        "t": float(cfg["t_end"]),
        "x0": float(cfg["x0"]),
        "domain": tuple(cfg["domain"]),
        "window": riemann_case.window(cfg),
        "gamma": cfg["gamma"],
        "name": cfg["_name"],
    }
    panels = []
    for s in schemes:
        p = pick(g, role, s)
        title, sub = _panel_title(p)
        d: dict[str, Any] = {
            "scheme": s,
            "title": title,
            "subtitle": sub,
            "status": p.primary.status,
            "reason": (p.primary.summary or {}).get("status_reason", ""),
        }
        if p.used is not None:
            last = _snap(p.used, -1)
            if last is not None:
                d.update(
                    {
                        "x": last["x"][:, 0],
                        "rho": last["rho"],
                        "u": last["v"][:, 0],
                        "time": last["time"],
                    }
                )
            d["metrics"] = p.used.summary.get("metrics") or {}
            d["used_status"] = p.used.status
        panels.append(d)
    return panels, info


# ---------------------------------------------------------------------------
# REPORT.md text
# ---------------------------------------------------------------------------

METRIC_NOTES = [
    (
        "r²",
        "1 − Σ(f_i − f_exact(x_i))² / Σ(f_exact(x_i) − mean f_exact)² over the particles in "
        "the evaluation window (domain minus 10 % on each side).",
    ),
    (
        "W_rt, W_cd, W_sw",
        "feature widths (rarefaction tail, contact, shock): inside each wave's "
        "interval (midpoints to the neighbouring waves), the exact profile convolved with a "
        "Gaussian of standard deviation σ and shifted by δ is fitted to the particles by least "
        "squares; W = 2.563 σ (the 10–90 % width). Where the exact field is flat across the feature "
        "(velocity at the contact) W is the FWHM of the error blip.",
    ),
    (
        "L1",
        "mean |f_i − f_exact(x_i)| over the window, for ρ, u, p and e; convergence is the "
        "slope of log L1 against log N.",
    ),
    ("entropy error", "L1 of P/ρ^γ against the exact value on the plateaus and the fan."),
    (
        "precursor",
        "distance from the exact shock to the farthest unshocked particle with "
        "|u − u_exact| > 1 % of the post-shock velocity, over the whole domain minus a strip H_max "
        "at each wall.",
    ),
    (
        "ς (order parameter)",
        "the paper's eq. 17 made well defined: ς = 100/(s d_l) Σ_k |d_l − "
        "d_k| over the s distinct nearest-neighbour pairs (6 per particle, periodic images), in "
        "percent of d_l = sqrt(2A/(√3 N)), the hexagonal spacing at the same density.",
    ),
    (
        "lattice floor",
        "the lowest ς any lattice of N sites commensurate with the periodic box "
        "reaches (the paper's 980 particles in a 5:3 box cannot form a perfect hexagonal lattice).",
    ),
    ("g(r)", "radial distribution function of the settled state (1 for an ideal gas)."),
    (
        "N_ngb",
        "target neighbour count n V_d H^d (V_d = 2, π, 4π/3); the measured mean discrete "
        "count of others within H is reported beside it.",
    ),
    (
        "status",
        "stable (ran to t_end, not unstable, passed the case's quality gate: r²(ρ) ≥ 0.9 "
        "for shock tubes; settled and ordered for settling), inaccurate (ran, failed the gate), "
        "unstable (non-finite or negative state, hard-core breach, energy error, KE blow-up, H at "
        "its bound, dt collapse), infeasible (cannot be set up), timeout.",
    ),
    (
        "stable range (Table 1)",
        "the contiguous range of stable counts around the count with the "
        "lowest final ς, edges refined by bisection in the sweep.",
    ),
]

MISSION_DEPARTURES = [
    (
        "eq. 9",
        "p = (γ−1)ρ is called Tait's equation",
        "ideal gas p = (γ−1)ρu with an energy equation (the shock tubes need it)",
    ),
    ("eq. 12", "mixes dimensions (1/R² beside 1/R)", "dimensionless form in q = r/H (schemes.md)"),
    (
        "eq. 13",
        "sign as printed makes the short-range force attractive",
        "repulsive core, as Figure 1 and requirement 4 say",
    ),
    (
        "eq. 13 vs eq. 12",
        "eq. 13 is not −∇ of eq. 12 (extra (h−R) factor)",
        "the force is eq. 13's; its true potential Φ(q) = ∫_q^1 f is plotted beside φ (Figure 1)",
    ),
    (
        "Sod orientation",
        "dense gas on the right, x_cd = 1.004 outside [−0.5, 0.5]",
        "standard orientation (dense gas left); the exact solution decides positions",
    ),
    (
        "blast wave time",
        "t = 7.5e-4 with dt = 8e-5 (9.4 steps); x_cd = 0.1081 disagrees with the states",
        "t = 7.5e-3 (Puri & Ramachandran 2014); 0.012 and the literal 7.5e-4 are variant configs",
    ),
    (
        "blast wave states",
        "(ρ, p, u) with u called thermal energy, which cannot be 0",
        "u read as the velocity",
    ),
    (
        "settling setup",
        "980 particles, m = 0.00213, h = 0.023, [50 × 30] are mutually inconsistent",
        "N = 980, 5:3 box, ρ0 = 1, H from the target neighbour count",
    ),
    (
        "Table 1 counts",
        "15–375 neighbours, high for 2D",
        "the suite measures the counts it reaches and explains its limits",
    ),
    (
        "settling dynamics",
        "how the particles settle is not stated",
        "velocity damping (damping_time), the suite's choice",
    ),
    ("eq. 10", "signal velocity without ½, β = 1", "Price's code: ½ and β = 2"),
    ("eq. 11", "V_ij called velocities", "specific-volume integrals (Inutsuka 2002)"),
    ("eq. 16", "corrections beyond 5 % skipped", "applied and counted"),
    (
        "eqs. 14-16, how corrections combine",
        "each close pair corrected (the paper moves only j)",
        "both particles move, shares by mass; the Jacobi sum is averaged per pair by the "
        "larger close-pair count of its particles (as position-based dynamics does) and "
        "scaled by one factor lambda <= 1 so no pair lands inside the hard core "
        "(psph.control_relax: averaged). The plain sum (control_relax: plain) breached the "
        "core in the first step (q = 0.23 at 15 neighbours)",
    ),
    (
        "hard-core pre-pass",
        "no pre-pass (a random start has hundreds of pairs inside the core)",
        "pairs below q = 0.9 eps + 0.02 pushed apart, half-steps (full steps did not "
        "converge at 18 neighbours); a pre-pass that does not converge is infeasible",
    ),
    (
        "settling end",
        "not stated",
        "a run stops once its kinetic energy is 1e-3 of its peak (t_end = 4 is the cap); "
        "unstable only beyond 10 M c0^2 (a start near P-SPH's hard core peaks near 4)",
    ),
    (
        "eq. 17",
        "s = (m−1)(n−1)",
        "s = the count of distinct nearest-neighbour pairs; ς in % of d_l",
    ),
    (
        "Tables 3/4",
        "identical r² for MPM (0.9651) and P-SPH (0.9891) in density and velocity",
        "reported as measured; possibly a copying error in the paper",
    ),
]


def departures(g: Gathered, tables: dict[str, Table]) -> list[tuple[str, str, str]]:
    """The mission's list plus what this suite's runs found."""
    out = list(MISSION_DEPARTURES)
    out.append(
        ("ς units", "Table 2 gives ς without a unit", "ς in percent of the hexagonal spacing d_l")
    )
    out.append(
        (
            "W_cd of velocity",
            "the paper does not say how a width is measured",
            "fitted Gaussian widths (metrics.md); velocity W_cd is the FWHM of the blip",
        )
    )
    floors = []
    for _spec, e in _suite_sources(g):
        s = e.summary
        op = s.get("order_parameter") or {}
        if op.get("floor") is not None:
            floors.append(
                (
                    op.get("floor"),
                    op.get("floor_lattice"),
                    op.get("floor_row_aligned"),
                    op.get("floor_row_aligned_lattice"),
                    s.get("n_particles"),
                )
            )
    if floors:
        f, fl, fr, frl, n = floors[0]
        out.append(
            (
                "lattice floor of ς",
                f"ς = 0 assumed reachable for a perfect lattice of {n} particles",
                f"no perfect lattice of {n} sites fits the periodic box: the floor is "
                f"{_fmt_num(fr, '.2f')} % for row-aligned hexagonal lattices ({frl}) and "
                f"{_fmt_num(f, '.2f')} % for the best tilted lattice ({fl}); printed beside Table 2",
            )
        )
    groups: dict[tuple[str, str, str], list[str]] = {}
    for spec, e in _suite_sources(g):
        s = e.summary
        if spec.fallback_for is None and s.get("status") in NO_RESULT:
            subs = [
                (x.spec.label, x.status, (x.summary or {}).get("status_reason", ""))
                for x in g.entries.values()
                if x.spec.fallback_for == spec.id and x.summary is not None
            ]
            alt = (
                "; ".join(
                    f"stand-in {lab}: {st}" + ("" if st not in NO_RESULT else f" ({why})")
                    for lab, st, why in subs
                )
                or "no stand-in in the plan"
            )
            where = spec.role.replace("_", ", ").replace("shared", "shared start")
            key = (
                f"{where} (N_ngb {_fmt_num(s.get('neighbours_target'))})"
                if spec.role.startswith("settling")
                else where,
                s["status"],
                f"{s.get('status_reason')}; {alt}",
            )
            groups.setdefault(key, []).append(scheme_label(spec.scheme))
    for (where, status, why), names in groups.items():
        paper = (
            "no shared start (the suite's controlled comparison)"
            if "shared" in where
            else "the paper runs it"
        )
        out.append((f"{where} / {', '.join(names)}", paper, f"{status} here: {why}"))
    t1 = tables.get("table1")
    if t1 is not None:
        for r in t1.rows:
            if r.key == "stable_range":
                for sch, c in r.cells.items():
                    if c.get("lo") is not None and (c.get("paper_text") != c.get("text")):
                        out.append(
                            (
                                f"Table 1 range, {scheme_label(sch)}",
                                f"{c['paper_text']}",
                                f"measured {c['text']}",
                            )
                        )
    return out


def findings(tables: dict[str, Table]) -> list[str]:
    """Plain statements where a measured value differs much from the paper's."""
    out = []
    for t in tables.values():
        out.append(f"**{t.title}.** {t.verdict}")
        for r in t.rows:
            if r.better is None and r.key not in ("stable_range",):
                continue
            for s in t.schemes:
                c = r.cells[s]
                v, pv = c.get("value"), c.get("paper")
                if v is None or pv is None or r.key == "stable_range":
                    continue
                v, pv = float(v), float(pv)
                if r.key == "r2":
                    a, b = 1 - v, 1 - pv
                    if b > 0 and a >= 0 and (a > 2 * b or a < b / 2):
                        out.append(
                            f"{t.name}, {r.label}, {scheme_label(s)}: measured {v:.4f} "
                            f"(1 − r² = {a:.2g}) against the paper's {pv:.4f} "
                            f"(1 − r² = {b:.2g})."
                        )
                elif pv > 0 and v > 0 and (v > 1.5 * pv or v < pv / 1.5):
                    ratio = v / pv
                    big, small = (
                        ("wider", "narrower") if r.key.startswith("w_") else ("larger", "smaller")
                    )
                    word = f"{ratio:.2g} × {big}" if ratio >= 1 else f"{1 / ratio:.2g} × {small}"
                    out.append(
                        f"{t.name}, {r.label}, {scheme_label(s)}: measured "
                        f"{_fmt_num(v, '.4g')} against the paper's "
                        f"{_fmt_num(pv, '.4g')} ({word})."
                    )
    return out


def report_markdown(
    g: Gathered,
    tables: dict[str, Table],
    extras: list[Extra],
    figures: dict[str, str],
    notes: list[str],
) -> str:
    versions = sorted(
        {str(e.summary.get("code_version")) for e in g.entries.values() if e.summary}
        | {str(s.get("code_version")) for sw in g.sweeps.values() for s in sw.rows["_summary"] if s}
    )
    L = [
        "# psph-bench report: MPM, GSPH and P-SPH against the paper",
        "",
        "Regenerated by `psph report` from the completed runs under `results/runs/` "
        f"({'with the full studies' if g.full else 'default suite'}). Every measured cell "
        "traces to a run summary copied to `results/summaries/<config>/<scheme>/<hash>.json` "
        "(named in each table's CSV), which records its code version. "
        f"Code version(s): {', '.join(versions) or 'none'}.",
        "",
        'Paper: Perea & Cordero, "A Stable Hybrid Potential–SPH Technique to Enforce the Fluid '
        'Incompressibility"; its values are in `configs/paper_values.yaml`, cited by table.',
        "",
    ]
    L += ["## Verdicts at a glance", ""]
    for t in tables.values():
        L.append(f"* **{t.title}** — {t.verdict}")
    L.append("")
    if notes:
        L += ["## Notes on this build", ""] + [f"* {n}" for n in notes] + [""]
    L += [
        "## Paper tables",
        "",
        "Each cell: the measured value beside the paper's. A run without a result shows its "
        "status; where a stand-in setting was run instead its value follows, labelled in "
        "brackets.",
        "",
    ]
    embedded: set[str] = set()
    for t in tables.values():
        L += [
            f"### {t.title}",
            "",
            f"{t.cite}: *{t.caption}*",
            "",
            table_markdown(t),
            f"**Verdict.** {t.verdict}",
            "",
        ]
        L += [f"* {v}" for v in t.verdicts] + [""]
        if t.notes:
            L += [f"* *Note:* {n}" for n in t.notes] + [""]
        if t.settings:
            L += ["Run settings:", ""] + [f"* {s}" for s in t.settings] + [""]
        if t.figure and t.figure in figures and t.figure not in embedded:
            embedded.add(t.figure)
            L += [f"![{t.figure}](figures/{t.figure})", "", f"*{figures[t.figure]}*", ""]
        elif t.figure and t.figure in figures:
            L += [f"Figure: `figures/{t.figure}` (above).", ""]
        L += [f"Files: `tables/{t.name}.md`, `tables/{t.name}.csv`, `tables/{t.name}.tex`.", ""]
    shown = {t.figure for t in tables.values() if t.figure}
    L += ["## Figures", ""]
    for name, caption in figures.items():
        if name in shown:
            L += [f"* `figures/{name}` (with its table above): {caption}"]
    L.append("")
    for name, caption in figures.items():
        if name not in shown:
            L += [f"### {name}", "", caption, "", f"![{name}](figures/{name})", ""]
    L += ["## Beyond the paper", ""]
    for x in extras:
        L.append(x.markdown("###"))
        L.append(f"File: `tables/extra_{x.name}.md`, `tables/extra_{x.name}.csv`.\n")
    L += ["## Findings: where the measurement disagrees with the paper", ""]
    L += [f"* {f}" for f in findings(tables)] + [""]
    L += [
        "## Departures from the paper",
        "",
        markdown_table(["item", "the paper", "this suite"], departures(g, tables), ["l", "l", "l"]),
        "",
    ]
    L += ["## Metric definitions (metrics.md)", ""]
    L += [f"* **{k}**: {v}" for k, v in METRIC_NOTES] + [""]
    at = L.index("## Verdicts at a glance")
    L[at:at] = _contents(L) + [""]
    return "\n".join(L)


def _anchor(heading: str, seen: dict[str, int]) -> str:
    """The anchor GitHub gives a heading: lower case, only word characters,
    spaces and hyphens kept, spaces to hyphens, repeats numbered."""
    slug = re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")
    n = seen.get(slug, 0)
    seen[slug] = n + 1
    return slug if n == 0 else f"{slug}-{n}"


def _contents(lines: list[str]) -> list[str]:
    """A linked contents list of the report's ## and ### headings."""
    out = ["## Contents", ""]
    seen: dict[str, int] = {"contents": 1}
    for line in "\n".join(lines).splitlines():  # entries may hold several lines
        m = re.match(r"^(##|###) (.+)$", line)
        if m:
            text = m.group(2)
            indent = "" if m.group(1) == "##" else "  "
            out.append(f"{indent}* [{text.replace('`', '')}](#{_anchor(text, seen)})")
    return out


# ---------------------------------------------------------------------------
# Build
# ---------------------------------------------------------------------------


def _portable_summary(run_dir: Path, root: Path) -> bytes:
    """A run's summary.json for results/summaries/: its run_dir relative to the
    results root (the machine's absolute path means nothing to a reader of the
    committed copy), everything else as the run wrote it."""
    s = json.loads((run_dir / "summary.json").read_text())
    try:
        s["run_dir"] = Path(s["run_dir"]).resolve().relative_to(root.resolve()).as_posix()
    except (KeyError, ValueError):
        pass  # a run outside the results root keeps its path
    return json.dumps(s, indent=1).encode()  # as the runner writes it


def render(g: Gathered) -> tuple[dict[str, bytes], list[str]]:
    """Every output file (path relative to the results root -> bytes), and notes."""
    from psph_bench import figures as figs

    paper = load_paper(g.plan.paper)
    roles = {s.role for s in g.plan.runs}
    tables: dict[str, Table] = {}
    if "settling" in roles or "table1" in g.sweeps:
        tables["table1"] = table1(g, paper)
    if "settling" in roles:
        tables["table2"] = settling_rows_table2(g, paper)
    if "sod" in roles:
        tables["table3"] = shock_table(g, paper, "table3", "sod")
        tables["table4"] = shock_table(g, paper, "table4", "sod")
    if "blast" in roles:
        tables["table5"] = shock_table(g, paper, "table5", "blast")
        tables["table6"] = shock_table(g, paper, "table6", "blast")
    out: dict[str, bytes] = {}
    for name, t in tables.items():
        out[f"tables/{name}.md"] = table_file_markdown(t).encode()
        out[f"tables/{name}.csv"] = table_csv(t, g.root).encode()
        out[f"tables/{name}.tex"] = latex_table(t).encode()
    extras: list[Extra] = []
    if roles & {"sod", "blast"}:
        extras += [extra_l1(g), extra_features(g)]
    for x in (extra_parity(g, paper), extra_dissipation(g)):
        if x is not None:
            extras.append(x)
    if "settling" in roles:
        extras.append(extra_settling(g))
    extras.append(extra_cost(g))
    trade = None
    if "tradeoff" in g.sweeps:
        tr, conv, trade = extra_tradeoff(g.sweeps["tradeoff"])
        extras += [tr, conv, extra_time_to_accuracy(trade)]
    for x in (extra_throughput(g.root), extra_scene_cost(g.root)):
        if x is not None:
            extras.append(x)
    for sw in g.sweeps.values():
        extras.append(extra_sweep(sw))
    for x in extras:
        out[f"tables/extra_{x.name}.md"] = x.markdown().encode()
        out[f"tables/extra_{x.name}.csv"] = x.df.to_csv(index=False, lineterminator="\n").encode()

    notes: list[str] = []
    figures: dict[str, str] = {}

    def add(name: str, fig, caption: str) -> None:
        out[f"figures/{name}"] = figs.png_bytes(fig)
        figures[name] = caption

    try:
        add(
            "fig1_potential.png",
            figs.fig_potential(paper.get("settings", {}).get("figure1")),
            "P-SPH pair functions against q = r/H: the paper's φ (eq. 12, dimensionless), the "
            "force shape f (eq. 13) and the force's true potential Φ(q) = ∫_q^1 f, for the "
            "paper's Figure 1 parameters and the suite's defaults; the hard core 0.9ε and the "
            "zero of the force q0 are marked.",
        )
    except figs.FigureUnavailable as exc:
        notes.append(f"Figure 1 not drawn: {exc}")
    if "settling" in roles:
        panels = settling_panels(g)
        add(
            "fig2_settling.png",
            figs.fig_settling(panels),
            "Settling: the start (top) and the settled state (bottom) of each scheme in the "
            "periodic box, ς in the titles (Figure 2 of the paper).",
        )
        if "settling_shared" in roles:
            shared = settling_panels(g, "settling_shared")
            if any(p.get("x1") is not None for p in shared):
                add(
                    "fig2_settling_shared.png",
                    figs.fig_settling(
                        shared, "Settling from the shared start (P-SPH's pre-passed positions)"
                    ),
                    "Settling from the shared start (every scheme from P-SPH's pre-passed "
                    "positions, shared_start: true), drawn as Figure 2.",
                )
            else:
                notes.append(
                    "Figure 2 for the shared start not drawn: no shared-start run "
                    "finished ("
                    + "; ".join(
                        f"{scheme_label(p['scheme'])}: {p['status']} ({p['reason']})"
                        for p in shared
                    )
                    + ")."
                )
        if any(p.get("gr") for p in panels):
            add(
                "fig_gr.png",
                figs.fig_gr(panels),
                "Radial distribution function g(r) of the settled states, r in units of the "
                "hexagonal spacing d_l; the shells of a perfect hexagonal lattice are marked.",
            )
    if "sod" in roles:
        panels, info = shock_panels(g, "sod")
        add(
            "fig3_sod.png",
            figs.fig_shock(panels, info, "Sod's shock tube"),
            "Sod's shock tube at t_end: density (top) and velocity (bottom) per scheme; exact "
            "solution as a line, particles as dots, exact wave positions dashed (RH/RT: "
            "rarefaction head/tail, CD: contact, SW: shock), outside the evaluation window "
            "shaded (Figure 3 of the paper).",
        )
    if "blast" in roles:
        panels, info = shock_panels(g, "blast")
        add(
            "fig4_blast.png",
            figs.fig_shock(panels, info, "Blast wave"),
            "Blast wave at t_end, drawn as Figure 3, with a zoom on the thin shell between "
            "contact and shock (Figure 4 of the paper).",
        )
    if "table1" in g.sweeps:
        sw = g.sweeps["table1"]
        add(
            "fig_table1.png",
            figs.fig_neighbour_sweep(
                sw.rows,
                load_paper(g.plan.paper)["table1"]["stable_range"],
                _ranges_for_fig(g, "table1"),
                "Neighbour sweep (Table 1)",
            ),
            "Status of every settling run of the neighbour sweep, per scheme and neighbour "
            "count; the measured stable range (bar) and the paper's (grey) beside it.",
        )
    if "fine" in g.sweeps:
        sw = g.sweeps["fine"]
        add(
            "fig_table1_fine.png",
            figs.fig_neighbour_sweep(
                sw.rows,
                paper["table1"]["stable_range"],
                _ranges_for_fig(g, "fine"),
                "Fine neighbour sweep",
            ),
            "As the Table 1 figure, for the fine neighbour sweep.",
        )
    if trade is not None:
        for case, sub in trade.groupby("config"):
            add(
                f"tradeoff_{case}.png",
                figs.fig_tradeoff(sub, str(case)),
                f"Speed–accuracy trade-off on {case}: L1(ρ) against the solver loop's wall "
                "time, one line per scheme; the Pareto front (runs no other run beats on both) "
                "is marked.",
            )
    if trade is not None:
        # The trade-off front in the columns users script against (issue contract).
        out["tables/tradeoff.csv"] = tradeoff_csv(trade).to_csv(
            index=False, lineterminator="\n").encode()
    for role in ("extremes", "fine"):
        sw = g.sweeps.get(role)
        if sw is not None:
            for name, df in stability_tables(sw).items():
                out[f"tables/{name}.csv"] = df.to_csv(index=False, lineterminator="\n").encode()
    for role in ("extremes", "fine", "tradeoff"):
        sw = g.sweeps.get(role)
        if sw is None:
            continue
        for name, fig in figs.fig_stability_maps(sweep_frame(sw), sw.swept, sw.name):
            add(
                name,
                fig,
                f"Stability map of sweep `{sw.name}`: the status of every run "
                "over the swept values, one panel per scheme.",
            )
    out["REPORT.md"] = report_markdown(g, tables, extras, figures, notes).encode()
    # Every used run's summary, so committed cells trace to run and code version.
    for e in g.entries.values():
        if e.summary is not None:
            out[summary_relpath(e.summary)] = _portable_summary(e.run_dir, g.root)
    for sw in g.sweeps.values():
        for _, r in sw.rows.iterrows():
            s = r["_summary"]
            if s:
                rd = _resolve_run_dir(r["run_dir"], g.root)
                out[summary_relpath(s)] = _portable_summary(rd, g.root)
        out[f"summaries/sweeps/{sw.name}/index.csv"] = (
            sw.rows.drop(columns=["_summary"]).to_csv(index=False, lineterminator="\n").encode()
        )
    return out, notes


def _ranges_for_fig(g: Gathered, role: str) -> dict[tuple[str, str], tuple]:
    sw = g.sweeps[role]
    schemes = list(dict.fromkeys(list(SCHEME_ORDER) + list(sw.rows["scheme"].unique())))
    return {k: stable_range(rows) for k, rows in _groups(sw, schemes)}


def write_outputs(root: Path, files: dict[str, bytes]) -> None:
    """Write every output atomically (each file renamed into place)."""
    for rel in sorted(files):
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        io.atomic_write_bytes(path, files[rel])


def build_report(
    root: Path,
    run_missing: bool = False,
    full: bool = False,
    workers: int | None = None,
    quiet: bool = False,
    plan: Plan | None = None,
) -> list[str]:
    """Build the report under ``root``; return the runs it lacks (empty: written).

    Parameters
    ----------
    root : the results root.
    run_missing : run what is missing first (``psph report --run-missing``).
    full : include the fine sweeps, the trade-off and the extremes.
    workers : local worker processes for missing runs and sweeps (default: cores).
    quiet : no progress lines on stderr.
    plan : the runs and sweeps to read (default :func:`default_plan`).

    Returns
    -------
    list of str : the missing runs, each with the command that makes it; when
        not empty, nothing was written.
    """
    plan = plan or default_plan()
    root = Path(root)
    g = gather(plan, root, full)
    rounds = 0
    while g.missing and run_missing:
        rounds += 1
        if rounds > 4:
            raise RuntimeError("runs still missing after running them: " + "; ".join(g.missing))
        _run_missing(g, workers, quiet)
        g = gather(plan, root, full)
    if g.missing:
        return g.missing
    _say("rendering tables and figures", quiet)
    files, notes = render(g)
    write_outputs(root, files)
    for n in notes:
        _say(n, quiet)
    _say(f"wrote {len(files)} files under {root}", quiet)
    return []


__all__ = [
    "Plan",
    "RunSpec",
    "SweepSpec",
    "build_report",
    "default_plan",
    "gather",
    "markdown_table",
    "pareto_mask",
    "ranking",
    "stable_range",
]
