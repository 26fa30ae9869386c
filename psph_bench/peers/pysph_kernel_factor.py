"""PySPH 1.0b2's MPM (its ``GasDScheme``) at another kernel_factor than its
example sets, through ``pysph_example.py``.

    python pysph_kernel_factor.py --kernel-factor K [pysph_example.py's arguments ...]

PySPH's MPM takes h = K (m/rho)^(1/d) and its Gaussian reaches 3h, so K
sets its neighbour count (2D: pi (3K)^2, 40.7 at the KH example's K = 1.2).
The examples fix K in their own ``configure_scheme`` and offer no option
for it; this script makes every ``GasDScheme.configure(kernel_factor=...)``
use K instead, then runs ``pysph_example.py`` with the remaining arguments.
Nothing else changes. It is kept apart from ``pysph_example.py`` so that
the runs that do not need it keep their cached results (their spec holds
that script's digest). Run by PySPH's interpreter (``make peers``), never
imported by the suite.
"""

import argparse
import runpy
import sys
from pathlib import Path

from pysph.sph.scheme import GasDScheme


def main() -> None:
    ap = argparse.ArgumentParser(add_help=False)
    ap.add_argument("--kernel-factor", type=float, required=True)
    ours, rest = ap.parse_known_args()
    configure = GasDScheme.configure

    def at_our_factor(self, **kw):
        if "kernel_factor" in kw:
            kw["kernel_factor"] = ours.kernel_factor
        return configure(self, **kw)

    GasDScheme.configure = at_our_factor
    example = Path(__file__).with_name("pysph_example.py")
    sys.argv = [str(example), *rest]
    runpy.run_path(str(example), run_name="__main__")


if __name__ == "__main__":
    main()
