"""Other SPH codes beside the suite: reading and scoring their snapshots
(``psph score``) and running their own set-ups (``make peers``,
``python -m psph_bench.peers``).

* :mod:`psph_bench.peers.readers`: one ``Reader`` interface and the
  ``READERS`` registry (the suite's, SWIFT's and PySPH's files).
* :mod:`psph_bench.peers.score`: the case's metrics of a snapshot.
* :mod:`psph_bench.peers.codes`: the peer codes (``CODES``), how each is
  found, run and read.
* :mod:`psph_bench.peers.driver`: ``make peers``' runs of those codes and
  their scores; :func:`results` reads what they left for the report.
* :mod:`psph_bench.peers.paired`: the paired timings beside PySPH (Sod
  and Kelvin--Helmholtz 200^2); :func:`throughput`, :func:`throughput_2d`
  read them back.
"""

from __future__ import annotations

from psph_bench.peers.driver import results
from psph_bench.peers.paired import throughput, throughput_2d

__all__ = ["results", "throughput", "throughput_2d"]
