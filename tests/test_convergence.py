"""Slow: L1(rho) on Sod falls with resolution at a fitted rate >= 0.7."""

from __future__ import annotations

import numpy as np
import pytest

from psph_bench import config
from psph_bench.cases import shock_tube as riemann
from psph_bench.schemes import SCHEMES
from psph_bench.solver import Simulation
from tests.conftest import CONFIGS


@pytest.mark.slow
@pytest.mark.parametrize("scheme", ["mpm", "gsph"])
def test_sod_convergence_rate(scheme):
    ns = [180, 360, 720, 1440]
    errs = []
    for n in ns:
        cfg = config.load(CONFIGS / "sod.yaml", [f"particles.n={n}"])
        sim = Simulation(cfg, SCHEMES[scheme], riemann.setup(cfg, scheme))
        sim.run(cfg["t_end"], [0.0, cfg["t_end"]], lambda s: None)
        x = sim.x[:, 0]
        rho = riemann.exact(cfg).sample(x, cfg["t_end"], cfg["x0"])[0]
        w = (x > -0.4) & (x < 0.4)
        errs.append(float(np.mean(np.abs(sim.rho[w] - rho[w]))))
    rate = -np.polyfit(np.log(ns), np.log(errs), 1)[0]
    assert rate >= 0.7, (rate, errs)
