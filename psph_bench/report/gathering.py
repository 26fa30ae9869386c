"""Gathering and picking: what of the plan exists under a results root.

:func:`gather` finds each planned run's directory (``runner.run_dir_for`` +
``runner.load_summary``: only directories with DONE count) and each planned
sweep's runs, stale ones (another source hash) counted as missing;
:func:`pick` chooses the run behind a table cell: the planned run, else the
first stand-in with a result, else (settling) the nearest stable count of the
Table-1 sweep.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import yaml

from psph_bench import config as config_mod
from psph_bench import io, runner, sweeps
from psph_bench.config import ConfigError
from psph_bench.report.model import fmt_num
from psph_bench.report.plan import NO_RESULT, SCHEME_ORDER, Plan, RunSpec, SweepSpec, rel_config
from psph_bench.runner import load_summary, run_dir_for


@dataclass
class Entry:
    """A planned run: its resolved configuration, directory and summary (None until DONE)."""

    spec: RunSpec
    cfg: dict
    run_cfg: dict
    run_dir: Path
    summary: dict | None
    #: The summary is the copy a full build committed under ``summaries/`` (a
    #: default build's full-only run whose directory is not here): read, not rewritten.
    committed: bool = False

    @property
    def status(self) -> str | None:
        return None if self.summary is None else self.summary.get("status")

    @property
    def has_result(self) -> bool:
        return self.summary is not None and self.status not in NO_RESULT

    def describe(self, root: Path | None = None) -> str:
        """The command that makes this run (with ``--results`` for ``root``) and its directory."""
        return f"{self.spec.command(here=True)}{results_flag(root)}  (-> {self.run_dir})"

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
    #: Read from the copies a full build committed under summaries/ (a default
    #: build's full-only sweep), not from run directories: left as it is on disk.
    committed: bool = False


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

def default_root() -> Path:
    """The results root ``psph`` uses without ``--results`` (:func:`runner.default_results_root`)."""
    return runner.default_results_root()


def results_flag(root: Path | None) -> str:
    """`` --results ROOT`` for a command that must write under ``root``; "" for the default."""
    if root is None or Path(root).resolve() == default_root().resolve():
        return ""
    return f" --results {root}"


def summary_relpath(summary: dict) -> str:
    """Where the report copies a run's summary: ``summaries/<config>/<scheme>/<hash>.json``."""
    return f"summaries/{summary['config']}/{summary['scheme']}/{summary['hash']}.json"

def path_under(path, root) -> str | None:
    """``path`` relative to the results root (a table's pointer to a file in
    the tree); as given where it lies outside; None for no path."""
    if not path:
        return None
    try:
        return str(Path(path).resolve().relative_to(Path(root).resolve()))
    except ValueError:
        return str(path)


def resolve_run_dir(path: str | Path, root: Path) -> Path:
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

