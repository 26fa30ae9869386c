"""The command line's conventions (issue 13): finished runs never crash the
summary, help and version, progress off a terminal, interrupts, where paths
and results resolve."""

from __future__ import annotations

import json
import math

import pytest

from psph_bench import cli as cli_mod
from psph_bench import config, runner
from psph_bench.progress import Progress
from tests.conftest import CONFIGS, REPO

SOD = str(CONFIGS / "sod.yaml")
TINY = ["--scheme", "mpm", "--set", "particles.n=60", "--quiet"]


# --- item 3: a finished run never crashes the CLI; undefined is n/a / null

@pytest.mark.parametrize("sets", [
    ["right.p=1.0", "t_end=0.05"],                      # a stationary contact: u is flat
    ["right.rho=1.0", "right.p=1.0", "t_end=0.05"],     # equal states: nothing happens
    ["t_end=1e-12"],                                    # one tiny step
], ids=["stationary-contact", "equal-states", "tiny-t_end"])
def test_finished_runs_print_undefined_metrics(cli, tmp_path, sets):
    args = ["run", SOD, *TINY, "--results", tmp_path]
    for s in sets:
        args += ["--set", s]
    for _ in range(2):  # the rerun reuses the finished run: the same summary
        res = cli(*args)
        assert res.exit_code == 0, res.output
        assert "Traceback" not in res.output
    assert "n/a" in res.output
    res = cli(*args, "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert out["metrics"]["r2_u"] is None
    assert "NaN" not in res.output and "Infinity" not in res.output


def test_fmt_undefined():
    assert cli_mod.fmt(None, ".3f") == "n/a"
    assert cli_mod.fmt(math.nan, ".3f") == "n/a"
    assert cli_mod.fmt(math.inf, ".3f") == "n/a"
    assert cli_mod.fmt(0.5, ".3f") == "0.500"
    s = {"config": "sod", "scheme": "mpm", "status": "stable", "status_reason": "",
         "n_particles": 1, "steps": 0, "wall_s": None, "compile_s": None,
         "metrics": {"l1_rho": None}, "order_parameter": {"initial": None}}
    assert "n/a" in cli_mod._format_summary(s)


# --- item 7: version, bare psph, help

def test_version_and_bare_help(cli):
    from psph_bench import __version__

    res = cli("--version")
    assert res.exit_code == 0 and __version__ in res.output
    res = cli()
    assert res.exit_code == 0 and "Commands" in res.output and "run" in res.output


@pytest.mark.parametrize("command", ["run", "sweep", "report", "exact", "list", "plot"])
def test_help_ends_with_an_example_and_exit_codes(cli, command):
    res = cli(command, "--help")
    assert res.exit_code == 0
    text = " ".join(res.output.split())
    assert f"Example: psph {command}" in text
    assert "Exit codes: 0" in text and "2 bad input" in text
    assert "<bool>" not in text and "list[str]" not in text


def test_option_metavars_and_neighbour_forms(cli):
    text = " ".join(cli("sweep", "--help").output.split())
    for form in ("A..B", "A..B:STEP", "A..B/N", "default"):
        assert form in text
    assert "--scheme NAME" in text and "--json / --no-json" in text
    text = " ".join(cli("run", "--help").output.split())
    assert "--set KEY=VALUE" in text and "--force / --no-force" in text


def test_list_offers_only_runnable_configs(cli):
    res = cli("list")
    assert res.exit_code == 0
    assert "configs/sod.yaml" in res.output and "configs/sweeps/neighbours.yaml" in res.output
    assert "defaults.yaml" not in res.output and "paper_values.yaml" not in res.output
    res = cli("list", "--keys")
    assert "psph.eta" in res.output and ">= 0" in res.output and "cullen_dehnen" in res.output


def test_progress_off_a_terminal_prints_start_and_end(capsys):
    with Progress("sod/mpm") as bar:
        bar.update(0.5)
        bar.update(1.0)
    err = capsys.readouterr().err
    assert "[sod/mpm] started" in err and "[sod/mpm] done at 100.0 %" in err
    with Progress("quiet", quiet=True) as bar:
        bar.update(1.0)
    assert capsys.readouterr().err == ""


def test_interrupted_run_says_what_was_kept(cli, tmp_path, monkeypatch):
    calls = []

    def fake_run_one(cfg, scheme, root, force=False, progress=None):
        calls.append(scheme)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return {"config": "sod", "scheme": scheme, "status": "stable", "status_reason": "",
                "n_particles": 1, "steps": 1, "wall_s": 0.1, "compile_s": 0.0,
                "run_dir": str(tmp_path / scheme)}

    monkeypatch.setattr(runner, "run_one", fake_run_one)
    res = cli("run", SOD, "--scheme", "mpm", "--scheme", "gsph", "--results", tmp_path,
              "--quiet")
    assert res.exit_code == 130
    assert "interrupted during sod/gsph" in res.output
    assert "kept the finished runs: sod/mpm" in res.output and "no DONE" in res.output


def test_interrupted_report_says_what_was_kept(cli, tmp_path, monkeypatch):
    """Ctrl-C during psph report --run-missing: exit 130 and one line (it was
    click's bare exit, no word of what was kept), nothing of the report written."""
    from psph_bench import report

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(report, "build_report", interrupted)
    res = cli("report", "--run-missing", "--results", tmp_path / "r", "--quiet")
    assert res.exit_code == 130, res.output
    assert "interrupted: finished runs are kept" in res.output
    assert "rerun the same command" in res.output and "Traceback" not in res.output
    assert not (tmp_path / "r" / "REPORT.md").exists()


def test_exact_plot_with_every_wave_past_the_domain(cli, tmp_path):
    """At t = 1e9 every wave is a billion widths out: the figure draws the
    uniform star state, no wave line or tag (a tag that far out overflowed
    matplotlib's text raster: a RuntimeError traceback); the infeasible run
    of that t_end plots the same way."""
    out = tmp_path / "late.png"
    res = cli("exact", SOD, "--set", "t_end=1e9", "--plot", out)
    assert res.exit_code == 0, res.output
    assert out.read_bytes().startswith(b"\x89PNG")
    res = cli("run", SOD, "--scheme", "mpm", "--set", "t_end=1e9", "--results", tmp_path / "r",
              "--json", "--quiet")
    run = json.loads(res.stdout.strip().splitlines()[-1])
    assert run["status"] == "infeasible"
    res = cli("plot", run["run_dir"], "--out", tmp_path / "run.png")
    assert res.exit_code == 0, res.output


# --- item 1: where paths and the results root resolve

def test_default_results_root_rule(tmp_path):
    assert runner.default_results_root(REPO) == REPO / "results"
    assert runner.default_results_root(REPO / "tests") == REPO / "results"
    assert runner.default_results_root(tmp_path) == tmp_path.resolve() / "results"


def test_results_root_is_not_created(tmp_path):
    root = runner.results_root(tmp_path / "a" / "b")
    assert root == tmp_path / "a" / "b" and not (tmp_path / "a").exists()


def test_relative_config_from_outside_the_repository(cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = cli("run", "configs/sod.yaml", "--results", tmp_path / "r")
    assert res.exit_code == 2
    assert "current directory" in res.output and str(CONFIGS / "sod.yaml") in res.output
    (tmp_path / "mine.yaml").write_text((CONFIGS / "sod.yaml").read_text())
    cfg = config.load("mine.yaml")  # relative to the current directory, as any CLI
    assert cfg["_name"] == "mine"


def test_report_missing_commands_carry_results(cli, tmp_path):
    new = tmp_path / "new"
    res = cli("report", "--results", new)
    assert res.exit_code == 2
    lines = [ln.strip() for ln in res.output.splitlines() if ln.strip().startswith("psph ")]
    assert lines and all(f"--results {new}" in ln for ln in lines)
    assert not new.exists()


def test_progress_lines_say_how_long_the_rest_takes(capsys, monkeypatch):
    """Off a terminal each line in between gives the time left at the rate
    since the first update (which carries the compile, so it is left out)."""
    from psph_bench import progress as progress_mod

    clock = iter([0.0, 100.0, 110.0, 120.0])
    monkeypatch.setattr(progress_mod.time, "perf_counter", lambda: next(clock))
    with Progress("tg/mpm", every_s=10.0) as bar:
        bar.update(1e-3)   # t = 100: the first step, after 100 s of compile
        bar.update(0.101)  # t = 110: 10 % in 10 s, so 90 % in 90 s
    err = capsys.readouterr().err
    # one update only: the whole elapsed time is the rate
    assert "[tg/mpm]   0.1 % (100 s, about 9.99e+04 s left at this rate)" in err, err
    assert "[tg/mpm]  10.1 % (110 s, about 89.9 s left at this rate)" in err, err
