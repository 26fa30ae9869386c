"""The package's imports go in layers, without cycles (docs/architecture.md).

Read from the source (AST), not by importing: every ``import`` of a
``psph_bench`` module, at module level or inside a function, is an edge of
the graph. A module may import from its own layer or a lower one; the graph
of modules has no cycle; an import inside a function must say why on its
line (``# lazy: <reason>``) or, where a whole module defers its imports for
one reason, in a module-level comment ``# lazy imports: <reason>``; most such
imports only dodged a cycle, which the layers make unnecessary.
"""

from __future__ import annotations

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parent.parent / "psph_bench"

#: Bottom to top. A module is placed by its longest matching prefix.
LAYERS: list[tuple[str, ...]] = [
    ("psph_bench.errors",),
    ("psph_bench.kernels", "psph_bench.eos", "psph_bench.exact", "psph_bench.boundaries",
     "psph_bench.dissipation", "psph_bench.viscosity", "psph_bench.io", "psph_bench.progress", "psph_bench.lattice",
     "psph_bench.resources"),
    ("psph_bench.neighbours", "psph_bench.density", "psph_bench.analysis"),
    ("psph_bench.integrators",),
    ("psph_bench.solver",),
    ("psph_bench.schemes",),
    ("psph_bench.cases",),
    ("psph_bench.config",),
    ("psph_bench.runner",),
    ("psph_bench.peers",),
    ("psph_bench.sweeps",),
    ("psph_bench.figures",),
    ("psph_bench.scene_figures",),
    ("psph_bench.report",),
    ("psph_bench.cli", "psph_bench.plot", "psph_bench.bench", "psph_bench.scene_cost"),
]


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _layer(module: str) -> int | None:
    best, best_len = None, -1
    for i, prefixes in enumerate(LAYERS):
        for p in prefixes:
            if (module == p or module.startswith(p + ".")) and len(p) > best_len:
                best, best_len = i, len(p)
    return best


def _imports(path: Path) -> list[tuple[str, int, bool, str]]:
    """(imported module, line, inside a function, source line) for psph_bench imports."""
    src = path.read_text()
    lines = src.splitlines()
    tree = ast.parse(src)
    inner: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for sub in ast.walk(node):
                if isinstance(sub, (ast.Import, ast.ImportFrom)):
                    inner.add(id(sub))
    me = _module_name(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            # `from psph_bench import config` imports the submodule config.
            names = [f"{mod}.{a.name}" if (PKG.parent / (mod + "." + a.name).replace(".", "/")).with_suffix(".py").exists()
                     or (PKG.parent / (mod + "." + a.name).replace(".", "/")).is_dir() else mod
                     for a in node.names]
        for name in names:
            if name == "psph_bench" or name.startswith("psph_bench."):
                out.append((name, node.lineno, id(node) in inner, lines[node.lineno - 1]))
    return out


MODULES = {_module_name(p): p for p in sorted(PKG.rglob("*.py"))}


def test_every_module_has_a_layer():
    missing = [m for m in MODULES if m != "psph_bench" and _layer(m) is None]
    assert not missing, f"place these modules in LAYERS: {missing}"


def test_every_layer_entry_names_a_module():
    """A stale prefix (a module since renamed or removed) would place nothing
    and hide that the table and docs/architecture.md have drifted."""
    stale = [p for layer in LAYERS for p in layer
             if not any(m == p or m.startswith(p + ".") for m in MODULES)]
    assert not stale, f"LAYERS names modules that do not exist: {stale}"


def test_no_import_from_a_higher_layer():
    bad = []
    for mod, path in MODULES.items():
        mine = _layer(mod)
        if mine is None:
            continue
        for target, line, _, _ in _imports(path):
            theirs = _layer(target)
            if theirs is not None and theirs > mine:
                bad.append(f"{path.relative_to(PKG.parent)}:{line} {mod} -> {target}")
    assert not bad, "upward imports:\n" + "\n".join(bad)


def test_no_cycles():
    graph = {m: set() for m in MODULES}
    for mod, path in MODULES.items():
        for target, _, _, _ in _imports(path):
            # a package's __init__ importing its own submodules is not a cycle
            if target in graph and target != mod and not target.startswith(mod + "."):
                graph[mod].add(target)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    cycles: list[list[str]] = []
    counter = [0]

    def strong(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in graph:
        if v not in index:
            strong(v)
    assert not cycles, f"import cycles: {cycles}"


def test_imports_inside_functions_say_why():
    silent = []
    for path in MODULES.values():
        if any(line.startswith("# lazy imports: ") for line in path.read_text().splitlines()):
            continue
        for _, line, inside, text in _imports(path):
            if inside and "# lazy:" not in text:
                entry = f"{path.relative_to(PKG.parent)}:{line} {text.strip()}"
                if entry not in silent:
                    silent.append(entry)
    assert not silent, ("imports inside functions need '# lazy: <reason>' on their line:\n"
                        + "\n".join(silent))


