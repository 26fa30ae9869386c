"""psph-bench: a benchmark suite for SPH schemes (MPM, GSPH, P-SPH)."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__version__ = "0.1.0"


def _numba_cache_dir() -> None:
    """Key numba's on-disk cache by the package's sources.

    Numba invalidates a cached function only when its own file changes, not
    when a function it calls from another module does (a changed Riemann
    solver would leave GSPH's cached force loop stale). One cache directory
    per source hash makes a stale compiled loop impossible. An explicit
    NUMBA_CACHE_DIR is respected.
    """
    if "NUMBA_CACHE_DIR" in os.environ:
        return
    pkg = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for f in sorted(pkg.rglob("*.py")):
        h.update(f.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    os.environ["NUMBA_CACHE_DIR"] = str(base / "psph-bench" / "numba" / h.hexdigest()[:12])


_numba_cache_dir()
