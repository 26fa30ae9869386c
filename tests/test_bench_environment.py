"""make bench records what its rates depend on besides the code, and the report says it."""

from __future__ import annotations

import json

from psph_bench.bench import environment
from psph_bench.report.studies.throughput import extra_throughput


def test_environment_names_the_cpu_and_the_libraries():
    env = environment()
    assert env["cpu"] and env["python"].count(".") == 2
    import numba
    import numpy

    assert env["numpy"] == numpy.__version__ and env["numba"] == numba.__version__
    import llvmlite.binding as llvm

    assert env["llvm_cpu"] == llvm.get_host_cpu_name()  # the target numba compiles for


def test_throughput_note_names_the_machine(tmp_path):
    (tmp_path / "bench").mkdir()
    doc = {"date": "2026-12-24", "code_version": "x", "cpu_count": 2, "rows": [],
           "environment": {"cpu": "AMD EPYC", "python": "3.11.7", "numpy": "2.4.6",
                           "numba": "0.68.1", "llvmlite": None}}
    (tmp_path / "bench" / "2026-12-24.json").write_text(json.dumps(doc))
    x = extra_throughput(tmp_path)
    assert x.notes[-1].startswith("Measured on cpu AMD EPYC, python 3.11.7, numpy 2.4.6, "
                                  "numba 0.68.1, 2 cores")
    assert "llvmlite" not in x.notes[-1]  # a version not found is left out
    doc.pop("environment")
    (tmp_path / "bench" / "2026-12-24.json").write_text(json.dumps(doc))
    assert len(extra_throughput(tmp_path).notes) == 1  # an older JSON: no such note


def test_a_second_bench_on_a_day_is_the_newest_and_keeps_the_first(tmp_path, monkeypatch):
    """Named by date alone, the afternoon's bench overwrote the morning's.
    Named to the second, both stay, and the report reads the later one
    (after an older date-only name of the same day too)."""
    import datetime as dt

    from psph_bench import bench

    (tmp_path / "bench").mkdir()
    (tmp_path / "bench" / "2026-12-24.json").write_text(json.dumps(
        {"date": "2026-12-24", "code_version": "old", "rows": []}))

    class Clock(dt.datetime):
        now_at = [dt.datetime(2026, 12, 24, 9, 30, 5), dt.datetime(2026, 12, 24, 15, 2, 0)]

        @classmethod
        def now(cls, tz=None):
            return cls.now_at.pop(0)

    monkeypatch.setattr(bench._dt, "datetime", Clock)
    monkeypatch.setattr(bench, "_subprocess", lambda *a, **k: {"error": "not measured"})
    for _ in range(2):
        assert bench.main(["--out", str(tmp_path / "bench"), "--cases", "sod1d",
                           "--schemes", "mpm", "--threads", "1", "--no-cold"]) == 0
    names = sorted(p.name for p in (tmp_path / "bench").glob("*.json"))
    assert names == ["2026-12-24.json", "2026-12-24T093005.json", "2026-12-24T150200.json"]
    doc = json.loads((tmp_path / "bench" / names[-1]).read_text())
    assert doc["date"] == "2026-12-24" and doc["time"] == "15:02:00"
    assert "2026-12-24T150200.json" in extra_throughput(tmp_path).title
