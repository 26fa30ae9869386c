"""The README's commands work as printed.

The brief asks that every command the README shows works as printed after
``make test``. These tests read the README itself, so a command added to it
is checked without touching this file:

* every ``psph`` command in a code block is parsed by the real command line
  (click's parser: the subcommand, each option and each value's type), and
  every inline ``psph <subcommand> --option`` reference names a subcommand and
  options that exist, so a renamed option or subcommand fails here;
* the code blocks' commands then run as printed, through the installed
  ``psph`` script in a shell, from a scratch directory that holds a copy of
  ``configs/`` and ``tests/data/`` (relative paths resolve as they do in the
  repository, and outside the repository the results go to ``./results``,
  so nothing is written into the checkout). The few that take minutes run
  under ``make test-slow`` (``SLOW``), after what ``make report`` runs.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import click
import pytest
import typer

from psph_bench.cli import app

REPO = Path(__file__).resolve().parent.parent
README = REPO / "README.md"
PSPH = Path(sys.executable).parent / "psph"

# Commands the README shows that take minutes (measured on the 2-core CI machine):
# they run under `make test-slow`, the rest in `make test`.
SLOW = {
    "psph sweep configs/sweeps/neighbours.yaml": "Table 1's grid, dozens of settling runs",
    "psph report": "every default run the report lacks, in a scratch results root",
}


def _strip_comment(line: str) -> str:
    """A shell line without its trailing ``# ...`` comment (none of the README's
    commands has a ``#`` inside an argument)."""
    return re.sub(r"\s+#.*$", "", line).strip()


def code_blocks(text: str) -> list[list[str]]:
    """The README's indented code blocks (four spaces, after a blank line, outside
    fenced blocks), each as its lines without comments."""
    blocks: list[list[str]] = []
    current: list[str] = []
    fenced = False
    previous_blank = True
    for line in text.splitlines():
        if line.startswith("```"):
            fenced = not fenced
        if not fenced and line.startswith("    ") and (current or previous_blank):
            stripped = _strip_comment(line)
            if stripped:
                current.append(stripped)
        elif current and line.strip():
            blocks.append(current)
            current = []
        previous_blank = not line.strip()
    if current:
        blocks.append(current)
    return blocks


def shell_blocks() -> list[list[str]]:
    """The code blocks that hold a ``psph`` command (the set-up block, which
    holds only ``make`` and ``.``, is what ``make test`` itself runs)."""
    return [b for b in code_blocks(README.read_text()) if any("psph " in ln for ln in b)]


def inline_commands() -> list[str]:
    """``psph ...`` quoted inline in the README's prose: references to a subcommand
    or option (``psph sweep --scheduler``), a synopsis or a whole command."""
    return re.findall(r"`(psph [^`]+)`", README.read_text())


def block_commands() -> list[str]:
    return [ln for block in shell_blocks() for ln in block if ln.startswith("psph ")]


def test_the_readme_shows_commands():
    """The scanner finds the README's commands (so the tests below cannot pass empty)."""
    commands = block_commands()
    assert "psph list" in commands
    assert any(c.startswith("psph run configs/sod.yaml") for c in commands)
    assert any(ln.startswith("RUN=$(psph run") for b in shell_blocks() for ln in b)
    assert any(c.startswith("psph score") for c in inline_commands())


def test_code_blocks_found_on_a_sample():
    sample = (
        "Intro.\n\n    psph list   # a comment\n    psph run x.yaml\n\nText.\n\n"
        "```yaml\n    not: code\n```\n\n    make test\n"
    )
    assert code_blocks(sample) == [["psph list", "psph run x.yaml"], ["make test"]]


def _subcommand(command: str) -> tuple[click.Context, str, click.Command, list[str]]:
    """The real click subcommand a ``psph ...`` line names, with the group's
    context and the arguments after it. The README's commands put no option
    before the subcommand, so the group's own parsing (whose internals differ
    across click versions) is not needed."""
    group = typer.main.get_command(app)
    name, *rest = shlex.split(command)[1:]
    ctx = click.Context(group, info_name="psph")
    sub = group.get_command(ctx, name)
    assert sub is not None, f"{command!r}: no subcommand {name!r}"
    return ctx, name, sub, rest


