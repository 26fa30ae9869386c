"""The report's golden fixture: a frozen results tree and the files it renders to.

``tests/data/golden/inputs.tar.xz`` holds what ``psph report --full`` reads
besides the configs: every run summary and sweep index of a complete
``make report-full`` (``results/summaries/``), the ``make bench`` JSON files
(``results/bench/``) and ``results/tables/scene_cost.csv``. :func:`build_tree`
turns it into a results root whose run directories hold a ``summary.json`` and
a ``DONE`` each (no snapshots: :func:`fake_snapshot` stands in for them, so the
figures are drawn from made-up particles; their bytes are not compared).

``tests/data/golden/full/`` holds every table (md, csv, tex) and REPORT.md
that the full build renders from it; ``tests/data/golden/default/`` the
default build's REPORT.md and the tables in which it differs from the full
build, with ``MANIFEST`` naming every table and report file the default
build writes.

The run directories are keyed by the source hash the summaries were made with
(``SOURCE_HASH`` in the archive's ``golden.json``), patched into
``io.source_hash`` while rendering, so a change to the solver does not break
the fixture; a change to how a configuration resolves or hashes does (the
report then finds no run) and calls for a new fixture.

The scene studies' runs (issue #15) joined the fixture later and apart
(:func:`add_runs`): the summaries of the scene runs done under a results root,
re-keyed to the fixture's source hash. The runs no such root had (the full
build's high-resolution scene runs, never made so far) are named in
``golden.json``'s ``absent``, and the full build's scene sweeps (never run to
the end so far) in its ``absent_sweeps`` (their configs): the report renders
them as missing, and the test accepts exactly those as missing.

Regenerate after a deliberate change to the report's output, and review the
diff of ``tests/data/golden``::

    .venv/bin/python -m tests.golden              # re-record the expected files
    .venv/bin/python -m tests.golden --inputs     # ... and re-freeze the inputs
                                                  # from results/ (after make report-full)
    .venv/bin/python -m tests.golden --absent-sweeps sweeps/X.yaml  # a full-build sweep
                                                  # the fixture has no runs of
    .venv/bin/python -m tests.golden --add-runs ROOT  # ... after adding the scene
                                                  # runs done under results root ROOT
"""

from __future__ import annotations

import contextlib
import io as _stdio
import json
import shutil
import sys
import tarfile
import warnings
from collections.abc import Iterator
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
GOLDEN = REPO / "tests" / "data" / "golden"
INPUTS = GOLDEN / "inputs.tar.xz"


def compared(rel: str) -> bool:
    """The outputs the golden test compares: every table and REPORT.md."""
    return rel == "REPORT.md" or (
        rel.startswith("tables/") and rel.rsplit(".", 1)[-1] in ("md", "csv", "tex")
    )


def build_tree(root: Path) -> str:
    """Unpack the frozen inputs into results root ``root``; return their source hash."""
    root.mkdir(parents=True, exist_ok=True)
    with tarfile.open(INPUTS) as tar:
        tar.extractall(root, filter="data")
    meta = json.loads((root / "golden.json").read_text())
    for f in sorted((root / "summaries").rglob("*.json")):
        s = json.loads(f.read_text())
        run_dir = root / s["run_dir"]
        run_dir.mkdir(parents=True, exist_ok=True)
        (run_dir / "summary.json").write_text(f.read_text())
        (run_dir / "DONE").write_text(json.dumps({"status": s["status"]}) + "\n")
        for name in {*(s.get("snapshots") or [])[:1], *(s.get("snapshots") or [])[-1:]}:
            (run_dir / name).touch()  # read as fake_snapshot (patched)
    for idx in sorted((root / "summaries" / "sweeps").glob("*/index.csv")):
        d = root / "sweeps" / idx.parent.name
        d.mkdir(parents=True, exist_ok=True)
        shutil.copy(idx, d / "index.csv")
        (d / "sweep.json").write_text(json.dumps({"name": idx.parent.name, "complete": True}))
    # summaries/ stays, as in a clone: a default build reads the full-only sweeps from it.
    return str(meta["source_hash"])


