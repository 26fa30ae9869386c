"""Every ``*.md`` file the code or the documentation cites exists in the repository.

Scanned: the docstrings and comments of every ``.py`` file under
``psph_bench/`` and ``tests/``, and the text and relative links of
``README.md`` and ``docs/*.md``. A reference resolves when the file exists
relative to the repository root, to the citing file's directory, or to the
committed results root ``results/`` (where ``REPORT.md`` and the tables
live). Markdown links resolve as a renderer reads them: relative to the
file that holds them.
"""

from __future__ import annotations

import ast
import io
import re
import tokenize
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


#: A path ending in .md: segments of word characters, dots and dashes.
REF = re.compile(r"(?<![\w./-])((?:[\w.-]+/)*[\w.-]*\w\.md)\b")
URL = re.compile(r"\b\w+://\S+")
LINK = re.compile(r"\]\(([^)\s]+)\)")


def references(text: str, first_line: int = 1) -> list[tuple[int, str]]:
    """(line, path) of every ``*.md`` path cited in ``text`` (URLs left out)."""
    text = URL.sub(lambda m: " " * len(m.group()), text)
    return [(first_line + text.count("\n", 0, m.start()), m.group(1)) for m in REF.finditer(text)]


def python_texts(source: str) -> list[tuple[int, str]]:
    """(line, text) of every comment and docstring-like string of a Python source."""
    out = []
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            out.append((tok.start[0], tok.string))
    for node in ast.walk(ast.parse(source)):
        if (isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)
                and isinstance(node.value.value, str)):
            out.append((node.lineno, node.value.value))
    return out


def resolves(ref: str, citing: Path) -> bool:
    return any((base / ref).is_file() for base in (ROOT, citing.parent, ROOT / "results"))


def _rel(p: Path) -> str:
    return p.relative_to(ROOT).as_posix()


def python_files() -> list[Path]:
    files = sorted((ROOT / "psph_bench").rglob("*.py")) + sorted((ROOT / "tests").rglob("*.py"))
    return files


def markdown_files() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def test_the_scanner_finds_references_in_comments_and_docstrings():
    src = ('"""See docs/schemes.md."""\n'
           "x = 'not-a-docstring.md'\n"
           "def f():\n"
           '    """As metrics.md says (https://example.org/README.md)."""\n'
           "    return 1  # outputs.md, \"Sweeps\"\n")
    found = sorted(hit for line, text in python_texts(src) for hit in references(text, line))
    assert found == [(1, "docs/schemes.md"), (4, "metrics.md"), (5, "outputs.md")]


def test_docs_exist():
    for name in ("schemes", "metrics", "outputs", "cli", "architecture"):
        assert (ROOT / "docs" / f"{name}.md").is_file(), name


def test_every_python_reference_resolves():
    missing = []
    for f in python_files():
        for line, text in python_texts(f.read_text(encoding="utf-8")):
            missing += [f"{_rel(f)}:{n}: {ref}" for n, ref in references(text, line)
                        if not resolves(ref, f)]
    missing.sort(key=lambda s: (s.split(":")[0], int(s.split(":")[1])))
    assert not missing, (f"{len(missing)} references to files the repository does not have:\n"
                         + "\n".join(missing))


@pytest.mark.parametrize("md", markdown_files(), ids=_rel)
def test_every_markdown_reference_resolves(md: Path):
    text = md.read_text(encoding="utf-8")
    missing = []
    for n, line in enumerate(text.splitlines(), 1):
        for target in LINK.findall(line):
            if re.match(r"\w+:|#", target):  # URLs, mail, anchors
                continue
            path = target.split("#", 1)[0]
            if path and not (md.parent / path).exists():
                missing.append(f"{_rel(md)}:{n}: link {target}")
        missing += [f"{_rel(md)}:{n}: {ref}" for _, ref in references(line) if not resolves(ref, md)]
    assert not missing, "references to files the repository does not have:\n" + "\n".join(missing)
