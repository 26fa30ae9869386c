"""The report, byte for byte: every table and REPORT.md rendered from a frozen results tree.

The fixture (``tests/golden.py``) is a complete ``make report-full`` tree's
summaries and sweep indices; the expected files were recorded from it. A
change that moves report code around must leave them identical; a deliberate
change to the output re-records them (``python -m tests.golden``) and shows
up as a reviewable diff under ``tests/data/golden``.
"""

from __future__ import annotations

import difflib

import pytest

from tests import golden


@pytest.fixture(scope="module")
def fixture_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("golden") / "results"
    return root, golden.build_tree(root)


def _compare(got: dict[str, bytes], want: dict[str, bytes]) -> None:
    assert sorted(got) == sorted(want), "the set of table and report files changed"
    bad = [k for k in sorted(want) if got[k] != want[k]]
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
