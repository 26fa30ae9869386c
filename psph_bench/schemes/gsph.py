"""Placeholder while the gsph scheme is being written (replaced by its module)."""

from psph_bench.errors import Infeasible

NAME = "gsph"
LABEL = "GSPH"
PAPER = ""
KAPPA = 1.0


def setup(cfg, sim):
    raise Infeasible("gsph not implemented yet")
