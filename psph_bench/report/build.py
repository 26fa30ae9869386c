"""Rendering and writing: every study renders into one in-memory
:class:`~psph_bench.report.study.Build`, then REPORT.md is assembled and every
file is written, each atomically, so a failure never leaves a half-updated set."""

from __future__ import annotations

import json
from pathlib import Path

from psph_bench import io
from psph_bench.report import running, studies
from psph_bench.report.document import report_markdown
from psph_bench.report.formats import extra_markdown, latex_table, table_csv, table_file_markdown
from psph_bench.report.gathering import (
    Gathered,
    default_root,
    gather,
    resolve_run_dir,
    summary_relpath,
)
from psph_bench.report.plan import Plan
from psph_bench.report.provenance import load_paper
from psph_bench.report.running import say
from psph_bench.report.study import Build
from psph_bench.resources import check_tree
from psph_bench.runner import results_root


def portable_summary(run_dir: Path, root: Path) -> bytes:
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
    b = Build(g, load_paper(g.plan.paper))
    kept = [sw for sw in g.sweeps.values() if sw.committed]
    if kept:
        versions = sorted({str(s.get("code_version")) for sw in kept for s in sw.rows["_summary"]})
        b.note(
            "Default build: the full studies' sweeps ("
            + ", ".join(f"`{sw.name}`" for sw in kept)
            + ") are read from the last full build's summaries under `summaries/` (code version "
            + ", ".join(versions)
            + "); their sections, tables and figures are rendered from them unchanged. "
            "`make report-full` (`psph report --run-missing --full`) reruns them."
        )
    for st in studies.STUDIES:
        st.build(b)
    tables = dict(sorted(b.tables.items()))  # the paper's order, Table 1 to 6
    out: dict[str, bytes] = {}
    for name, t in tables.items():
        out[f"tables/{name}.md"] = table_file_markdown(t).encode()
        out[f"tables/{name}.csv"] = table_csv(t, g.root).encode()
        out[f"tables/{name}.tex"] = latex_table(t).encode()
    for x in b.extras:
        out[f"tables/extra_{x.name}.md"] = extra_markdown(x).encode()
        out[f"tables/extra_{x.name}.csv"] = x.df.to_csv(index=False, lineterminator="\n").encode()
    out.update(b.files)
    out["REPORT.md"] = report_markdown(g, tables, b.extras, b.figures, b.notes).encode()
    # Every used run's summary, so committed cells trace to run and code version.
    for e in g.entries.values():
        if e.summary is not None and not e.committed:  # a committed copy stays as it is
            out[summary_relpath(e.summary)] = portable_summary(e.run_dir, g.root)
    for sw in g.sweeps.values():
        if sw.committed:
            continue  # read from these very copies: left untouched
        for _, r in sw.rows.iterrows():
            s = r["_summary"]
            if s:
                rd = resolve_run_dir(r["run_dir"], g.root)
                out[summary_relpath(s)] = portable_summary(rd, g.root)
        out[f"summaries/sweeps/{sw.name}/index.csv"] = (
            sw.rows.drop(columns=["_summary"]).to_csv(index=False, lineterminator="\n").encode()
        )
    return out, b.notes


def write_outputs(root: Path, files: dict[str, bytes]) -> None:
    """Write every output atomically (each file renamed into place), once all
    their paths are known writable (a ``tables`` file in the root would stop
    the writes half way: REPORT.md and the figures new, the tables old)."""
    check_tree(root, files=[root / rel for rel in files])
    for rel in sorted(files):
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        io.atomic_write_bytes(path, files[rel])


#: The folders the report writes its tables and figures into, and the files
#: in them that another command writes (``make bench``'s scene cost table).
OUTPUT_DIRS = ("tables", "figures")
OTHERS_FILES = frozenset({"tables/scene_cost.csv", "tables/scene_cost.md"})


def stale_outputs(root: Path, files: dict[str, bytes]) -> list[str]:
    """Files under OUTPUT_DIRS that a full build did not write (``files``) and
    no other command owns: the outputs of a study that was renamed or removed,
    which would otherwise sit beside the current ones looking as current.
    Only a full build may judge: it writes every file a default build writes
    and more (tested), so a default build leaves these alone."""
    out = []
    for d in OUTPUT_DIRS:
        base = root / d
        if not base.is_dir():
            continue
        for path in sorted(base.rglob("*")):
            rel = path.relative_to(root).as_posix()
            if path.is_file() and rel not in files and rel not in OTHERS_FILES:
                out.append(rel)
    return out


def build_report(
    root: Path | None,
    run_missing: bool = False,
    full: bool = False,
    workers: int | None = None,
    quiet: bool = False,
    plan: Plan | None = None,
) -> list[str]:
    """Build the report under ``root``; return the runs it lacks (empty: written).

    Parameters
    ----------
    root : the results root (None: the repository's results/); created only
        when something is run or written, so a report that stops on missing
        runs leaves a new root uncreated.
    run_missing : run what is missing first (``psph report --run-missing``).
    full : include the fine sweeps, the trade-off and the extremes.
    workers : local worker processes for missing runs and sweeps (default: cores).
    quiet : no progress lines on stderr.
    plan : the runs and sweeps to read (default: ``studies.default_plan()``).

    Returns
    -------
    list of str : the missing runs, each with the command that makes it; when
        not empty, nothing was written.
    """
    plan = plan or studies.default_plan()
    root = Path(root) if root is not None else default_root()
    g = gather(plan, root, full)
    rounds = 0
    while g.missing and run_missing:
        rounds += 1
        if rounds > 4:
            raise RuntimeError("runs still missing after running them: " + "; ".join(g.missing))
        results_root(root)  # created (and checked writable) only now that something runs
        running.run_missing(g, workers, quiet)
        g = gather(plan, root, full)
    if g.missing:
        return g.missing
    say("rendering tables and figures", quiet)
    files, notes = render(g)
    results_root(root)  # created (and checked writable) only now that something is written
    write_outputs(root, files)
    # After every new file is in place: the set on disk is never short of one.
    stale = stale_outputs(root, files) if full else []
    for rel in stale:
        (root / rel).unlink()
    for n in notes:
        say(n, quiet)
    say(f"wrote {len(files)} files under {root}", quiet)
    if stale:
        say(f"removed {len(stale)} file(s) no study writes any more: {', '.join(stale)}", quiet)
    return []
