"""One of PySPH 1.0b2's periodic gas-dynamics examples at a resolution of
our choosing, or with the suite's start in its periodic unit box.

    python pysph_example.py --example MODULE --nx 100 [PySPH's own options ...]
    python pysph_example.py --example MODULE --ic ic.npz [PySPH's own options ...]

MODULE is the example (``pysph.examples.gas_dynamics.kelvin_helmholtz_instability``
or ``...hydrostatic_box``; both set ``nx`` in their ``initialize`` and fill
the periodic unit box). PySPH ships its KH example at 200^2 only, and issue
#15's growth-rate anchors are at 100^2: ``--nx`` sets ``nx`` and the spacing
it gives. ``--ic`` replaces the example's particles with the start in the
npz (x, y, u, v, rho, p, e, m, h and gamma: the suite's own start of a
periodic scene PySPH does not ship, Gresho's or the pressure-equilibrium
square's, written by ``make peers``), and runs the example's schemes with
the start's gamma. Everything else (the box, the schemes and their
constants, the time steps, the output) is the example's. It is run by
PySPH's interpreter (``make peers``), never imported by the suite.
"""

import argparse
import importlib
import sys

import numpy
from pysph.base.utils import get_particle_array as gpa
from pysph.solver.application import Application


def main() -> None:
    ap = argparse.ArgumentParser(add_help=False)
    ap.add_argument("--example", required=True)
    ap.add_argument("--nx", type=int)
    ap.add_argument("--ic")
    ours, rest = ap.parse_known_args()
    if (ours.nx is None) == (ours.ic is None):
        sys.exit("pysph_example.py: give one of --nx N and --ic FILE")
    sys.argv = [sys.argv[0], *rest]  # PySPH's Application parses the rest
    mod = importlib.import_module(ours.example)
    (app_class,) = [v for v in vars(mod).values() if isinstance(v, type)
                    and issubclass(v, Application) and v.__module__ == mod.__name__]
    ic = numpy.load(ours.ic) if ours.ic else None
    if ic is not None and hasattr(mod, "gamma"):
        mod.gamma = float(ic["gamma"])  # the KH example's schemes read its module's gamma

    class Example(app_class):
        def initialize(self):
            super().initialize()
            if ours.nx is not None:
                self.nx = ours.nx
                self.dx = 1.0 / self.nx  # the unit box
                self.dy = self.dx
            if ic is not None and hasattr(self, "gamma"):
                self.gamma = float(ic["gamma"])  # the hydrostatic box's read its own

        def create_particles(self):
            if ic is None:
                return super().create_particles()
            fluid = gpa(name="fluid", **{k: ic[k] for k in ("x", "y", "u", "v", "rho", "p",
                                                            "e", "m", "h")}, h0=ic["h"])
            self.scheme.setup_properties([fluid])
            return [fluid]

    Example().run()


if __name__ == "__main__":
    main()
