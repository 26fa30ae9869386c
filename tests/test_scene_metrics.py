"""The scene metrics of analysis/scenes.py on synthetic particle sets with known answers."""

import math

import numpy as np
import pytest

from psph_bench.analysis import scenes
from psph_bench.analysis.order import hexagonal_lattice
from psph_bench.exact import gresho, noh, taylor_green
from psph_bench.exact.sedov import solve as sedov
from psph_bench.kernels import W
from psph_bench.lattice import square_lattice, two_density_square

# ------------------------------------------------------------------ Gresho


def test_gresho_exact_field_scores_zero_and_offsets_score_themselves():
    x = square_lattice(64, 64)
    v, _ = gresho.fields(x, box=(1, 1))
    m = scenes.gresho_metrics(x, v)
    assert m["l1_vphi"] < 1e-15 and m["l1_vphi_core"] < 1e-15 and m["max_vr"] < 1e-15
    d, r = scenes.polar(x, (0.5, 0.5), (1, 1))
    rhat = d / r[:, None]
    phat = np.column_stack([-rhat[:, 1], rhat[:, 0]])
    core = r < 0.4
    # v_phi too fast by 0.01 inside the core only, and a radial drift of 0.003
    m = scenes.gresho_metrics(x, v + 0.01 * core[:, None] * phat + 0.003 * rhat)
    assert m["l1_vphi_core"] == pytest.approx(0.01, rel=1e-10)
    assert m["l1_vphi"] == pytest.approx(0.01 * core.mean(), rel=1e-10)
    assert m["max_vr"] == pytest.approx(0.003, rel=1e-10)


def test_gresho_metrics_use_the_minimum_image():
    x = hexagonal_lattice(40, 46, (1.0, 46 * math.sqrt(3) / 80))
    x = x[x[:, 1] < 1.0]
    v, _ = gresho.fields(x, box=(1, 1))
    assert scenes.gresho_metrics(x + [0.5, 0.0], v, centre=(1.0, 0.5))["l1_vphi"] < 1e-15


# --------------------------------------------------------------------- Noh


def _noh_particles(n=300, t=0.6, gamma=5 / 3, scale=1.0):
    x = square_lattice(n, n, (-0.5, -0.5), (0.5, 0.5))
    r = np.hypot(*x.T)
    rho = noh.profile(r, t, gamma)[0]
    rs = noh.shock_radius(t, gamma)
    return x, np.where(r > rs, rho * scale, rho), r


def test_noh_exact_profile_scores_the_exact_numbers():
    x, rho, _ = _noh_particles()
    m = scenes.noh_metrics(x, rho, 0.6, gamma=5 / 3, r_max=0.45, dr=0.005)
    assert m["plateau_rho"] == pytest.approx(16.0) and m["centre_min_rho"] == pytest.approx(16.0)
    assert m["l1_rho_preshock"] < 1e-14
    assert m["shock_radius"] == pytest.approx(0.2, abs=0.005)  # within a bin
    assert m["shock_radius_exact"] == pytest.approx(0.2)


def test_noh_preshock_error_and_a_heated_centre_are_measured():
    x, rho, r = _noh_particles(scale=1.007)
    rho = np.where(r < 0.03, 7.7, rho)  # wall-heating hole
    m = scenes.noh_metrics(x, rho, 0.6, gamma=5 / 3, r_max=0.45)
    assert m["l1_rho_preshock"] == pytest.approx(0.007, rel=1e-9)
    assert m["centre_min_rho"] == 7.7
    assert 7.7 < m["centre_mean_rho"] < 16.0 and m["plateau_rho"] == pytest.approx(16.0)


def test_noh_shock_radius_follows_a_displaced_shock():
    x = square_lattice(300, 300, (-0.5, -0.5), (0.5, 0.5))
    r = np.hypot(*x.T)
    rho = np.where(r < 0.23, 16.0, noh.pre_shock_density(r, 0.6))
    m = scenes.noh_metrics(x, rho, 0.6, gamma=5 / 3, r_max=0.45, dr=0.004)
    assert m["shock_radius"] == pytest.approx(0.23, abs=0.004)


