"""What a run asks of the machine, checked before it starts.

A particle count the machine cannot hold is bad input like any other: a
Gresho run at ``particles.n=1e9`` used to be killed by the kernel's
out-of-memory killer minutes in, with no message (exit 137), and could take
other processes with it. :func:`check_memory` refuses such a run with exit 2
before anything is set up.

The estimate is a lower bound, so that no run that fits is refused: the
neighbour list alone holds at least ``n * N_ngb`` entries of an index, a
distance and a ``dim``-vector (8 bytes each), whatever the scheme and its
skin add on top (GSPH's sqrt(2) H support doubles it, the skin adds a fifth).

The paths a command will write are checked the same way
(:func:`check_tree`): a file where the results tree needs a folder (a
``runs`` file in the results root, say) refuses the command with exit 2
before it writes anything, where it used to be a traceback at the first
run directory, or a report half written.

A presentation module (``psph_bench.PRESENTATION``): it refuses runs but
never changes one's numbers, so it is not part of the run hash.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

from psph_bench.errors import ConfigError

#: Bytes per neighbour-list entry beyond its dx vector: the neighbour's index and r.
ENTRY_BYTES = 16


def physical_memory() -> int | None:
    """This machine's physical memory in bytes (None where the OS does not say)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None


def memory_floor(cfg: dict, scheme: str) -> int:
    """The least memory, in bytes, ``scheme``'s run of ``cfg`` takes: its neighbour list."""
    n = int(cfg["particles"]["n"])
    dim = int(cfg["dimension"])
    return int(n * float(cfg["neighbours"][scheme]) * (ENTRY_BYTES + 8 * dim))


def _size(b: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if b >= scale:
            return f"{b / scale:.3g} {unit}"
    return f"{b:.0f} bytes"


def check_memory(cfg: dict, schemes, source: str, memory: int | None = None) -> None:
    """Refuse (ConfigError: exit 2) a run whose neighbour list alone would not
    fit in this machine's memory (``memory``: bytes, default the machine's)."""
    memory = physical_memory() if memory is None else memory
    if not memory:
        return
    for s in schemes:
        need = memory_floor(cfg, s)
        if need > memory:
            raise ConfigError(source, "particles.n",
                              f"{cfg['particles']['n']} particles at {cfg['neighbours'][s]:g} "
                              f"neighbours ({s}) need at least {_size(need)} for the neighbour "
                              f"list alone, more than this machine's {_size(memory)} of memory")


def check_tree(root: Path, dirs: Iterable[Path] = (), files: Iterable[Path] = (),
               source: str = "--results") -> None:
    """Refuse (ConfigError: exit 2) writing the folders ``dirs`` and the files
    ``files`` under ``root`` where one of them, or a folder on the way to it
    from ``root``, exists as something else: a file where a folder goes, or
    a folder where a file goes.

    ``runner.results_root`` checks the root itself; this checks what lies
    below it, each folder once."""
    root = Path(root)
    seen: set[Path] = set()

    def folders(path: Path) -> None:
        for q in (path, *path.parents):
            if q in seen or q == root or root not in q.parents:
                return
            seen.add(q)
            if q.exists() and not q.is_dir():
                raise ConfigError(source, None, f"cannot write into '{path}': '{q}' is a "
                                  "file, not a directory")

    for d in dirs:
        folders(Path(d))
    for f in files:
        f = Path(f)
        if f.is_dir():
            raise ConfigError(source, None, f"cannot write '{f}': it is a directory")
        folders(f.parent)
