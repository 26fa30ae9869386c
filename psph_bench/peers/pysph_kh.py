"""PySPH 1.0b2's Kelvin--Helmholtz example at a resolution of our choosing,
or with another start in its periodic unit box.

    python pysph_kh.py --nx 100 [PySPH's own options: --scheme mpm -d DIR ...]
    python pysph_kh.py --ic ic.npz [PySPH's own options]

PySPH ships ``pysph.examples.gas_dynamics.kelvin_helmholtz_instability`` at
200^2 only (its ``initialize`` fixes ``nx``); issue #15's growth-rate anchors
are at 100^2. With ``--nx`` this is that example with ``nx`` (and the
spacing it sets) taken from the option. With ``--ic`` its particles are
replaced by the start in the npz (x, y, u, v, rho, p, e, m, h: the suite's
own start of a periodic scene, Gresho's, written by ``make peers``), which
PySPH does not ship. Everything else (the periodic unit box, the schemes and
their constants, the time steps, the output) is the example's. It is run by
PySPH's interpreter (``make peers``), not imported by the suite.
"""

import argparse
import sys

import numpy
from pysph.base.utils import get_particle_array as gpa
from pysph.examples.gas_dynamics import kelvin_helmholtz_instability as kh


def main() -> None:
    ap = argparse.ArgumentParser(add_help=False)
    ap.add_argument("--nx", type=int)
    ap.add_argument("--ic")
    ours, rest = ap.parse_known_args()
    if (ours.nx is None) == (ours.ic is None):
        sys.exit("pysph_kh.py: give one of --nx N and --ic FILE")
    sys.argv = [sys.argv[0], *rest]  # PySPH's Application parses the rest

    class KH(kh.KHInstability):
        def initialize(self):
            super().initialize()
            if ours.nx is not None:
                self.nx = ours.nx
                self.dx = (kh.xmax - kh.xmin) / self.nx
                self.dy = self.dx

        def create_particles(self):
            if ours.ic is None:
                return super().create_particles()
            d = numpy.load(ours.ic)
            fluid = gpa(name="fluid", **{k: d[k] for k in ("x", "y", "u", "v", "rho", "p",
                                                           "e", "m", "h")}, h0=d["h"])
            self.scheme.setup_properties([fluid])
            return [fluid]

    KH().run()


if __name__ == "__main__":
    main()
