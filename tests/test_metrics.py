"""Shock-tube metrics (docs/metrics.md) on synthetic profiles whose answer is known."""

import json
import math

import numpy as np
import pytest

from psph_bench.analysis.metrics import (
    WIDTH_FACTOR,
    entropy_error,
    feature_widths,
    in_window,
    l1,
    precursor,
    r2,
    shock_tube_metrics,
)
from psph_bench.exact.riemann import solve

GAMMA = 1.4
T = 0.2
X0 = 0.0
WINDOW = (-0.4, 0.4)
DOMAIN = (-0.5, 0.5)


@pytest.fixture(scope="module")
def sod():
    return solve((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), GAMMA)


@pytest.fixture(scope="module")
def x400():
    return np.linspace(DOMAIN[0], DOMAIN[1], 400)


def smoothed(sol, x, sigma, delta=0.0, k=0, t=T, x0=X0):
    """(G_sigma * f_exact)(x - delta) by brute-force quadrature, independent of the metric."""
    s = np.linspace(-8.0 * sigma, 8.0 * sigma, 4001)
    w = np.exp(-0.5 * (s / sigma) ** 2)
    w /= w.sum()
    X = (x[:, None] - delta - s[None, :]).ravel()
    F = sol.sample(X, t, x0)[k].reshape(x.size, s.size)
    return F @ w


def test_r2_and_l1_on_known_arrays():
    g = np.array([1.0, 2.0, 3.0, 4.0])
    f = np.array([1.0, 2.0, 3.0, 5.0])
    assert r2(g, g) == 1.0
    assert math.isclose(r2(f, g), 1.0 - 1.0 / 5.0)
    assert math.isclose(l1(f, g), 0.25)
    assert l1(g, g) == 0.0
    assert math.isclose(r2(np.full(4, g.mean()), g), 0.0)
    assert r2(np.ones(3), np.ones(3)) == 1.0
    assert math.isnan(r2(np.array([1.0, 2.0]), np.ones(2)))
    assert math.isnan(l1([], []))
    assert in_window(np.array([-0.5, -0.4, 0.0, 0.4, 0.41]), WINDOW).tolist() == [
        False,
        True,
        True,
        True,
        False,
    ]


@pytest.mark.parametrize("sigma", [0.004, 0.008])
def test_fitted_sigma_of_jumps_and_kink(sod, x400, sigma):
    rho = smoothed(sod, x400, sigma)
    feats = feature_widths(x400, rho, sod, T, X0, "rho", WINDOW, spacing=x400[1] - x400[0])
    assert [d["wave"] for d in feats] == ["rarefaction_tail", "contact", "shock"]
    for d in feats:
        assert d["method"] == "fit"
        assert d["n_points"] > 20
        assert abs(d["sigma"] / sigma - 1.0) < 0.05, d  # kink and jumps
        assert math.isclose(d["width"], WIDTH_FACTOR * d["sigma"])
        assert abs(d["delta"]) < 0.05 * sigma
    # the velocity kink at the rarefaction tail and the velocity jump at the shock
    u = smoothed(sod, x400, sigma, k=1)
    feats = feature_widths(x400, u, sod, T, X0, "u", WINDOW)
    assert abs(feats[0]["sigma"] / sigma - 1.0) < 0.05
    assert abs(feats[2]["sigma"] / sigma - 1.0) < 0.05


def test_fits_whose_squares_overflow_give_no_width():
    """Sod with its densities scaled by 1e300: legal states, but the width fits'
    Jacobian products are inf and scipy raised a ValueError after the run.
    The fit now reports method "overflow" and no width (None in the metrics)."""
    big = solve((1e300, 0.0, 1.0), (1.25e299, 0.0, 0.1), GAMMA)
    x = np.linspace(DOMAIN[0], DOMAIN[1], 400)
    rho = smoothed(big, x, 0.005)
    feats = feature_widths(x, rho, big, T, X0, "rho", WINDOW)
    assert {d["method"] for d in feats} == {"overflow"}
    assert all(d["width"] is None and d["sigma"] is None for d in feats)


def test_fitted_shift(sod, x400):
    sigma, delta = 0.005, 0.003
    rho = smoothed(sod, x400, sigma, delta)
    spacing = x400[1] - x400[0]
    feats = feature_widths(x400, rho, sod, T, X0, "rho", WINDOW, spacing=spacing)
    for d in feats:
        assert abs(d["sigma"] / sigma - 1.0) < 0.05
        assert abs(d["delta"] - delta) < 0.03 * delta
        assert math.isclose(d["delta_spacings"], d["delta"] / spacing)


