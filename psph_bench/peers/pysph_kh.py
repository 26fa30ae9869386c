"""PySPH 1.0b2's Kelvin--Helmholtz example at a resolution of our choosing.

    python pysph_kh.py --nx 100 [PySPH's own options: --scheme mpm -d DIR ...]

PySPH ships ``pysph.examples.gas_dynamics.kelvin_helmholtz_instability`` at
200^2 only (its ``initialize`` fixes ``nx``); issue #15's growth-rate anchors
are at 100^2. This script is that example with ``nx`` (and the spacing it
sets) taken from ``--nx``; everything else (McNally et al.'s set-up, the
schemes, their constants and time steps, the output) is the example's. It
is run by PySPH's interpreter (``make peers``), not imported by the suite.
"""

import argparse
import sys

from pysph.examples.gas_dynamics import kelvin_helmholtz_instability as kh


def main() -> None:
    ap = argparse.ArgumentParser(add_help=False)
    ap.add_argument("--nx", type=int, required=True)
    ours, rest = ap.parse_known_args()
    sys.argv = [sys.argv[0], *rest]  # PySPH's Application parses the rest

    class KH(kh.KHInstability):
        def initialize(self):
            super().initialize()
            self.nx = ours.nx
            self.dx = (kh.xmax - kh.xmin) / self.nx
            self.dy = self.dx

    KH().run()


if __name__ == "__main__":
    main()
