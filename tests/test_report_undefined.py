"""Undefined metrics (None: a stationary contact, equal states, t_end ~ 0) print
as undefined in every table and figure of the report, never a TypeError."""

from __future__ import annotations

import json

from tests import golden


def _blank(v):
    if isinstance(v, dict):
        return {k: _blank(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_blank(x) for x in v] if v and isinstance(v[0], dict) else v
    return None if isinstance(v, float) else v


def test_every_metric_none_renders(tmp_path):
    root = tmp_path / "results"
    source_hash = golden.build_tree(root)
    for f in (root / "runs").rglob("summary.json"):
        s = json.loads(f.read_text())
        for key in ("metrics", "order_parameter"):
            if isinstance(s.get(key), dict):
                s[key] = _blank(s[key])
        f.write_text(json.dumps(s))
    files = golden.render_tree(root, source_hash, full=True)
    t3 = files["tables/table3.md"].decode()
    assert "n/a" in t3 and "None" not in t3
    assert "None" not in files["tables/table2.md"].decode()
    assert "| nan" not in files["REPORT.md"].decode()
