"""Other SPH codes beside the suite: reading and scoring their snapshots
(``psph score``) and running PySPH's own examples (``make peers``,
``python -m psph_bench.peers``).

* :mod:`psph_bench.peers.readers`: one ``Reader`` interface and the
  ``READERS`` registry (the suite's, SWIFT's and PySPH's files).
* :mod:`psph_bench.peers.score`: the case's metrics of a snapshot.
* :mod:`psph_bench.peers.driver`: the PySPH runs and the throughput pairs;
  :func:`results` reads what they left for the report.
"""

from __future__ import annotations

from psph_bench.peers.driver import results, throughput, throughput_2d

__all__ = ["results", "throughput", "throughput_2d"]