#: Index columns that are not swept values (psph_bench.sweeps.index's layout).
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

    The grid is expanded for the current code version (``sweeps.expand``):
    every point must have a finished run, and a sweep that refines its ranges
    must say ``complete`` in its sweep.json; the rows are ``sweeps.collect``'s
    (what ``run_sweep`` writes to index.csv).
    """
    path = spec.path()
    cmd = f"{spec.command(here=True)}{results_flag(root)}"  # what makes it, from here
    if not path.exists():
        return None, f"{cmd}  (sweep file {rel_config(path)} does not exist)"
    current = io.code_version()
    current_src = io.source_hash()
    sw = sweeps.load_sweep(path)
    name = sw.name
    index = root / "sweeps" / name / "index.csv"
    points = sweeps.expand(sw, root)
    dirs = list(dict.fromkeys(p.run_dir for p in points))
    undone = [d for d in dirs if not (Path(d) / "DONE").exists()]
    if undone:
        return None, (
            f"{cmd}  ({len(undone)} of {len(dirs)} runs not done for "
            f"code version {current})"
        )
    if any(getattr(p, "refine", None) for p in sw.parts):
        info_path = index.parent / "sweep.json"
        try:
            complete = bool(json.loads(info_path.read_text()).get("complete"))
        except (OSError, json.JSONDecodeError):
            complete = False
        if not complete:
            return None, f"{cmd}  (range refinement not complete: {info_path})"
    df = sweeps.collect(sw, root)
    df = df.reset_index(drop=True)
    summaries: list[dict | None] = []
    stale = undone_n = 0
    for _, row in df.iterrows():
        rd = row.get("run_dir")
        s = load_done(resolve_run_dir(rd, root)) if isinstance(rd, str) and rd else None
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
        return None, f"{cmd}  ({'; '.join(why)}; index {index})"
    df = df.copy()
    df["_summary"] = summaries
    return SweepData(spec, name, index, df, _swept_columns(list(df.columns))), None

def load_done(run_dir: Path) -> dict | None:
    try:
        return load_summary(run_dir)
    except (OSError, json.JSONDecodeError):
        return None

def gather(plan: Plan, root: Path, full: bool) -> Gathered:
    """Everything the report reads that exists now, and what is missing."""
    entries: dict[str, Entry] = {}
    for spec in plan.runs:
        cfg = config_mod.load(spec.path(), list(spec.overrides))
        if spec.scheme not in cfg["neighbours"]:
            raise ConfigError(
                str(spec.path()), "neighbours", f"no target neighbour count for '{spec.scheme}'"
            )
        run_dir, run_cfg = run_dir_for(cfg, spec.scheme, root)
        summary, committed = load_done(run_dir), False
        if summary is None and spec.full_only and not full:
            summary = load_committed_run(root, cfg, spec.scheme, run_dir.name)
            committed = summary is not None
        entries[spec.id] = Entry(spec, cfg, run_cfg, run_dir, summary, committed)
    missing: list[str] = []
    to_do: list[Entry] = []
    for e in entries.values():
        if e.spec.full_only and not full:
            continue  # the full build's: shown where done, never missing here
        if e.spec.fallback_for is None:
            if e.summary is None:
                to_do.append(e)
        elif _fallback_needed(e, plan, entries) and e.summary is None:
            to_do.append(e)
    # Specs whose settings resolve to one configuration share a run directory:
    # it is made (and listed) once.
    first: dict[Path, Entry] = {}
    for e in to_do:
        first.setdefault(e.run_dir, e)
    to_do = list(first.values())
    missing += [e.describe(root) for e in to_do]
    sweeps: dict[str, SweepData] = {}
    sweeps_to_do: list[SweepSpec] = []
    for spec in plan.sweeps:
        if spec.full_only and not full:
            data = load_committed(spec, root)
            if data is not None:
                sweeps[spec.role] = data
            continue
        data, why = _load_index(spec, root)
        if data is None:
            missing.append(str(why))
            sweeps_to_do.append(spec)
        else:
            sweeps[spec.role] = data
    return Gathered(plan, root, full, entries, sweeps, missing, to_do, sweeps_to_do)


def load_committed_run(root: Path, cfg: dict, scheme: str, run_hash: str) -> dict | None:
    """The summary a full build committed for this run (``summaries/<config>/<scheme>/<hash>.json``).

    The hash keys the configuration and the source hash together, so a copy
    found here is the run this code would make; None when there is none.
    """
    path = root / "summaries" / str(cfg["_name"]) / scheme / f"{run_hash}.json"
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError):
        return None


def load_committed(spec: SweepSpec, root: Path) -> SweepData | None:
    """A full-only sweep as the last full build left it under ``summaries/``.

    ``summaries/sweeps/<name>/index.csv`` and every row's
    ``summaries/<config>/<scheme>/<hash>.json``, of whatever code version; None
    when either is absent. A default build renders the sweep's sections from
    these (nothing of them is rewritten), so that it keeps what
    ``make report-full`` made; the report names their code versions.
    """
    path = spec.path()
    if not path.exists():
        return None
    name = _sweep_name(path)
    base = root / "summaries"
    index = base / "sweeps" / name / "index.csv"
    if not index.exists():
        return None
    # A run hash such as 5621e96631 reads as a float (inf) unless it is kept a string.
    df = pd.read_csv(index, keep_default_na=False, na_values=[""],
                     dtype={"hash": str, "run_dir": str})
    summaries = []
    for _, row in df.iterrows():
        rd = row.get("run_dir")
        f = base / str(row.get("config")) / str(row.get("scheme")) / f"{Path(str(rd)).name}.json"
        try:
            summaries.append(json.loads(f.read_text()))
        except (OSError, json.JSONDecodeError):
            return None
    if df.empty:
        return None
    df = df.copy()
    df["_summary"] = summaries
    return SweepData(spec, name, root / "sweeps" / name / "index.csv", df,
                     _swept_columns(list(df.columns)), committed=True)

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

def source_of(e: Entry) -> Source:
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
        return Pick(scheme, primary, source_of(primary))
    for spec in g.plan.runs:
        if spec.fallback_for == primary.spec.id:
            e = g.entries[spec.id]
            if e.has_result:
                return Pick(scheme, primary, source_of(e))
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
        main = main_variant(list(dict.fromkeys(rows["variant"].fillna("").astype(str))))
        same = rows[rows["variant"].fillna("").astype(str) == main]
        rows = same if not same.empty else rows
    dist = (rows["neighbours"].astype(float) - target).abs()
    row = rows.loc[dist.idxmin()]
    variant = (
        f", {row['variant']}"
        if isinstance(row.get("variant"), str) and row["variant"] not in ("", "default")
        else ""
    )
    label = f"N_ngb {fmt_num(row['neighbours'])}{variant}, nearest stable count in the sweep"
    s = row["_summary"]
    return Source(s, resolve_run_dir(row["run_dir"], root), label, sw.spec.command())

def main_variant(variants: list[str]) -> str:
    for pref in ("", "default", "support", "eps_unit=support", "eps_unit: support"):
        if pref in variants:
            return pref
    for v in variants:
        if "support" in v:
            return v
    return variants[0]

def sweep_groups(sw: SweepData, schemes: list[str]):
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
