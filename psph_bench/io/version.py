"""The code version and source hash every run, snapshot and summary records."""

from __future__ import annotations

import functools
import os
import subprocess
from importlib import metadata
from pathlib import Path

from psph_bench import sources_digest

_PACKAGE = "psph-bench"
_FALLBACK_VERSION = "0.1.0"
_PACKAGE_DIR = Path(__file__).resolve().parent.parent

# ---------------------------------------------------------------------------
# Code version
# ---------------------------------------------------------------------------


def package_version() -> str:
    try:
        return metadata.version(_PACKAGE)
    except metadata.PackageNotFoundError:
        return _FALLBACK_VERSION


def _git(*args: str) -> str | None:
    """Run a read-only git command in the package's directory; None on any failure."""
    env = dict(os.environ, GIT_OPTIONAL_LOCKS="0", LC_ALL="C")  # never take index.lock
    try:
        out = subprocess.run(
            ["git", "-C", str(_PACKAGE_DIR), *args],
            capture_output=True,
            text=True,
            timeout=10,
            env=env,
            check=True,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip()


@functools.lru_cache(maxsize=1)
def git_info() -> dict[str, str] | None:
    """Revision, dirty flag, branch and date of the checkout holding this package.

    None when git is unavailable, the package is not inside a git work tree of
    its own (an installed copy), or the repository has no commit yet.
    """
    top = _git("rev-parse", "--show-toplevel")
    if not top or Path(top).resolve() != _PACKAGE_DIR.parent:
        return None
    rev = _git("rev-parse", "--short", "HEAD")
    if not rev:
        return None
    # Dirty means the code or configs differ from the commit; regenerated
    # results/ (which a report run rewrites) do not make the code dirty.
    # ':(top)' roots the pathspecs at the work tree: git -C runs in
    # psph_bench/, where a plain "psph_bench" would match nothing.
    status = _git("status", "--porcelain", "--untracked-files=no", "--",
                  ":(top)psph_bench", ":(top)configs")
    return {
        "rev": rev,
        "dirty": "1" if status else "0",  # unknown status counts as clean
        "branch": _git("rev-parse", "--abbrev-ref", "HEAD") or "unknown",
        "date": _git("show", "-s", "--format=%ci", "HEAD") or "unknown",
    }


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """The code version, ``"<version>+g<short git rev>[-dirty]"``.

    ``-dirty`` marks uncommitted changes to tracked files.  Without git (or
    outside the project's checkout, or before its first commit) the plain
    package version from ``importlib.metadata`` is returned ("0.1.0" when the
    package is not installed).  Cached for the life of the process.

    Returns
    -------
    str
        For example ``"0.1.0+g1a2b3c4-dirty"`` or ``"0.1.0"``.
    """
    version = package_version()
    info = git_info()
    if info is None:
        return f"{version}+src{source_hash()}"
    suffix = "-dirty" if info["dirty"] == "1" else ""
    return f"{version}+g{info['rev']}{suffix}.src{source_hash()}"


@functools.lru_cache(maxsize=1)
def source_hash() -> str:
    """Short hash of what decides a run's numbers: the solver's sources and
    ``configs/defaults.yaml`` (:func:`psph_bench.solver_sources`).

    Run directories are keyed by it (not by the git revision), so any change
    to the solver, even uncommitted, gives new runs, while a commit that only
    touches the report, docs or tests reuses finished ones.
    """
    return sources_digest()[:10]


