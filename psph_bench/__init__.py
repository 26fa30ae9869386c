"""psph-bench: a benchmark suite for SPH schemes (MPM, GSPH, P-SPH)."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__version__ = "0.1.0"

_PKG = Path(__file__).resolve().parent
# Modules and packages (top level of psph_bench) that present numbers but never
# change them: editing them neither invalidates finished runs nor the compiled cache.
PRESENTATION = {"report", "sweeps", "peers", "figures.py", "scene_figures.py", "cli.py", "bench.py", "progress.py",
                "scene_cost.py", "plot.py", "resources.py", "__init__.py"}


def solver_sources() -> list[Path]:
    """The files whose content decides a run's numbers (sorted)."""
    files = [f for f in sorted(_PKG.rglob("*.py"))
             if f.relative_to(_PKG).parts[0] not in PRESENTATION]
    defaults = _PKG.parent / "configs" / "defaults.yaml"
    return files + ([defaults] if defaults.exists() else [])


def sources_digest() -> str:
    h = hashlib.sha256()
    for f in solver_sources():
        h.update(str(f.relative_to(_PKG.parent)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def _numba_cache_dir() -> None:
    """Key numba's on-disk cache by the solver's sources.

    Numba invalidates a cached function only when its own file changes, not
    when a function it calls from another module does (a changed Riemann
    solver would leave GSPH's cached force loop stale). One cache directory
    per source hash makes a stale compiled loop impossible. An explicit
    NUMBA_CACHE_DIR is respected.
    """
    if "NUMBA_CACHE_DIR" in os.environ:
        return
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    os.environ["NUMBA_CACHE_DIR"] = str(base / "psph-bench" / "numba" / sources_digest()[:12])


_numba_cache_dir()
