"""Placeholder while the psph scheme is being written (replaced by its module)."""

from psph_bench.errors import Infeasible

NAME = "psph"
LABEL = "P-SPH"
PAPER = ""
KAPPA = 1.0


def setup(cfg, sim):
    raise Infeasible("psph not implemented yet")
