"""Order parameter, lattice floor and g(r) (docs/metrics.md, "Order parameter")."""

from __future__ import annotations

import numpy as np
import pytest

from psph_bench.analysis.order import (
    hex_spacing,
    hexagonal_lattice,
    lattice_floor,
    order_parameter,
    rdf,
)

SQRT3 = np.sqrt(3.0)
SETTLING_BOX = (1.0, 0.6)


def test_hex_spacing_matches_lattice_spacing():
    # nx x ny hexagonal lattice of spacing a fills nx a * ny a sqrt(3)/2 exactly.
    a, nx, ny = 0.3, 10, 8
    assert hex_spacing(nx * ny, nx * a * ny * a * SQRT3 / 2) == pytest.approx(a, rel=1e-14)


@pytest.mark.parametrize("nx, ny", [(8, 8), (12, 10), (35, 28)])
def test_perfect_hexagonal_lattice_gives_zero(nx, ny):
    a = 0.7
    box = (nx * a, ny * a * SQRT3 / 2)  # the unstretched lattice fits periodically
    x = hexagonal_lattice(nx, ny, box)
    assert x.shape == (nx * ny, 2)
    assert order_parameter(x, box) == pytest.approx(0.0, abs=1e-9)
    # A rigid shift (and positions outside the box) changes nothing.
    assert order_parameter(x + [-3.1 * box[0], 0.37], box) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("lam", [0.9, 1.1, 1.2])
def test_stretched_hexagonal_lattice_matches_hand_value(lam):
    # Hexagonal lattice of spacing a = 1 (nx = 12 per row, ny = 10 rows) in a box
    # stretched by lam along x: box = (lam nx, ny sqrt(3)/2).
    #   * density: A = lam nx ny sqrt(3)/2, so d_l = sqrt(2 A / (sqrt(3) N)) = sqrt(lam).
    #   * each site's 6 nearest neighbours: 2 in its row at distance lam, and 4 in
    #     the rows above and below at sqrt((lam/2)^2 + 3/4) (the next shell, two
    #     rows away at sqrt(3) or along the row at 2 lam, is farther for
    #     0.9 <= lam <= 1.2).
    #   * every neighbour relation is mutual, so s = 3 N pairs: N at lam and 2 N
    #     at the diagonal distance.
    #   => varsigma = 100 / (3 d_l) * (|d_l - lam| + 2 |d_l - sqrt(lam^2/4 + 3/4)|)
    # e.g. lam = 1.2: 100 * (0.104555 + 2 * 0.041880) / 3.286335 = 5.7303 %.
    nx, ny = 12, 10
    box = (lam * nx, ny * SQRT3 / 2)
    d_l = np.sqrt(lam)
    diag = np.sqrt(lam**2 / 4 + 0.75)
    expected = 100.0 / (3 * d_l) * (abs(d_l - lam) + 2 * abs(d_l - diag))
    got = order_parameter(hexagonal_lattice(nx, ny, box), box)
    assert got == pytest.approx(expected, rel=1e-10)
    if lam == 1.2:
        assert got == pytest.approx(5.7303, abs=1e-4)


def test_poisson_set_is_reproducible_and_disordered():
    def sample(seed):
        return np.random.default_rng(seed).uniform(0.0, 1.0, (980, 2)) * SETTLING_BOX

    first = order_parameter(sample(20240601), SETTLING_BOX)
    again = order_parameter(sample(20240601), SETTLING_BOX)
    other = order_parameter(sample(7), SETTLING_BOX)
    assert first == again
    assert first != other
    assert first > 20.0 and other > 20.0
    assert first == pytest.approx(31.0, abs=3.0)  # ~31 % for uniform random positions


def test_order_parameter_rejects_bad_input():
    with pytest.raises(ValueError):
        order_parameter(np.zeros((5, 2)), (1.0, 1.0))  # fewer than 7 particles
    with pytest.raises(ValueError):
        order_parameter(np.zeros((10, 3)), (1.0, 1.0))
    with pytest.raises(ValueError):
        order_parameter(np.zeros((10, 2)), (1.0, -1.0))


def test_hexagonal_lattice_requires_even_rows():
    with pytest.raises(ValueError):
        hexagonal_lattice(4, 5, (1.0, 1.0))


def test_lattice_floor_hexagonal_settling_box():
    # docs/metrics.md: about 4.6 % for 980 sites in the 5:3 box (35 sites per row, 28 rows).
    value, description = lattice_floor(980, SETTLING_BOX, family="hexagonal")
    assert value == pytest.approx(4.5787, abs=1e-3)
    assert "35 x 28" in description
    # Nothing in the family beats it (checked by brute force over the even row counts).
    for ny in (2, 4, 10, 14, 20, 28, 70, 98, 140, 196, 490, 980):
        nx = 980 // ny
        x = hexagonal_lattice(nx, ny, SETTLING_BOX)
        assert order_parameter(x, SETTLING_BOX) >= value - 1e-12


def test_lattice_floor_any_lattice_is_lower_in_settling_box():
    # Tilted lattices fit the periodic box far better than row-aligned ones.
    value, description = lattice_floor(980, SETTLING_BOX)
    hexagonal, _ = lattice_floor(980, SETTLING_BOX, family="hexagonal")
    assert 0.0 < value < hexagonal
    assert value == pytest.approx(0.4848, abs=1e-3)
    assert "980 sites" in description


def test_lattice_floor_zero_where_a_hexagonal_lattice_fits():
    nx, ny = 10, 8
    box = (nx * 1.0, ny * SQRT3 / 2)
    for family in ("any", "hexagonal"):
        value, _ = lattice_floor(nx * ny, box, family=family)
        assert value == pytest.approx(0.0, abs=1e-9)


def test_rdf_of_poisson_set_is_one_at_large_r():
    box = (1.0, 0.6)
    x = np.random.default_rng(3).uniform(0.0, 1.0, (4000, 2)) * box
    r, g = rdf(x, box, nbins=60)
    assert r.shape == g.shape == (60,)
    assert r[-1] < 0.3 and r[0] > 0
    far = g[r > 0.1]
    assert np.mean(far) == pytest.approx(1.0, abs=0.01)
    assert np.all(np.abs(far - 1.0) < 0.1)


def test_rdf_of_lattice_first_shell_is_six_neighbours_at_spacing():
    a, nx, ny = 1.0, 20, 20
    box = (nx * a, ny * a * SQRT3 / 2)
    n = nx * ny
    r, g = rdf(hexagonal_lattice(nx, ny, box), box, r_max=3.0, nbins=290)
    width = r[1] - r[0]
    first = np.flatnonzero(g)[0]
    assert abs(r[first] - a) <= width  # nothing closer than the lattice spacing
    # Coordination number up to between the first (a) and second (sqrt(3) a) shells.
    edges = np.append(r - width / 2, r[-1] + width / 2)
    shell = (n - 1) / (box[0] * box[1]) * np.pi * np.diff(edges**2)
    assert np.sum((g * shell)[r < 1.4 * a]) == pytest.approx(6.0, rel=1e-12)


def test_rdf_rejects_r_max_beyond_half_box():
    x = np.random.default_rng(0).uniform(0.0, 1.0, (50, 2))
    with pytest.raises(ValueError):
        rdf(x, (1.0, 1.0), r_max=0.6)
