"""Kernel units: normalisation, moments, derivatives, support, gamma, lattice bias."""

from __future__ import annotations

import math
from fractions import Fraction as F

import numpy as np
import pytest
from scipy.integrate import quad

from psph_bench import kernels as K

DIMS = (1, 2, 3)
KIDS = (K.WENDLAND_C4, K.CUBIC_SPLINE)  # the polynomial kernels (exact references below)
ALL_KIDS = (*KIDS, K.GAUSSIAN)
SURFACE = (0.0, 2.0, 2.0 * math.pi, 4.0 * math.pi)  # area of the unit sphere S_{d-1}


# --- exact polynomial reference (Fractions), independent of kernels.py -------


def _pmul(a, b):
    out = [F(0)] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            out[i + j] += x * y
    return out


def _ppow(a, n):
    out = [F(1)]
    for _ in range(n):
        out = _pmul(out, a)
    return out


def _pint(a, lo, hi):
    """Exact integral of sum a_k q^k over [lo, hi]."""
    return sum(c * (F(hi) ** (k + 1) - F(lo) ** (k + 1)) / (k + 1) for k, c in enumerate(a))


def _shift(a, n):
    """Multiply by q^n."""
    return [F(0)] * n + list(a)


ONE_MINUS_Q = [F(1), F(-1)]
# Pieces (polynomial coefficients, q_lo, q_hi) of f(q), from the published forms.
PIECES = {
    (0, 1): [(_pmul(_ppow(ONE_MINUS_Q, 5), [F(1), F(5), F(8)]), 0, 1)],
    (0, 2): [(_pmul(_ppow(ONE_MINUS_Q, 6), [F(1), F(6), F(35, 3)]), 0, 1)],
    (1, 1): [
        ([F(1), F(0), F(-6), F(6)], 0, F(1, 2)),
        (_pmul([F(2)], _ppow(ONE_MINUS_Q, 3)), F(1, 2), 1),
    ],
}
PIECES[(0, 3)] = PIECES[(0, 2)]
PIECES[(1, 2)] = PIECES[(1, 3)] = PIECES[(1, 1)]
# S_d * sigma_d is rational for every kernel here (the pi cancels).
S_SIGMA = {
    (0, 1): F(2) * F(3, 2),
    (0, 2): F(18),  # 2 pi * 9/pi
    (0, 3): F(495, 8),  # 4 pi * 495/(32 pi)
    (1, 1): F(2) * F(4, 3),
    (1, 2): F(80, 7),  # 2 pi * 40/(7 pi)
    (1, 3): F(32),  # 4 pi * 8/pi
}


def _radial_moment_exact(kid, dim, k):
    """int r^k W d^d r for H = 1, exactly: S_d sigma_d int q^(d-1+k) f(q) dq."""
    return S_SIGMA[(kid, dim)] * sum(
        _pint(_shift(p, dim - 1 + k), lo, hi) for p, lo, hi in PIECES[(kid, dim)]
    )


def _radial_moment_quad(kid, dim, k):
    val, err = quad(
        lambda q: SURFACE[dim] * q ** (dim - 1 + k) * K.w_q(q, dim, kid),
        0.0,
        1.0,
        points=[0.5],
        epsabs=1e-15,
        epsrel=1e-13,
        limit=200,
    )
    return val


# --- normalisation and moments ------------------------------------------------


@pytest.mark.parametrize("kid", KIDS)
@pytest.mark.parametrize("dim", DIMS)
def test_normalisation_exact_and_quadrature(kid, dim):
    assert _radial_moment_exact(kid, dim, 0) == 1  # the published constants, exactly
    assert _radial_moment_quad(kid, dim, 0) == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("kid", KIDS)
@pytest.mark.parametrize("dim", DIMS)
def test_second_moment(kid, dim):
    exact = float(_radial_moment_exact(kid, dim, 2))
    assert _radial_moment_quad(kid, dim, 2) == pytest.approx(exact, rel=1e-11)


@pytest.mark.parametrize("kid", ALL_KIDS)
@pytest.mark.parametrize("dim", DIMS)
def test_python_W_matches_w_q_and_scales(kid, dim):
    r = np.linspace(0.0, 1.3, 27)
    for H in (0.37, 2.5):
        expect = np.array([K.w_q(v / H, dim, kid) for v in r]) / H**dim
        np.testing.assert_allclose(K.W(r, H, dim, kid), expect, rtol=1e-15, atol=0)
        dexp = np.array([K.dw_q(v / H, dim, kid) for v in r]) / H ** (dim + 1)
        np.testing.assert_allclose(K.dWdr(r, H, dim, kid), dexp, rtol=1e-15, atol=0)
    name = [n for n, v in K.KERNEL_IDS.items() if v == kid][0]
    np.testing.assert_array_equal(K.W(r, 0.8, dim, name), K.W(r, 0.8, dim, kid))


