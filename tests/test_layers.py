"""Imports in layers (issue 14, item 4): private names, the lower layers, the runner's hooks.

Read from the AST, so nothing is imported to check it.
"""

from __future__ import annotations

import ast

import pytest

from tests.conftest import REPO

PKG = REPO / "psph_bench"
#: The 2D scenes of issue #15 and their shared module.
SCENE_CASES = ["cases/scene_box.py", "cases/gresho.py", "cases/square.py",
               "cases/kelvin_helmholtz.py", "cases/sedov.py", "cases/noh.py"]


def _imports(path):
    """(module imported, names, inside a function?) for every import of psph_bench."""
    tree = ast.parse(path.read_text())
    out = []

    def visit(node, in_fn):
        for child in ast.iter_child_nodes(node):
            fn = in_fn or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
            if isinstance(child, ast.ImportFrom) and (child.module or "").startswith("psph_bench"):
                out.append((child.module, [a.name for a in child.names], fn))
            elif isinstance(child, ast.Import):
                out.extend((a.name, [], fn) for a in child.names if a.name.startswith("psph_bench"))
            visit(child, fn)

    visit(tree, False)
    return out


ALL = sorted(p.relative_to(PKG).as_posix() for p in PKG.rglob("*.py"))


@pytest.mark.parametrize("name", ALL)
def test_no_private_name_imported_across_modules(name):
    for module, names, _ in _imports(PKG / name):
        private = [n for n in names if n.startswith("_") and n != "__version__"]
        assert not private, f"{name} imports {private} from {module}"


@pytest.mark.parametrize("name", ["cases/__init__.py", "cases/shock_tube.py",
                                  "cases/settling.py", "schemes/__init__.py", "exact/riemann.py",
                                  *SCENE_CASES])
def test_lower_layers_do_not_import_config_or_runner(name):
    for module, names, _ in _imports(PKG / name):
        assert module not in ("psph_bench.config", "psph_bench.runner", "psph_bench.cli")
        assert not (module == "psph_bench" and {"config", "runner", "cli"} & set(names))


@pytest.mark.parametrize("name", ["cases/shock_tube.py", "cases/settling.py", "runner.py",
                                  "schemes/__init__.py", "io/__init__.py", "io/atomic.py",
                                  "io/snapshots.py", "io/version.py", *SCENE_CASES])
def test_no_imports_inside_functions(name):
    inside = [m for m, _, fn in _imports(PKG / name) if fn]
    assert not inside, f"{name} imports {inside} inside functions"


def test_runner_knows_no_case_by_name():
    from psph_bench.cases import CASES

    text = (PKG / "runner.py").read_text()
    for name in CASES:
        assert f'"{name}"' not in text and f"'{name}'" not in text, name


def test_the_two_riemann_modules_say_which_is_which():
    from psph_bench.cases import CASES, shock_tube
    from psph_bench.exact import riemann

    assert CASES["riemann"] is shock_tube and hasattr(riemann, "solve")
    assert not (PKG / "riemann.py").exists() and not (PKG / "cases" / "riemann.py").exists()
