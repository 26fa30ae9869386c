"""One of PySPH 1.0b2's examples, solved as it ships, without its post-processing.

    python pysph_solve_only.py --example MODULE [the example's own options ...]

Some examples (``pysph.examples.taylor_green``) post-process their output
with matplotlib after the run, and fail where it is not installed (PySPH's
environment has none: ``make peers`` installs PySPH and h5py only); the
suite scores the output itself, so this runs the example's Application and
stops when its solver does. Run by PySPH's interpreter, never imported.
"""

import argparse
import importlib
import sys

from pysph.solver.application import Application


def main() -> None:
    ap = argparse.ArgumentParser(add_help=False)
    ap.add_argument("--example", required=True)
    ours, rest = ap.parse_known_args()
    sys.argv = [sys.argv[0], *rest]  # the example's Application parses the rest
    mod = importlib.import_module(ours.example)
    (app_class,) = [v for v in vars(mod).values() if isinstance(v, type)
                    and issubclass(v, Application) and v.__module__ == mod.__name__]
    app_class().run()


if __name__ == "__main__":
    main()
