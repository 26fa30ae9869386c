"""``python -m psph_bench.peers``: run, time and score PySPH's examples (make peers)."""

import sys

from psph_bench.peers.driver import main

sys.exit(main())
