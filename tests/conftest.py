"""Shared test helpers: a CLI runner and tiny, fast case configurations."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

REPO = Path(__file__).resolve().parent.parent
CONFIGS = REPO / "configs"


@pytest.fixture
def cli():
    from psph_bench.cli import app

    runner = CliRunner()

    def invoke(*args):
        return runner.invoke(app, [str(a) for a in args])

    return invoke


@pytest.fixture
def write_yaml(tmp_path):
    def write(text: str, name: str = "case.yaml") -> Path:
        p = tmp_path / name
        p.write_text(text)
        return p

    return write
