"""``psph plot``: finished runs drawn against the exact solution, side by side,
titled by what differs; bad input exits 2 and writes nothing."""

from __future__ import annotations

import pytest

from psph_bench import config, plot
from psph_bench.runner import run_one
from tests.conftest import CONFIGS

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("plot_runs")
    out = {}
    for name, base, sets in (("n100", "sod.yaml", ["particles.n=100"]),
                             ("n160", "sod.yaml", ["particles.n=160"]),
                             ("blast", "blast.yaml", ["particles.n=100"])):
        cfg = config.load(CONFIGS / base, [*sets, "t_end=0.02" if base == "sod.yaml"
                                           else "t_end=0.002"])
        s = run_one(cfg, "mpm", root)
        assert s["status"] in ("stable", "inaccurate"), s["status_reason"]
        out[name] = root / "runs" / cfg["_name"] / "mpm" / s["hash"]
    return out


def test_runs_side_by_side_titled_by_difference(cli, runs, tmp_path):
    a, b = plot.load(runs["n100"]), plot.load(runs["n160"])
    assert plot._differences([a, b]) == ["particles.n 100", "particles.n 160"]
    # Another scheme's section is not a difference; its neighbour count is.
    c = plot.Run(b.path, {**b.summary, "scheme": "gsph"},
                 {**{k: v for k, v in b.cfg.items() if k != "mpm"},
                  "gsph": {"order": 2}, "neighbours": {"gsph": 7}})
    assert plot._differences([a, c]) == ["neighbours 6, particles.n 100",
                                         "neighbours 7, particles.n 160"]
    out = tmp_path / "cmp.png"
    res = cli("plot", runs["n100"], runs["n160"], "--out", out)
    assert res.exit_code == 0, res.output
    assert out.read_bytes()[:8] == PNG
    before = sorted(p.name for p in runs["n100"].iterdir())
    assert "cmp.png" not in before  # the run directory is left as it was


@pytest.mark.parametrize("make_args,words", [
    (lambda r, t: [r["n100"], r["blast"], "--out", t / "x.png"], "'t_end'"),
    (lambda r, t: [t, "--out", t / "x.png"], "no DONE"),
    (lambda r, t: [r["n100"], "--out", t / "x.gif"], "must end in"),
    (lambda r, t: [r["n100"], "--out", t / "no" / "x.png"], "does not exist"),
])
def test_bad_input_exits_2_and_writes_nothing(cli, runs, tmp_path, make_args, words):
    res = cli("plot", *make_args(runs, tmp_path))
    assert res.exit_code == 2 and words in res.output, res.output
    assert "Traceback" not in res.output
    assert not list(tmp_path.glob("x.*"))


def _damaged(run, tmp_path, name, damage):
    import shutil

    d = tmp_path / f"damaged_{name.replace('.', '_')}"
    shutil.copytree(run, d)
    damage(d / name)
    return d


@pytest.mark.parametrize("name,damage,words", [
    ("snapshot_0001.hdf5", lambda p: p.write_bytes(p.read_bytes()[:100]), "unreadable snapshot"),
    ("config.resolved.yaml", lambda p: p.write_text(""), "not a mapping"),
    ("config.resolved.yaml", lambda p: p.write_text("a: [\n"), "unreadable run configuration"),
    ("summary.json", lambda p: p.write_text("[]"), "not a mapping"),
    # drawn as the exact curves alone, rc 0, before
    ("snapshot_0001.hdf5", lambda p: p.unlink(), "snapshot missing"),
], ids=["truncated-snapshot", "empty-config", "garbage-config", "list-summary",
        "missing-snapshot"])
def test_a_damaged_finished_run_is_refused_in_one_line(cli, runs, tmp_path, name, damage, words):
    """A finished run (DONE present) with a damaged file was a traceback (an
    h5py OSError, a TypeError in the case's plot) or a five-line YAML error."""
    d = _damaged(runs["n100"], tmp_path, name, damage)
    res = cli("plot", d, "--out", tmp_path / "x.png")
    assert res.exit_code == 2 and words in res.output and name in res.output, res.output
    assert "Traceback" not in res.output and len(res.output.strip().splitlines()) == 1
    assert not list(tmp_path.glob("x.*"))
