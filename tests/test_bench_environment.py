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