# ------------------------------------------------------------------- Sedov


def _sedov_particles(n=200, t=0.1):
    s = sedov(2, 5 / 3)
    x = square_lattice(n, n, (-0.5, -0.5), (0.5, 0.5))
    return s, x, s.profile(np.hypot(*x.T), t)[0]


def test_sedov_exact_profile_on_a_lattice_scores_near_zero():
    s, x, rho = _sedov_particles()
    m = scenes.sedov_metrics(x, rho, 0.1, s, dr=1 / 200)
    assert m["shock_radius_exact"] == pytest.approx(0.3649, abs=1e-4)
    assert m["shock_radius"] == pytest.approx(m["shock_radius_exact"], abs=1 / 200)
    assert m["l1_rho"] < 1e-12
    assert 0.8 < m["peak_rho_ratio"] <= 1.0  # the binned jump loses part of its peak


def test_sedov_scaled_and_shifted_profiles_score_the_expected_errors():
    s, x, rho = _sedov_particles()
    r = np.hypot(*x.T)
    dr = 1 / 200
    c, m_ex, _ = scenes.radial_bins(r, rho, dr, 1.2 * s.shock_radius(0.1) + dr)
    inside = np.isfinite(m_ex) & (c < 1.2 * s.shock_radius(0.1))
    m = scenes.sedov_metrics(x, 1.1 * rho, 0.1, s, dr=dr)
    assert m["l1_rho"] == pytest.approx(0.1 * np.mean(m_ex[inside]), rel=1e-10)
    # a blast 3 % larger: the measured radius moves 3 %
    late = s.profile(r / 1.03, 0.1)[0]
    m = scenes.sedov_metrics(x, late, 0.1, s, dr=dr)
    assert m["shock_radius"] / m["shock_radius_exact"] == pytest.approx(1.03, abs=0.015)


def _kernel_smoothed_sedov(s, r, t, dx, n_ngb=40.0):
    """The exact density at radii ``r`` convolved with the Wendland C4 kernel of
    the lattice's support radius, H = (n_ngb / pi)^(1/2) dx: what SPH summation
    of an exact flow would read, up to the adaptive H (a 1D table over r of a
    2D quadrature of the kernel's disc, interpolated)."""
    H = math.sqrt(n_ngb / math.pi) * dx
    q = np.arange(-1.0, 1.0, 1 / 40) + 1 / 80
    qx, qy = (a.ravel() for a in np.meshgrid(q, q))
    disc = qx * qx + qy * qy < 1.0
    qx, qy = qx[disc], qy[disc]
    w = W(np.hypot(qx, qy), 1.0, 2)
    w /= w.sum()
    table = np.arange(0.0, 0.5, dx / 8)
    smooth = [np.sum(w * s.profile(np.hypot(rt + H * qx, H * qy), t)[0]) for rt in table]
    return np.interp(r, table, smooth)


def test_sedov_gate_passes_the_kernel_smoothed_exact_profile_at_the_preset_resolution():
    # The exact blast as a 64^2 lattice SPH run would read it (kernel-smoothed)
    # puts its binned density peak 4.4 % inside r_s: a 3 % gate on the peak
    # would fail an exact solution. The front (half-height of the outer flank)
    # stays within 2 %, and the case's gate judges the front.
    from psph_bench.cases import sedov as sedov_case

    s, n, t = sedov(2, 5 / 3), 64, 0.1
    x = square_lattice(n, n, (-0.5, -0.5), (0.5, 0.5))
    rho = _kernel_smoothed_sedov(s, np.hypot(*x.T), t, 1.0 / n)
    m = scenes.sedov_metrics(x, rho, t, s, dr=1.0 / n)
    rs = m["shock_radius_exact"]
    assert m["shock_radius"] / rs - 1.0 == pytest.approx(-0.044, abs=0.005)
    assert m["shock_radius_front"] / rs - 1.0 == pytest.approx(0.018, abs=0.005)
    cfg = {"t_end": t, "energy": 1.0, "gamma": 5 / 3, "lattice": "square"}
    metrics = sedov_case.analyse({"x": x, "rho": rho, "t": t}, {}, cfg, {})
    assert metrics["shock_radius_error"] > sedov_case.GATE_RADIUS
    ok, reason = sedov_case.quality(metrics, cfg, {})
    assert ok, reason