def test_unknown_kernel_and_dim():
    with pytest.raises(ValueError, match="unknown kernel"):
        K.W(0.1, 1.0, 2, "quintic")
    with pytest.raises(ValueError, match="dim"):
        K.W(0.1, 1.0, 4)


# --- derivatives --------------------------------------------------------------


@pytest.mark.parametrize("kid", ALL_KIDS)
@pytest.mark.parametrize("dim", DIMS)
def test_dw_q_finite_difference(kid, dim):
    eps = 1e-6
    for q in np.linspace(0.01, 0.99, 99):
        fd = (K.w_q(q + eps, dim, kid) - K.w_q(q - eps, dim, kid)) / (2 * eps)
        assert K.dw_q(q, dim, kid) == pytest.approx(fd, rel=1e-6, abs=1e-8)
    assert K.dw_q(0.0, dim, kid) == 0.0  # smooth peak: no 0/0 in grad W at r = 0
    assert all(K.dw_q(q, dim, kid) <= 0.0 for q in np.linspace(0, 1, 101))


@pytest.mark.parametrize("kid", ALL_KIDS)
@pytest.mark.parametrize("dim", DIMS)
def test_dWdH_finite_difference(kid, dim):
    eps = 1e-6
    for H in (0.5, 1.7):
        for r in np.linspace(0.0, 0.99 * H, 34):
            fd = (K.W(r, H + eps, dim, kid) - K.W(r, H - eps, dim, kid)) / (2 * eps)
            scale = K.w_q(0.0, dim, kid) / H ** (dim + 1)
            assert K.dWdH(r / H, H, dim, kid) == pytest.approx(fd, rel=1e-6, abs=1e-8 * scale)


# --- support ------------------------------------------------------------------


@pytest.mark.parametrize("kid", KIDS)
@pytest.mark.parametrize("dim", DIMS)
def test_compact_support_and_continuity(kid, dim):
    for q in (1.0, 1.0 + 1e-12, 1.5, 10.0):
        assert K.w_q(q, dim, kid) == 0.0
        assert K.dw_q(q, dim, kid) == 0.0
        assert K.dWdH(q, 1.3, dim, kid) == 0.0
    w0 = K.w_q(0.0, dim, kid)
    assert 0.0 < K.w_q(1.0 - 1e-6, dim, kid) < 1e-15 * w0  # (1-q)^3 or faster
    assert abs(K.dw_q(1.0 - 1e-6, dim, kid)) < 1e-10 * w0
    # Positive and decreasing inside the support.
    w = np.array([K.w_q(q, dim, kid) for q in np.linspace(0, 0.999, 200)])
    assert np.all(w > 0) and np.all(np.diff(w) < 0)
    if kid == K.CUBIC_SPLINE:  # the two pieces join with value and slope
        for fn in (K.w_q, K.dw_q):
            assert fn(0.5 - 1e-12, dim, kid) == pytest.approx(fn(0.5 + 1e-12, dim, kid), rel=1e-9)


# --- gamma = H/h ------------------------------------------------------------


@pytest.mark.parametrize("kid", KIDS)
@pytest.mark.parametrize("dim", DIMS)
def test_kernel_gamma_is_H_over_twice_sigma(kid, dim):
    """Dehnen & Aly (2012): h = 2 sigma with sigma^2 = (1/d) int r^2 W d^dr (H = 1)."""
    m2 = float(_radial_moment_exact(kid, dim, 2))
    gamma = 1.0 / (2.0 * math.sqrt(m2 / dim))
    # 1e-6: the 2D C4 value 2.171239 is SWIFT's (kernel_hydro.h); the definition
    # gives 2.1712406, 7e-7 away. The others agree to the 6 decimals stored.
    assert K.KERNEL_GAMMA[(kid, dim)] == pytest.approx(gamma, rel=1e-6)


def test_kernel_gamma_closed_forms():
    # Second moments that reduce to simple closed forms: gamma^2 = d / (4 M2).
    assert math.sqrt(15.0 / 4.0) == pytest.approx(K.KERNEL_GAMMA[(0, 1)], abs=5e-7)
    assert math.sqrt(3.0) == pytest.approx(K.KERNEL_GAMMA[(1, 1)], abs=5e-7)
    assert math.sqrt(10.0 / 3.0) == pytest.approx(K.KERNEL_GAMMA[(1, 3)], abs=5e-7)


# --- lattice density bias ------------------------------------------------------


def _bias_1d_direct(n_ngb, kid):
    H = n_ngb / 2.0  # unit spacing, N_ngb = 2 H n
    k = int(math.ceil(H))
    total = K.w_q(0.0, 1, kid) + 2.0 * sum(K.w_q(j / H, 1, kid) for j in range(1, k + 1))
    return total / H - 1.0