def test_intervals_follow_midpoints_and_window(sod, x400):
    feats = feature_widths(x400, sod.sample(x400, T, X0)[0], sod, T, X0, "rho", WINDOW)
    pos = sod.wave_positions(T, X0)
    head, tail = pos[0]["x_head"], pos[0]["x_tail"]
    xc, xs = pos[1]["x_head"], pos[2]["x_head"]
    assert np.allclose(feats[0]["interval"], [0.5 * (head + tail), 0.5 * (tail + xc)])
    assert np.allclose(feats[1]["interval"], [0.5 * (tail + xc), 0.5 * (xc + xs)])
    assert np.allclose(feats[2]["interval"], [0.5 * (xc + xs), WINDOW[1]])


def test_perfect_profile(sod, x400):
    rho, u, p, e = sod.sample(x400, T, X0)
    spacing = x400[1] - x400[0]
    m = shock_tube_metrics(
        x400, rho, u, p, e, sod, T, X0, WINDOW, GAMMA, 0.01, DOMAIN, spacing=spacing
    )
    for k in ("l1_rho", "l1_u", "l1_p", "l1_e", "entropy_error", "precursor"):
        assert m[k] == 0.0
    assert m["r2_rho"] == 1.0 and m["r2_u"] == 1.0
    # a jump cannot be resolved below the particle spacing: "0" means a fraction of it
    for k in ("w_rt_rho", "w_cd_rho", "w_sw_rho", "w_rt_u", "w_cd_u", "w_sw_u"):
        assert 0.0 <= m[k] < 0.3 * spacing, k
    assert m["w_cd_u"] == 0.0  # the blip of a perfect profile
    json.dumps(m, allow_nan=False)


def test_velocity_blip_at_contact(sod, x400):
    rho, u, p, e = sod.sample(x400, T, X0)
    xc = sod.wave_positions(T, X0)[1]["x_head"]
    s, amp = 0.006, 0.05
    u = u + amp * sod.u_star * np.exp(-0.5 * ((x400 - xc - 0.001) / s) ** 2)
    feats = feature_widths(x400, u, sod, T, X0, "u", WINDOW)
    cd = feats[1]
    assert cd["wave"] == "contact" and cd["method"] == "blip" and cd["sigma"] is None
    fwhm = 2.0 * math.sqrt(2.0 * math.log(2.0)) * s
    assert abs(cd["width"] / fwhm - 1.0) < 0.03
    assert abs(cd["blip_amplitude"] / amp - 1.0) < 0.02
    assert abs(cd["delta"] - 0.001) < 0.1 * s
    m = shock_tube_metrics(x400, rho, u, p, e, sod, T, X0, WINDOW, GAMMA, 0.01, DOMAIN)
    assert math.isclose(m["w_cd_u"], cd["width"])


def test_blip_on_zero_velocity_uses_window_scale():
    # colliding flows: u* = 0 at the contact, so the amplitude uses max |u_exact|
    sol = solve((1.0, 1.0, 1.0), (1.0, -1.0, 1.0), GAMMA)
    x = np.linspace(-0.5, 0.5, 800)
    rho, u, p, e = sol.sample(x, 0.1, 0.0)
    u = u + 0.02 * np.exp(-0.5 * (x / 0.005) ** 2)
    feats = feature_widths(x, u, sol, 0.1, 0.0, "u", WINDOW)
    assert [d["wave"] for d in feats] == ["shock", "contact", "shock"]
    assert feats[1]["method"] == "blip"
    assert abs(feats[1]["blip_amplitude"] - 0.02) < 1e-3
    m = shock_tube_metrics(x, rho, u, p, e, sol, 0.1, 0.0, WINDOW, GAMMA, 0.01, DOMAIN)
    assert m["w_rt_rho"] is None and m["w_sw_rho"] is None and m["w_cd_u"] is not None
    assert len(m["widths"]["rho"]) == 3