def test_sedov_front_follows_a_displaced_blast():
    s, x, rho = _sedov_particles()
    r = np.hypot(*x.T)
    m = scenes.sedov_metrics(x, rho, 0.1, s, dr=1 / 200)
    assert m["shock_radius_front"] == pytest.approx(m["shock_radius_exact"], rel=0.01)
    late = scenes.sedov_metrics(x, s.profile(r / 1.03, 0.1)[0], 0.1, s, dr=1 / 200)
    assert late["shock_radius_front"] / m["shock_radius_front"] == pytest.approx(1.03, abs=0.01)


# -------------------------------------------------------- Kelvin--Helmholtz


@pytest.mark.parametrize("phase", [0.0, 0.3, math.pi / 2])
def test_mode_amplitude_recovers_a_known_amplitude_at_any_phase(phase):
    x = square_lattice(128, 128)
    rho = np.where(np.abs(x[:, 1] - 0.5) < 0.25, 2.0, 1.0)
    m = rho / 128**2  # unequal masses, V = m / rho uniform
    v = np.zeros_like(x)
    v[:, 1] = 0.037 * np.sin(4 * math.pi * x[:, 0] + phase)
    assert scenes.mode_amplitude(x, v, m, rho) == pytest.approx(0.037, rel=1e-12)
    v[:, 1] += 0.02 * np.sin(2 * math.pi * x[:, 0])  # another mode does not leak in
    assert scenes.mode_amplitude(x, v, m, rho) == pytest.approx(0.037, rel=1e-12)


def test_fit_growth_rate_recovers_the_rate_of_the_linear_phase():
    t = np.linspace(0, 3, 61)
    sigma = 2.83
    lin = 0.01 * np.exp(sigma * t)
    M = lin / (1 + (lin / 0.3) ** 4) ** 0.25  # saturates sharply at 0.3
    M[t < 0.2] = 0.01  # a start-up transient
    f = scenes.fit_growth_rate(t, M, t_min=0.2, growth=5.0)
    assert f["rate"] == pytest.approx(sigma, rel=0.03)
    assert f["t_start"] == pytest.approx(0.2) and f["t_stop"] < 0.85
    k = scenes.kelvin_helmholtz_metrics(t, M, 2.832, t_min=0.2, growth=5.0)
    assert k["growth_rate_ratio"] == pytest.approx(k["growth_rate"] / 2.832)
    assert math.isnan(scenes.fit_growth_rate(t[:2], M[:2])["rate"])


def test_fit_growth_rate_starts_where_a_falling_start_up_ends():
    # The seeded field is not the eigenmode: M first falls (here until t = 0.45,
    # past t_min, as a 100^2 run of the McNally set-up does), then grows at
    # sigma. The fall is not the linear phase; fitted from t_min it would pull
    # the rate down by 15 %.
    t = np.linspace(0, 1.5, 301)
    sigma = 2.0
    M = np.where(t < 0.45, 0.01 * np.exp(-t), 0.01 * np.exp(-0.45 + sigma * (t - 0.45)))
    f = scenes.fit_growth_rate(t, M, t_min=0.2, growth=10.0)
    assert f["rate"] == pytest.approx(sigma, rel=0.02)
    assert f["t_start"] == pytest.approx(0.45, abs=0.01)
    rising = 0.01 * np.exp(sigma * t)  # no fall: the window starts at t_min as before
    g = scenes.fit_growth_rate(t, rising, t_min=0.2, growth=10.0)
    assert g["t_start"] == pytest.approx(0.2, abs=0.006) and g["rate"] == pytest.approx(sigma)


# ------------------------------------------------------------------ square