@pytest.mark.parametrize("command", sorted(set(block_commands())))
def test_every_readme_command_parses(command):
    """Each subcommand and option the README's code blocks show exists and takes
    the value shown (parsed, invoking nothing). ``$RUN`` stands for a run
    directory, so any path parses in its place."""
    ctx, name, sub, rest = _subcommand(command.replace("$RUN", "results/runs/sod/mpm/0"))
    sub.make_context(name, rest, parent=ctx).close()


@pytest.mark.parametrize("command", sorted(set(inline_commands())))
def test_every_inline_reference_names_a_real_option(command):
    """The prose's ``psph <subcommand> --option`` references name a subcommand and
    options that exist (a reference need not carry the option's value)."""
    _, name, sub, rest = _subcommand(command)
    known = {opt for param in sub.params for opt in param.opts}
    for token in rest:
        option = token.strip("[]").split("=")[0]
        if option.startswith("--"):
            assert option in known, f"{command!r}: {name} has no {option}"


def test_slow_names_only_commands_the_readme_shows():
    """SLOW names only commands the README still shows: an entry gone stale (the
    README's slow command edited) would move that command into the fast test."""
    commands = set(block_commands())
    assert set(SLOW) <= commands, set(SLOW) - commands


@pytest.fixture
def scratch(tmp_path):
    """A directory laid out like the repository's root for relative paths."""
    shutil.copytree(REPO / "configs", tmp_path / "configs")
    shutil.copytree(REPO / "tests" / "data", tmp_path / "tests" / "data")
    return tmp_path


def _run_in_shell(lines: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PATH=f"{PSPH.parent}{os.pathsep}{os.environ['PATH']}")
    script = "set -euo pipefail\n" + "\n".join(lines) + "\n"
    return subprocess.run(
        ["bash", "-c", script], cwd=cwd, env=env, capture_output=True, text=True, timeout=1200
    )


def _lines_to_run(slow: bool) -> list[str]:
    lines = []
    for block in shell_blocks():
        for ln in block:
            if (ln in SLOW) == slow:
                lines.append(ln)
    return lines


def _check(result: subprocess.CompletedProcess, cwd: Path) -> None:
    assert result.returncode == 0, f"{result.stderr[-3000:]}\n{result.stdout[-2000:]}"
    assert "Traceback" not in result.stderr


def test_the_readme_commands_run_as_printed(scratch):
    """Every code-block command outside SLOW, in README order, in one shell
    (``RUN=...`` carries into the lines after it, as it would for the reader)."""
    assert PSPH.exists(), f"no psph script beside {sys.executable}: run `make install`"
    lines = _lines_to_run(slow=False)
    result = _run_in_shell(lines, scratch)
    _check(result, scratch)
    # the files the commands name were written, and nothing outside the scratch root
    for ln in lines:
        for target in re.findall(r"--(?:plot|out) (\S+)", ln):
            assert (scratch / target).is_file(), f"{ln!r} wrote no {target}"
    # every command writes under the one results root of the directory it runs in
    # (psph sweep once kept the repository's, while psph run and report used ./results)
    assert (scratch / "results" / "runs").is_dir()
    assert list((scratch / "results" / "sweeps").glob("*/index.csv"))


#: What the README's set-up line ``make report`` runs (the Makefile's recipe, checked
#: below), so the slow commands find the runs a reader's `psph report` would find.
MAKE_REPORT = "psph report --run-missing"


def test_make_report_runs_what_the_slow_test_runs_first():
    recipe = (REPO / "Makefile").read_text().split("\nreport:", 1)[1].split("\n\n", 1)[0]
    assert f"$(BIN)/{MAKE_REPORT}\n" in recipe + "\n"


@pytest.mark.slow
def test_the_readme_slow_commands_run_as_printed(scratch):
    """After the set-up's `make report` (run here into the scratch root), Table 1's
    sweep finds every run done and `psph report` renders from the runs on disk."""
    result = _run_in_shell([MAKE_REPORT, *_lines_to_run(slow=True)], scratch)
    _check(result, scratch)
    assert (scratch / "results" / "REPORT.md").is_file()