def fake_snapshot(path: Path) -> dict:
    """A deterministic stand-in for a snapshot the fixture does not carry."""
    s = json.loads((path.parent / "summary.json").read_text())
    n = int(s.get("n_particles") or 10)
    rng = np.random.default_rng(n)
    x = rng.random((n, 3))
    if s.get("dimension") == 1:
        x[:, 0] = np.linspace(-0.5, 0.5, n)
        x[:, 1:] = 0.0
    return {"x": x, "v": np.zeros((n, 3)), "rho": np.ones(n), "time": float(s.get("t_end", 0.0))}


@contextlib.contextmanager
def patched(source_hash: str) -> Iterator[None]:
    """Render as the code that made the fixture: its source hash, fake snapshots."""
    import matplotlib.pyplot as plt

    from psph_bench import figures, io

    def no_png(fig, fmt: str = "png") -> bytes:  # drawn, not encoded (most of the time)
        plt.close(fig)
        return b""

    saved = io.source_hash, io.read_snapshot, figures.png_bytes
    io.source_hash = lambda: source_hash
    io.read_snapshot = lambda p: fake_snapshot(Path(p))
    figures.png_bytes = no_png
    try:
        yield
    finally:
        io.source_hash, io.read_snapshot, figures.png_bytes = saved


def render_tree(root: Path, source_hash: str, full: bool) -> dict[str, bytes]:
    """The compared outputs the report renders from ``root`` (nothing is written)."""
    from psph_bench.report import default_plan, gather, render

    with patched(source_hash), contextlib.redirect_stderr(_stdio.StringIO()), \
            warnings.catch_warnings():
        warnings.simplefilter("ignore")
        g = gather(default_plan(), root, full)
        meta = json.loads((root / "golden.json").read_text())
        absent = set(meta.get("absent", []))
        absent_sweeps = set(meta.get("absent_sweeps", []))
        lacking = [e.describe() for e in g.runs_to_do if e.spec.id not in absent]
        lacking += [s.command() for s in g.sweeps_to_do if s.config not in absent_sweeps]
        assert not lacking, "the golden fixture lacks runs:\n" + "\n".join(lacking)
        files, _ = render(g)
    return {k: v for k, v in files.items() if compared(k)}


def expected(full: bool) -> dict[str, bytes]:
    """The recorded outputs of the full or the default build."""
    base = GOLDEN / "full"
    out = {p.relative_to(base).as_posix(): p.read_bytes() for p in sorted(base.rglob("*"))
           if p.is_file()}
    if full:
        return out
    d = GOLDEN / "default"
    names = (d / "MANIFEST").read_text().split()
    return {n: (d / n).read_bytes() if (d / n).exists() else out[n] for n in names}


def record(tmp: Path) -> None:
    """Re-record tests/data/golden/{full,default} from the frozen inputs."""
    src = build_tree(tmp / "results")
    full = render_tree(tmp / "results", src, True)
    default = render_tree(tmp / "results", src, False)
    for sub in ("full", "default"):
        shutil.rmtree(GOLDEN / sub, ignore_errors=True)
    for rel, data in full.items():
        p = GOLDEN / "full" / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)
    d = GOLDEN / "default"
    d.mkdir(parents=True)
    (d / "MANIFEST").write_text("".join(f"{n}\n" for n in sorted(default)))
    for rel, data in default.items():
        if full.get(rel) != data:
            p = d / rel
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(data)


def freeze_inputs(results: Path) -> None:
    """Re-freeze inputs.tar.xz from a results tree made by ``make report-full``."""
    summaries = sorted((results / "summaries").rglob("*"))
    hashes = {json.loads(p.read_text()).get("source_hash") for p in summaries
              if p.suffix == ".json"}
    if len(hashes) != 1:
        raise SystemExit(f"summaries from {len(hashes)} source hashes ({hashes}): "
                         "run make report-full first")
    GOLDEN.mkdir(parents=True, exist_ok=True)
    meta = json.dumps({"source_hash": hashes.pop()}).encode()
    with tarfile.open(INPUTS, "w:xz") as tar:
        def add(p: Path, arc: str) -> None:
            info = tar.gettarinfo(str(p), arc)
            info.mtime, info.uid, info.gid, info.uname, info.gname = 0, 0, 0, "", ""
            with open(p, "rb") as fh:
                tar.addfile(info, fh)

        info = tarfile.TarInfo("golden.json")
        info.size = len(meta)
        tar.addfile(info, _stdio.BytesIO(meta))
        for p in summaries:
            if p.is_file():
                add(p, p.relative_to(results).as_posix())
        for p in sorted((results / "bench").glob("*.json")):
            add(p, p.relative_to(results).as_posix())
        add(results / "tables" / "scene_cost.csv", "tables/scene_cost.csv")