@pytest.mark.parametrize("kid", ALL_KIDS)
def test_lattice_bias_1d_direct_sum(kid):
    for n in (2.5, 3.7, 4.0, 4.8, 4.9, 6.0, 8.0, 12.3, 40.0):
        assert K.lattice_bias(1, n, kid) == pytest.approx(_bias_1d_direct(n, kid), abs=1e-14)


def test_lattice_bias_1d_c4_design_claims():
    # N_ngb = 4 (H = 2 spacings): 1 + 2 f(1/2) = 43/32, times 3/4: bias 1/128 exactly.
    assert K.lattice_bias(1, 4.0) == pytest.approx(1.0 / 128.0, abs=1e-15)
    b48 = K.lattice_bias(1, 4.8)
    assert 0.0040 < b48 < 0.0045  # "about 0.4 %": 0.431 %
    assert 0.0 < K.lattice_bias(1, 6.0) < 7e-4  # "under 0.07 %": 0.0686 %


def test_lattice_bias_2d_hexagonal():
    # Independent lattice: all sites a i + b j within the support, a, b unit vectors 60 deg apart.
    for n_ngb in (13.0, 20.0, 50.0):
        n = 2.0 / math.sqrt(3.0)
        H = math.sqrt(n_ngb / (n * math.pi))
        k = int(2 * H) + 3
        i, j = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1))
        x = i + 0.5 * j
        y = (math.sqrt(3.0) / 2.0) * j
        r = np.hypot(x, y).ravel()
        expect = K.W(r, H, 2).sum() / n - 1.0
        assert K.lattice_bias(2, n_ngb) == pytest.approx(expect, abs=1e-13)
    assert abs(K.lattice_bias(2, 100.0)) < 1e-4  # the bias vanishes as N_ngb grows


def test_lattice_bias_3d_fcc_converges():
    assert abs(K.lattice_bias(3, 400.0)) < abs(K.lattice_bias(3, 100.0)) < 0.01


# --- truncated Gaussian (PySPH's MPM kernel) -----------------------------------


def _gauss_moment_quad(dim, k):
    val, _ = quad(lambda q: SURFACE[dim] * q ** (dim - 1 + k) * K.w_q(q, dim, K.GAUSSIAN),
                  0.0, 1.0, epsabs=1e-15, epsrel=1e-13, limit=200)
    return val


@pytest.mark.parametrize("dim", DIMS)
def test_gaussian_normalisation_and_gamma(dim):
    """Unit mass over the truncated support; gamma_K = H/(2 sigma) from the second moment."""
    assert _gauss_moment_quad(dim, 0) == pytest.approx(1.0, rel=1e-12)
    gamma = 1.0 / (2.0 * math.sqrt(_gauss_moment_quad(dim, 2) / dim))
    assert K.KERNEL_GAMMA[(K.GAUSSIAN, dim)] == pytest.approx(gamma, rel=1e-6)
    # The untruncated Gaussian's variance per dimension is h^2/2 = (H/3)^2/2, so
    # gamma_K -> 3/sqrt(2); truncation at 3h moves it by 0.02 % (1D) to 0.13 % (3D).
    assert gamma == pytest.approx(3.0 / math.sqrt(2.0), rel=2e-3)


@pytest.mark.parametrize("dim", DIMS)
def test_gaussian_shape_support_and_pysph_form(dim):
    """exp(-(r/h)^2) with h = H/3, zero from q = 1, a jump of e^-9 of the peak there."""
    g = K.GAUSSIAN
    w0 = K.w_q(0.0, dim, g)
    for q in (0.1, 0.33, 0.7):
        assert K.w_q(q, dim, g) / w0 == pytest.approx(math.exp(-9.0 * q * q), rel=1e-14)
    assert K.w_q(1.0, dim, g) == 0.0 and K.dw_q(1.0, dim, g) == 0.0
    assert K.w_q(1.0 - 1e-12, dim, g) / w0 == pytest.approx(math.exp(-9.0), rel=1e-9)
    w = np.array([K.w_q(q, dim, g) for q in np.linspace(0, 0.999, 200)])
    assert np.all(w > 0) and np.all(np.diff(w) < 0)
    # PySPH's Gaussian (1/(h sqrt(pi)))^d exp(-q_p^2), q_p = r/h, differs only by
    # the renormalisation over the truncated support (the mass beyond 3h: 2.2e-5
    # in 1D, 1.2e-4 in 2D, 4.4e-4 in 3D).
    pysph_peak = (3.0 / math.sqrt(math.pi)) ** dim  # at H = 1, h = 1/3
    assert w0 / pysph_peak == pytest.approx(1.0, abs=5e-4)


def test_gaussian_lattice_bias_is_negligible():
    """Poisson summation: the bias at PySPH's h = 1.2 dx is ~1e-5, far below C4's at 6."""
    bias_g = K.lattice_bias(1, 7.2, K.GAUSSIAN)
    assert abs(bias_g) < 2e-5
    assert abs(bias_g) < 0.05 * K.lattice_bias(1, 6.0, K.WENDLAND_C4)
