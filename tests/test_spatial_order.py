"""Spatial numbering of random set-ups: a permutation that keeps every particle."""

from __future__ import annotations

import numpy as np

from psph_bench import config
from psph_bench.cases import settling
from psph_bench.neighbours import spatial_order
from tests.conftest import CONFIGS


def test_spatial_order_is_a_row_major_cell_permutation():
    rng = np.random.default_rng(4)
    box = np.array([1.0, 0.6])
    x = rng.random((500, 2)) * box
    o = spatial_order(x, np.zeros(2), box, 0.1)
    assert np.array_equal(np.sort(o), np.arange(500))
    c = np.floor(x[o] / (box / np.floor(box / 0.1))).astype(int)
    key = c[:, 1] * 10 + c[:, 0]
    assert np.all(np.diff(key) >= 0)  # cells row-major, last axis slowest
    same = key[1:] == key[:-1]
    assert np.all(np.diff(o)[same] > 0)  # the draw order kept inside a cell


def test_settling_setup_is_the_random_draw_renumbered():
    cfg = config.load(CONFIGS / "settling.yaml", ["particles.n=300"])
    p = settling.setup(cfg, "mpm")
    raw = settling.raw_positions(cfg)
    np.testing.assert_array_equal(p.x, raw[p.ids])  # ParticleIDs = index in the draw
    assert np.array_equal(np.sort(p.ids), np.arange(300))


def test_numbering_does_not_depend_on_the_scheme():
    cfg = config.load(CONFIGS / "settling.yaml", ["particles.n=300"])
    a, b = settling.setup(cfg, "mpm"), settling.setup(cfg, "gsph")
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.ids, b.ids)
