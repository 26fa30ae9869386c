"""The report, byte for byte: every table and REPORT.md rendered from a frozen results tree.

The fixture (``tests/golden.py``) is a complete ``make report-full`` tree's
summaries and sweep indices; the expected files were recorded from it. A
change that moves report code around must leave them identical; a deliberate
change to the output re-records them (``python -m tests.golden``) and shows
up as a reviewable diff under ``tests/data/golden``.

One allowance: a CSV cell that holds a number at full precision (a float's
shortest repr, 16-17 digits) may differ from the recorded one in its last
bits. Those bits are the math library's, not the report's: on a fresh
machine with numpy 2.4 / pandas 3.1 one interpolated time came out as
...024068 where the recorded tree has ...024066 (1 ulp). So CSV cells are
compared as numbers to 1e-12 relative; every other byte of every file,
REPORT.md and the Markdown tables (which print 4 significant digits)
included, must be the same.
"""

from __future__ import annotations

import csv
import difflib
import io

import pytest

from tests import golden


@pytest.fixture(scope="module")
def fixture_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("golden") / "results"
    return root, golden.build_tree(root)


#: Relative tolerance of a full-precision number in a CSV cell (module docstring).
CSV_RTOL = 1e-12


def _same_cell(a: str, b: str) -> bool:
    if a == b:
        return True
    try:
        x, y = float(a), float(b)
    except ValueError:
        return False
    return abs(x - y) <= CSV_RTOL * max(abs(x), abs(y))


def _same(name: str, got: bytes, want: bytes) -> bool:
    if got == want or not name.endswith(".csv"):
        return got == want
    rows_g = list(csv.reader(io.StringIO(got.decode())))
    rows_w = list(csv.reader(io.StringIO(want.decode())))
    return len(rows_g) == len(rows_w) and all(
        len(rg) == len(rw) and all(_same_cell(a, b) for a, b in zip(rg, rw, strict=True))
        for rg, rw in zip(rows_g, rows_w, strict=True))


def _compare(got: dict[str, bytes], want: dict[str, bytes]) -> None:
    assert sorted(got) == sorted(want), "the set of table and report files changed"
    bad = [k for k in sorted(want) if not _same(k, got[k], want[k])]
    if bad:
        k = bad[0]
        diff = "".join(list(difflib.unified_diff(
            want[k].decode().splitlines(True), got[k].decode().splitlines(True),
            f"expected/{k}", f"rendered/{k}"))[:60])
        pytest.fail(f"{len(bad)} file(s) differ ({', '.join(bad)}); first diff:\n{diff}")


@pytest.mark.parametrize("full", [True, False], ids=["full", "default"])
def test_report_renders_the_recorded_files(fixture_root, full):
    root, source_hash = fixture_root
    _compare(golden.render_tree(root, source_hash, full), golden.expected(full))


def test_default_build_keeps_the_full_sweeps_committed(fixture_root):
    """A default build renders the full-only sweeps from their committed summaries
    (every table as the full build's) and rewrites none of those summaries."""
    from psph_bench.report import default_plan, gather, render

    root, source_hash = fixture_root
    with golden.patched(source_hash):
        g = gather(default_plan(), root, full=False)
        files, notes = render(g)
    kept = {r for r, sw in g.sweeps.items() if sw.committed}
    # The paper's full-only sweeps and, since the full build first ran end to
    # end, the scenes' (issue #15).
    assert kept == {"fine", "tradeoff", "extremes", "scene_neighbours_gresho",
                    "scene_neighbours_square", "scene_tradeoff"}
    assert not [f for f in files if f.startswith(("summaries/sweeps/neighbours_fine",
                                                  "summaries/sweeps/tradeoff",
                                                  "summaries/sweeps/extremes",
                                                  "summaries/sweeps/gresho_neighbours",
                                                  "summaries/sweeps/square_neighbours",
                                                  "summaries/sweeps/scenes_tradeoff"))]
    assert any("make report-full" in n for n in notes)


def test_csv_cells_allow_the_last_bits_only():
    """The allowance is a float's last bits: a changed digit, cell or row fails."""
    want = b"a,b\nx,1.2483038015024066\n"
    assert _same("t.csv", b"a,b\nx,1.2483038015024068\n", want)
    assert not _same("t.csv", b"a,b\nx,1.24830380151\n", want)
    assert not _same("t.csv", b"a,b\ny,1.2483038015024066\n", want)
    assert not _same("t.csv", want + b"z,1\n", want)
    assert not _same("t.md", b"a,b\nx,1.2483038015024068\n", want)
