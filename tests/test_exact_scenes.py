"""The exact and reference answers of the 2D scene battery (issue #15), each tested on its own."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from psph_bench.exact import gresho, noh, square, taylor_green
from psph_bench.exact import kelvin_helmholtz as kh
from psph_bench.exact.sedov import solve as sedov
from psph_bench.lattice import square_lattice, two_density_square

# ---------------------------------------------------------------- Gresho--Chan


def test_gresho_pressure_balances_rotation_by_finite_differences():
    r = np.concatenate([np.linspace(0.01, 0.19, 40), np.linspace(0.21, 0.39, 40),
                        np.linspace(0.41, 0.7, 10)])
    # 4th-order centred differences: truncation ~h^4 P^(5) and round-off ~1e-16 P / h, both < 1e-9
    h = 1e-4
    P = gresho.pressure
    dPdr = (8 * (P(r + h) - P(r - h)) - (P(r + 2 * h) - P(r - 2 * h))) / (12 * h)
    assert np.max(np.abs(dPdr - gresho.v_phi(r) ** 2 / r)) < 1e-9


def test_gresho_pressure_is_the_quadrature_of_v2_over_r():
    for r in (0.05, 0.2, 0.3, 0.4, 0.55):
        integral, _ = quad(lambda s: gresho.v_phi(s) ** 2 / s, 0.0, r, points=[0.2, 0.4],
                           epsabs=1e-14, epsrel=1e-14)
        assert gresho.pressure(r) - 5.0 == pytest.approx(integral, abs=1e-12)
    assert gresho.pressure(1.0) == pytest.approx(3.0 + 4.0 * math.log(2.0), abs=1e-15)


@pytest.mark.parametrize("rb", [0.2, 0.4])
def test_gresho_velocity_and_pressure_are_continuous_at_the_breaks(rb):
    eps = 1e-12
    for f in (gresho.v_phi, gresho.pressure):
        assert float(f(rb - eps)) == pytest.approx(float(f(rb + eps)), abs=1e-10)
    assert float(gresho.v_phi(0.2)) == pytest.approx(1.0)


def test_gresho_fields_are_azimuthal_with_the_exact_speed_and_wrap_periodically():
    x = square_lattice(32, 32)
    v, P = gresho.fields(x, box=(1.0, 1.0))
    d = x - 0.5
    r = np.hypot(*d.T)
    assert np.allclose(np.sum(v * d, axis=1), 0.0, atol=1e-15)
    assert np.allclose(np.hypot(*v.T), gresho.v_phi(r), atol=1e-15)
    assert np.allclose(P, gresho.pressure(r))
    v2, _ = gresho.fields(x + 1.0, box=(1.0, 1.0))  # images agree
    assert np.allclose(v2, v, atol=1e-12)


# ---------------------------------------------------------------------- Noh


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("t", [0.3, 0.6])
def test_noh_closed_form_conserves_mass(dim, t):
    """Mass within R at t = initial mass within R + u0 t (what streamed in)."""
    gamma, R = 5.0 / 3.0, 1.5
    shell = {1: lambda r: 2.0, 2: lambda r: 2 * math.pi * r, 3: lambda r: 4 * math.pi * r * r}[dim]
    rs = noh.shock_radius(t, gamma)
    mass, _ = quad(lambda r: noh.profile(r, t, gamma, dim)[0] * shell(r), 0.0, R, points=[rs],
                   epsabs=1e-13, epsrel=1e-13, limit=200)
    ball = {1: lambda r: 2 * r, 2: lambda r: math.pi * r * r, 3: lambda r: 4 / 3 * math.pi * r**3}[dim]
    assert mass == pytest.approx(ball(R + t), rel=1e-11)


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("gamma", [1.4, 5.0 / 3.0])
def test_noh_shock_satisfies_the_rankine_hugoniot_conditions(dim, gamma):
    t = 0.6
    rs, D = noh.shock_radius(t, gamma), noh.shock_speed(gamma)
    rho1, u1, P1 = noh.profile(rs * (1 + 1e-12), t, gamma, dim)
    rho2, u2, P2 = noh.profile(rs * (1 - 1e-12), t, gamma, dim)
    e1, e2 = 0.0, P2 / ((gamma - 1) * rho2)
    w1, w2 = u1 - D, u2 - D  # shock-frame velocities
    assert rho1 * w1 == pytest.approx(rho2 * w2, rel=1e-10)
    assert rho1 * w1**2 + P1 == pytest.approx(rho2 * w2**2 + P2, rel=1e-10)
    assert e1 + P1 / rho1 + w1**2 / 2 == pytest.approx(e2 + P2 / rho2 + w2**2 / 2, rel=1e-10)
    if dim == 2 and gamma == 5.0 / 3.0:
        assert (rho2, P2, rs) == pytest.approx((16.0, 16.0 / 3.0, 0.2))


# ------------------------------------------------------------------- Sedov


def test_sedov_reproduces_the_published_energy_constants():
    # Kamm & Timmes (2007) sect. 4.1, gamma = 1.4: E = 0.851072 (spherical) puts
    # the shock at r = 1 at t = 1, E = 0.311357 (cylindrical) at 0.75 and
    # E = 0.0673185 (planar, one side) at 0.5.
    assert sedov(3, 1.4).alpha == pytest.approx(0.851072, rel=2e-6)
    assert sedov(2, 1.4).alpha == pytest.approx(0.311357 / 0.75**4, rel=1e-4)
    # Ours counts both sides of the plane, theirs one side. Their printed E puts our
    # shocks 1.2e-4 (planar) and 6e-6 (cylindrical) short of their radii.
    assert sedov(1, 1.4).alpha / 2 == pytest.approx(0.0673185 / 0.5**3, rel=1e-3)
    # gamma = 5/3: xi0 = 1.1538 (2D, SWIFT SedovBlast_2D) and 1.1517 (3D).
    assert sedov(2, 5 / 3).xi0 == pytest.approx(1.1538, abs=1e-4)
    assert sedov(3, 5 / 3).xi0 == pytest.approx(1.15167, abs=1e-4)


def test_sedov_2d_shock_radius_of_the_scene_is_0365():
    assert sedov(2, 5 / 3).shock_radius(0.1) == pytest.approx(0.365, abs=5e-4)


def test_sedov_radius_scales_as_e_t2_over_rho_to_the_quarter_in_2d():
    base = sedov(2, 5 / 3).shock_radius(0.1)
    assert sedov(2, 5 / 3, E=2.0).shock_radius(0.1) == pytest.approx(base * 2**0.25, rel=1e-13)
    assert sedov(2, 5 / 3).shock_radius(0.2) == pytest.approx(base * 2**0.5, rel=1e-13)
    assert sedov(2, 5 / 3, rho0=3.0).shock_radius(0.1) == pytest.approx(base * 3**-0.25, rel=1e-13)


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("gamma", [1.4, 5 / 3])
def test_sedov_profile_meets_the_strong_shock_jump(dim, gamma):
    s, t = sedov(dim, gamma, E=1.0), 0.1
    rs = s.shock_radius(t)
    rho, v, P = s.profile(np.array([rs * (1 - 1e-10), rs * (1 + 1e-10)]), t)
    post = s.post_shock(t)
    assert rho[0] == pytest.approx((gamma + 1) / (gamma - 1), rel=1e-8)
    assert v[0] == pytest.approx(post["v"], rel=1e-8)
    assert P[0] == pytest.approx(post["P"], rel=1e-8)
    assert (rho[1], v[1], P[1]) == (1.0, 0.0, 0.0)


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("t", [0.05, 0.1])
def test_sedov_profile_holds_the_blast_energy(dim, t):
    s = sedov(dim, 5 / 3, E=1.7, rho0=1.3)
    shell = {1: 2.0, 2: 2 * math.pi, 3: 4 * math.pi}[dim]

    def density(r):
        rho, v, P = s.profile(np.array([r]), t)
        return float(((0.5 * rho * v * v + P / (s.gamma - 1)) * shell * r ** (dim - 1))[0])

    energy, _ = quad(density, 0.0, s.shock_radius(t), epsabs=1e-12, epsrel=1e-10, limit=200)
    assert energy == pytest.approx(1.7, rel=1e-7)


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_sedov_profile_solves_the_euler_equations(dim):
    """Mass, momentum and entropy residuals by centred differences in r and t."""
    g = 1.4
    s, t = sedov(dim, g), 0.1
    r = s.shock_radius(t) * np.linspace(0.3, 0.95, 14)
    h, k = 1e-6, 1e-7

    def q(r, t):
        rho, v, P = s.profile(r, t)
        return rho, v, P, P * rho**-g

    rho, v, P, S = q(r, t)
    dr = [(a - b) / (2 * h) for a, b in zip(q(r + h, t), q(r - h, t), strict=True)]
    dt = [(a - b) / (2 * k) for a, b in zip(q(r, t + k), q(r, t - k), strict=True)]
    mass = dt[0] + v * dr[0] + rho * (dr[1] + (dim - 1) * v / r)
    mom = dt[1] + v * dr[1] + dr[2] / rho
    ent = dt[3] + v * dr[3]
    scale = s.shock_speed(t) / s.shock_radius(t)
    assert np.max(np.abs(mass) / (rho * scale)) < 1e-5
    assert np.max(np.abs(mom) / (s.shock_speed(t) * scale)) < 1e-5
    assert np.max(np.abs(ent) / (S * scale)) < 1e-5


# ------------------------------------------------------------- Kelvin--Helmholtz


def test_kh_profile_is_continuous_periodic_and_reaches_both_states():
    eps = 1e-12
    for yb in (0.25, 0.75):
        a, b = kh.profile(np.array([yb - eps, yb + eps]))[:2]
        assert a[0] == pytest.approx(a[1], abs=1e-9) and b[0] == pytest.approx(b[1], abs=1e-9)
        assert kh.profile(yb)[0] == pytest.approx(1.5)
    rho, U, _ = kh.profile(np.array([0.0, 0.5, 1.0]))
    assert rho == pytest.approx([1.0, 2.0, 1.0], abs=1e-4)
    assert U == pytest.approx([0.5, -0.5, 0.5], abs=1e-4)
    # dU/dy is the derivative of U
    y = np.linspace(0.01, 0.99, 50)
    fd = (kh.profile(y + 1e-7)[1] - kh.profile(y - 1e-7)[1]) / 2e-7
    assert np.allclose(fd, kh.profile(y)[2], atol=1e-5)


def test_kh_growth_rate_converges_with_the_grid_to_2832():
    s = [kh.linear_growth_rate(n).real for n in (64, 128, 256)]
    assert abs(s[2] - s[1]) < abs(s[1] - s[0]) / 3  # second order
    assert s[2] == pytest.approx(2.832, abs=2e-3)


def test_kh_thin_incompressible_layers_give_the_vortex_sheet_rate():
    classic = kh.vortex_sheet_rate(4 * math.pi, 1.0, 2.0, 0.5, -0.5)
    assert classic == pytest.approx(4 * math.pi * math.sqrt(2) / 3)
    s = [kh.linear_growth_rate(256, a=0.95, L=L, P0=1e4).real for L in (0.002, 0.001)]
    assert s[0] < s[1] < classic
    # sigma = classic (1 - C k L) + ...: the linear extrapolation to L = 0
    assert 2 * s[1] - s[0] == pytest.approx(classic, rel=1.5e-2)


def test_kh_growth_rate_is_the_same_bits_every_time():
    # The run summaries hold it, so a rebuild must reproduce it exactly.
    # ARPACK's default start vector is random and its seed advances with
    # every call, so repeated uncached calls in one process are the test.
    solve = kh.linear_growth_rate.__wrapped__
    for n in (128, 256):
        assert len({solve(n) for _ in range(20)}) == 1


# ---------------------------------------------------------------- the square


def test_square_lattices_have_equal_masses_and_the_right_densities():
    n_out = 32
    x, dense = two_density_square(n_out)
    m = 1.0 / n_out**2  # light medium, rho = 1
    assert dense.sum() == 32**2 and (~dense).sum() == 32**2 - 16**2
    assert len(x) * m == pytest.approx(0.75 * 1.0 + 0.25 * 4.0)
    assert np.all(square.inside(x[dense])) and not np.any(square.inside(x[~dense]))
    assert np.all(square.density(x) == np.where(dense, 4.0, 1.0))


def test_square_inside_uses_the_minimum_image_and_the_margin():
    pts = np.array([[0.74, 0.5], [0.76, 0.5], [1.5, 1.5], [0.5, 0.77]])
    assert list(square.inside(pts)) == [True, False, True, False]
    assert list(square.inside(pts, margin=0.03)) == [True, True, True, True]


# ------------------------------------------------------------ Taylor--Green


def _spectral_derivative(f, axis, n):
    k = 2j * np.pi * np.fft.fftfreq(n, d=1.0 / n)
    shape = [1, 1]
    shape[axis] = n
    return np.real(np.fft.ifft(np.fft.fft(f, axis=axis) * k.reshape(shape), axis=axis))


def test_taylor_green_is_divergence_free_and_solves_navier_stokes():
    n, Re, t, dt = 64, 100.0, 0.7, 1e-4
    nu = 1.0 / Re
    g = (np.arange(n) + 0.5) / n
    X, Y = np.meshgrid(g, g, indexing="ij")
    x = np.column_stack([X.ravel(), Y.ravel()])

    def field(t):
        v = taylor_green.velocity(x, t, Re=Re)
        return v[:, 0].reshape(n, n), v[:, 1].reshape(n, n), taylor_green.pressure(x, t, Re=Re).reshape(n, n)

    u, v, p = field(t)
    D = lambda f, a: _spectral_derivative(f, a, n)  # noqa: E731
    assert np.max(np.abs(D(u, 0) + D(v, 1))) < 1e-12
    up, vp, _ = field(t + dt)
    um, vm, _ = field(t - dt)
    for q, qt in ((u, (up - um) / (2 * dt)), (v, (vp - vm) / (2 * dt))):
        axis_p = 0 if q is u else 1
        res = qt + u * D(q, 0) + v * D(q, 1) + D(p, axis_p) - nu * (D(D(q, 0), 0) + D(D(q, 1), 1))
        assert np.max(np.abs(res)) < 1e-7
    assert taylor_green.decay_rate(Re) == pytest.approx(-2 * (2 * np.pi) ** 2 * nu)
    assert np.mean(0.5 * (u**2 + v**2)) == pytest.approx(taylor_green.kinetic_energy(t, Re=Re), rel=1e-12)
