"""The riemann case's start: equal-mass particles on exact lattices."""

from __future__ import annotations

import math

import numpy as np
import pytest

from psph_bench import config
from psph_bench.cases import shock_tube as riemann
from tests.conftest import CONFIGS


@pytest.mark.parametrize("preset, n_left", [("sod.yaml", 640), ("blast.yaml", 200)])
def test_sharp_jump_gives_two_exact_lattices(preset, n_left):
    """Each side a lattice of spacing m/rho, half a spacing from x0 and its wall."""
    cfg = config.load(CONFIGS / preset)
    p = riemann.setup(cfg, "mpm")
    x = p.x[:, 0]
    (rl, _, _), (rr, _, _) = riemann.states(cfg)
    lo, hi = cfg["domain"]
    m = p.m[0]
    assert m == pytest.approx((rl * (cfg["x0"] - lo) + rr * (hi - cfg["x0"])) / x.size, rel=1e-15)
    assert p.info["n_left"] == n_left
    k = np.arange(x.size)
    ref = np.where(k < n_left, lo + (k + 0.5) * m / rl, cfg["x0"] + (k - n_left + 0.5) * m / rr)
    np.testing.assert_allclose(x, ref, rtol=0, atol=1e-15)


def test_smooth_jump_carries_the_exact_mass():
    """tanh blend: total mass = the blend's integral in closed form; order kept."""
    cfg = config.load(CONFIGS / "sod.yaml", ["smooth=2.0", "x0=0.1"])  # off-centre: M depends on w
    p = riemann.setup(cfg, "mpm")
    (rl, _, _), (rr, _, _) = riemann.states(cfg)
    lo, hi, x0 = *cfg["domain"], cfg["x0"]
    w = 2.0 * (rl * (x0 - lo) + rr * (hi - x0)) / cfg["particles"]["n"] / rl  # profile()'s width
    M = rr * (hi - lo) + 0.5 * (rl - rr) * (
        (hi - lo) - w * math.log(math.cosh((hi - x0) / w) / math.cosh((lo - x0) / w)))
    assert p.m.sum() == pytest.approx(M, rel=1e-9)
    assert np.all(np.diff(p.x[:, 0]) > 0)