def test_square_at_rest_scores_zero_and_escapes_are_counted_beyond_one_spacing():
    x, dense = two_density_square(32)
    v = np.zeros_like(x)
    P = np.full(len(x), 2.5)
    m = scenes.square_metrics(x, v, P, dense)
    assert (m["v_rms"], m["l1_p"], m["escaped"]) == (0.0, 0.0, 0)
    assert m["escape_margin"] == pytest.approx(0.5 / 32)
    # the outermost dense row (x = 0.75 - 1/128) pushed out by 1.5 and by 0.5 dense spacings
    edge = np.nonzero(dense & (x[:, 0] > 0.74))[0]
    y = x.copy()
    y[edge[:5], 0] += 1.5 / 64
    y[edge[5:9], 0] += 0.5 / 64
    vv = np.zeros_like(x)
    vv[:, 0] = 0.02
    PP = P + np.where(dense, 0.05, -0.05)
    m = scenes.square_metrics(y, vv, PP, dense)
    assert m["escaped"] == 5
    assert m["escaped_strict"] == 9  # outside the square itself, however little
    assert m["v_rms"] == pytest.approx(0.02) and m["l1_p"] == pytest.approx(0.05)


# ----------------------------------------------------------- Taylor--Green


def test_taylor_green_exact_run_scores_zero_and_errors_are_measured():
    x = square_lattice(50, 50)
    t_end, Re = 2.0, 100.0
    ts = np.linspace(0, t_end, 41)
    ek = [taylor_green.kinetic_energy(t, Re=Re) for t in ts]
    v = taylor_green.velocity(x, t_end, Re=Re)
    rho = np.ones(len(x))
    m = scenes.taylor_green_metrics(x, v, rho, t_end, ts, ek, Re=Re)
    assert m["decay_rate_error"] < 1e-12 and m["l1_u"] < 1e-15 and m["max_density_error"] == 0.0
    b = taylor_green.decay_rate(Re)
    ek_fast = 0.25 * np.exp(2 * 1.0175 * b * ts)
    rho = 1 + 0.005 * np.cos(2 * math.pi * x[:, 0])
    m = scenes.taylor_green_metrics(x, 1.02 * v, rho, t_end, ts, ek_fast, Re=Re)
    assert m["decay_rate_error"] == pytest.approx(0.0175, rel=1e-9)
    assert m["max_density_error"] == pytest.approx(0.005 * np.max(np.abs(np.cos(2 * math.pi * x[:, 0]))))
    amp = math.exp(b * t_end)
    mean_speed = np.mean(np.hypot(*v.T)) / amp
    assert m["l1_u"] == pytest.approx(0.02 * mean_speed, rel=1e-10)
    assert m["l1_speed"] == pytest.approx(0.02 * mean_speed, rel=1e-10)
    # a rotated velocity: same speed, so only l1_u sees it
    rot = np.column_stack([-v[:, 1], v[:, 0]])
    m = scenes.taylor_green_metrics(x, rot, np.ones(len(x)), t_end, ts, ek, Re=Re)
    assert m["l1_speed"] < 1e-14 and m["l1_u"] == pytest.approx(math.sqrt(2) * mean_speed, rel=1e-10)


def test_metric_notes_cover_every_scene():
    assert set(scenes.METRIC_NOTES) == {"gresho", "noh", "sedov", "kelvin_helmholtz", "square",
                                        "taylor_green"}
    assert all(len(v) > 100 for v in scenes.METRIC_NOTES.values())


@pytest.mark.parametrize("x,y,want", [
    ([0.0, 1.0, 2.0], [1.0, 3.0, 5.0], 2.0),
    ([1.0, 1.0, 1.0], [1.0, 2.0, 3.0], math.nan),  # no spread
    ([0.0, 1e-304, 2e-304], [1.0, 2.0, 3.0], math.nan),  # squares underflow: polyfit's NaN
])
def test_slope_is_nan_where_the_times_do_not_spread(x, y, want):
    got = scenes._slope(np.array(x), np.array(y))
    assert got == pytest.approx(want, nan_ok=True)