@pytest.mark.parametrize("mirror", [False, True])
def test_precursor_bump_ahead_of_shock(sod, mirror):
    sol = sod if not mirror else solve((0.125, 0.0, 0.1), (1.0, 0.0, 1.0), GAMMA)
    x = np.linspace(DOMAIN[0], DOMAIN[1], 1001)
    u = sol.sample(x, T, X0)[1]
    xs = next(w["x_head"] for w in sol.wave_positions(T, X0) if w["kind"] == "shock")
    ahead = 1.0 if not mirror else -1.0
    h_max = 0.02
    assert precursor(x, u, sol, T, X0, *DOMAIN, h_max) == 0.0
    # a 1.2 % bump 0.06 ahead (above the 1 % threshold) and a 0.8 % one further
    # (below it): close on both sides, so the threshold is pinned near 1 %
    i = int(np.argmin(np.abs(x - (xs + ahead * 0.06))))
    j = int(np.argmin(np.abs(x - (xs + ahead * 0.09))))
    u[i] += 0.012 * abs(sol.u_star)
    u[j] += 0.008 * abs(sol.u_star)
    assert math.isclose(precursor(x, u, sol, T, X0, *DOMAIN, h_max), abs(x[i] - xs))
    # a disturbance inside the wall strip is ignored
    k = 3 if mirror else x.size - 4
    u[k] += 0.5
    assert math.isclose(precursor(x, u, sol, T, X0, *DOMAIN, h_max), abs(x[i] - xs))
    # behind the shock nothing counts
    u2 = sol.sample(x, T, X0)[1]
    u2[np.abs(x - (xs - ahead * 0.03)) < 0.01] += 0.1
    assert precursor(x, u2, sol, T, X0, *DOMAIN, h_max) == 0.0


def test_precursor_without_shock_is_nan():
    sol = solve((1.0, -1.0, 1.0), (1.0, 1.0, 1.0), GAMMA)
    x = np.linspace(-0.5, 0.5, 101)
    assert math.isnan(precursor(x, sol.sample(x, T, X0)[1], sol, T, X0, *DOMAIN, 0.01))


def test_entropy_error(sod, x400):
    rho, u, p, e = sod.sample(x400, T, X0)
    assert entropy_error(x400, rho, p, sod, T, X0, WINDOW, GAMMA) == 0.0
    # heating by 1 % in the fan changes the entropy function by 1 % there
    pos = sod.wave_positions(T, X0)
    fan = (x400 > pos[0]["x_head"]) & (x400 < pos[0]["x_tail"])
    p2 = np.where(fan, 1.01 * p, p)
    expect = np.sum((0.01 * p / rho**GAMMA)[fan]) / np.sum(in_window(x400, WINDOW))
    assert math.isclose(entropy_error(x400, rho, p2, sod, T, X0, WINDOW, GAMMA), expect)
    # a smeared contact contributes only without the exclusion bands
    xc = pos[1]["x_head"]
    rho3 = smoothed(sod, x400, 0.004)
    near = np.abs(x400 - xc) < 0.02
    rho3 = np.where(near, rho3, rho)
    assert entropy_error(x400, rho3, p, sod, T, X0, WINDOW, GAMMA) > 0.0
    assert entropy_error(x400, rho3, p, sod, T, X0, WINDOW, GAMMA, band=0.02) == 0.0


def test_shock_tube_metrics_keys_and_smoothed_values(sod, x400):
    sigma = 0.005
    rho = smoothed(sod, x400, sigma, k=0)
    u = smoothed(sod, x400, sigma, k=1)
    p = smoothed(sod, x400, sigma, k=2)
    e = p / ((GAMMA - 1.0) * rho)
    m = shock_tube_metrics(
        x400, rho, u, p, e, sod, T, X0, WINDOW, GAMMA, 0.01, DOMAIN, spacing=x400[1] - x400[0]
    )
    keys = {
        "l1_rho",
        "l1_u",
        "l1_p",
        "l1_e",
        "r2_rho",
        "r2_u",
        "w_rt_rho",
        "w_cd_rho",
        "w_sw_rho",
        "w_rt_u",
        "w_cd_u",
        "w_sw_u",
        "precursor",
        "entropy_error",
        "widths",
    }
    assert set(m) == keys
    for k in ("w_rt_rho", "w_cd_rho", "w_sw_rho", "w_rt_u", "w_sw_u"):
        assert abs(m[k] / (WIDTH_FACTOR * sigma) - 1.0) < 0.05, k
    assert m["w_cd_u"] < 0.3 * (x400[1] - x400[0])  # no velocity blip in a smoothed profile
    assert 0.9 < m["r2_rho"] < 1.0 and m["l1_rho"] > 0.0
    for k, v in m.items():
        if k != "widths":
            assert v is None or type(v) is float, k
    assert set(m["widths"]) == {"rho", "u"}
    json.dumps(m, allow_nan=False)


def test_non_finite_particles_and_unsorted_input(sod, x400):
    rng = np.random.default_rng(3)
    order = rng.permutation(x400.size)
    x = x400[order]
    rho = smoothed(sod, x400, 0.005)[order]
    rho[5] = np.nan
    feats = feature_widths(x, rho, sod, T, X0, "rho", WINDOW)
    for d in feats:
        assert abs(d["sigma"] / 0.005 - 1.0) < 0.05
    # a feature outside the window is reported as not measurable
    late = feature_widths(x, rho, sod, 0.3, X0, "rho", WINDOW)
    assert late[2]["method"] == "none" and late[2]["width"] is None