def _write_inputs(tmp: Path) -> None:
    """inputs.tar.xz from the unpacked tree ``tmp`` (golden.json first, then sorted)."""
    meta = tmp / "golden.json"
    files = [meta] + sorted(p for p in tmp.rglob("*") if p.is_file() and p != meta)
    with tarfile.open(INPUTS, "w:xz") as tar:
        for p in files:
            info = tar.gettarinfo(str(p), p.relative_to(tmp).as_posix())
            info.mtime, info.uid, info.gid, info.uname, info.gname = 0, 0, 0, "", ""
            with open(p, "rb") as fh:
                tar.addfile(info, fh)


def add_runs(results: Path) -> list[str]:
    """Add the scene studies' runs done under ``results`` to the frozen inputs.

    Each summary is copied re-keyed to the fixture's source hash (its run
    directory, hash and source_hash: the directory the report looks for when it
    renders as the fixture's code), its numbers unchanged; the runs not done
    there are listed in golden.json's ``absent``. Returns those ids.
    """
    import tempfile

    from psph_bench import config as config_mod
    from psph_bench.report import default_plan
    from psph_bench.report.gathering import summary_relpath
    from psph_bench.report.scene_model import SceneRun
    from psph_bench.runner import run_dir_for

    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        with tarfile.open(INPUTS) as tar:
            tar.extractall(tmp, filter="data")
        meta = json.loads((tmp / "golden.json").read_text())
        absent = []
        for spec in default_plan().runs:
            if not isinstance(spec.side, SceneRun):
                continue
            cfg = config_mod.load(spec.path(), list(spec.overrides))
            src, _ = run_dir_for(cfg, spec.scheme, results)
            with patched(meta["source_hash"]):
                dst, _ = run_dir_for(cfg, spec.scheme, Path("."))
            if not (src / "DONE").exists():
                absent.append(spec.id)
                continue
            s = json.loads((src / "summary.json").read_text())
            s.update(run_dir=dst.as_posix(), hash=dst.name, source_hash=meta["source_hash"])
            out = tmp / summary_relpath(s)
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_text(json.dumps(s, indent=1))
        meta["absent"] = absent
        (tmp / "golden.json").write_text(json.dumps(meta))
        _write_inputs(tmp)
    return absent


def mark_absent_sweeps(configs: list[str]) -> None:
    """Name sweeps (their ``config``, e.g. ``sweeps/gresho_neighbours.yaml``) that the
    fixture holds no runs of: the full build renders them as missing."""
    import tempfile

    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        with tarfile.open(INPUTS) as tar:
            tar.extractall(tmp, filter="data")
        meta = json.loads((tmp / "golden.json").read_text())
        meta["absent_sweeps"] = sorted(set(meta.get("absent_sweeps", [])) | set(configs))
        (tmp / "golden.json").write_text(json.dumps(meta))
        _write_inputs(tmp)


if __name__ == "__main__":  # pragma: no cover
    import tempfile

    if "--inputs" in sys.argv:
        freeze_inputs(REPO / "results")
    if "--absent-sweeps" in sys.argv:
        mark_absent_sweeps(sys.argv[sys.argv.index("--absent-sweeps") + 1:])
        sys.exit(0)
    if "--add-runs" in sys.argv:
        left = add_runs(Path(sys.argv[sys.argv.index("--add-runs") + 1]))
        print(f"scene runs added; {len(left)} absent (golden.json)")
    with tempfile.TemporaryDirectory() as t:
        record(Path(t))
    print(f"recorded {GOLDEN}")
