"""Files: snapshots (SWIFT's HDF5 layout, :mod:`.snapshots`, the only module
of the suite's own runs that imports h5py; ``peers/`` reads other codes'
HDF5 with it too), atomic writes (:mod:`.atomic`) and the code version and
source hash that every output records (:mod:`.version`)."""

from __future__ import annotations

from psph_bench.io.atomic import atomic_path, atomic_write_bytes, atomic_write_text
from psph_bench.io.snapshots import (
    UNITS_NOTE,
    flatten,
    read_snapshot,
    snapshot_name,
    write_snapshot,
)
from psph_bench.io.version import code_version, source_hash

__all__ = [
    "UNITS_NOTE",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_text",
    "code_version",
    "flatten",
    "read_snapshot",
    "snapshot_name",
    "source_hash",
    "write_snapshot",
]
