"""psph report on a new results root: nothing created, and the printed commands
carry the --results they need (issue 13, item 6)."""

from __future__ import annotations


def test_missing_runs_on_a_new_root_create_nothing(cli, tmp_path):
    root = tmp_path / "new" / "results"
    r = cli("report", "--results", root)
    assert r.exit_code == 2
    assert not (tmp_path / "new").exists()
    lines = [ln.strip() for ln in r.output.splitlines() if ln.strip().startswith("psph ")]
    assert lines and all(f"--results {root}" in ln for ln in lines)
    assert any(ln.startswith("psph sweep") for ln in lines)
