"""Exact Riemann solver (Toro ch. 4) and the compiled per-pair solvers."""

import json
import math

import numpy as np
import pytest

from psph_bench.exact.riemann import (
    RiemannSolution,
    VacuumError,
    exact_json,
    hllc_pu,
    pressure_function,
    solve,
    star_pu,
)

# Toro, Riemann Solvers (3rd ed.), table 4.3 (gamma = 1.4) and the paper's gamma = 1.46.
TORO = [
    ((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.4, 0.30313, 0.92745),
    ((1.0, -2.0, 0.4), (1.0, 2.0, 0.4), 1.4, 0.00189, 0.0),
    ((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01), 1.4, 460.894, 19.5975),
    ((1.0, 0.0, 0.01), (1.0, 0.0, 100.0), 1.4, 46.0950, -6.19633),
    ((5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.0950), 1.4, 1691.64, 8.68975),
    ((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.46, 0.300765, 0.905878),
    ((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01), 1.46, 457.073, 19.2766),
]

PATTERNS = [
    # (left, right, gamma, kinds of (left, right) waves)
    ((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.4, ("rarefaction", "shock")),
    ((0.125, 0.0, 0.1), (1.0, 0.0, 1.0), 1.4, ("shock", "rarefaction")),
    ((1.0, -2.0, 0.4), (1.0, 2.0, 0.4), 1.4, ("rarefaction", "rarefaction")),
    ((1.0, 2.0, 0.4), (1.0, -2.0, 0.4), 1.4, ("shock", "shock")),
    ((5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.0950), 1.4, ("shock", "shock")),
    ((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01), 1.46, ("rarefaction", "shock")),
    ((1.0, 0.75, 1.0), (0.125, 0.0, 0.1), 1.4, ("rarefaction", "shock")),
    ((1.0, 0.5, 1.0), (0.5, 0.5, 1.0), 1.67, ("rarefaction", "rarefaction")),
]


def _close(a, b, rel=1e-5, abs_=1e-6):
    return math.isclose(a, b, rel_tol=rel, abs_tol=abs_)


@pytest.mark.parametrize("left,right,gamma,p_ref,u_ref", TORO)
def test_star_states_match_toro(left, right, gamma, p_ref, u_ref):
    sol = solve(left, right, gamma)
    # ~5 significant digits; Toro quotes test 2's p* = 0.00189 to 3 (hence the abs tolerance)
    assert _close(sol.p_star, p_ref, rel=1.0e-5, abs_=5.0e-6)
    assert _close(sol.u_star, u_ref, rel=1.0e-5, abs_=1.0e-8)


def test_sod_star_densities_and_wave_speeds():
    sol = solve((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.4)
    assert _close(sol.rho_star_left, 0.42632, rel=3e-5)
    assert _close(sol.rho_star_right, 0.26557, rel=3e-5)
    rare, contact, shock = sol.waves
    assert (rare.kind, rare.side) == ("rarefaction", "left")
    assert _close(rare.speed_head, -math.sqrt(1.4), rel=1e-12)
    assert _close(rare.speed_tail, -0.07027, rel=1e-3)
    assert contact.kind == "contact" and contact.speed_head == contact.speed_tail == sol.u_star
    assert shock.kind == "shock" and _close(shock.speed_head, 1.75216, rel=1e-5)


@pytest.mark.parametrize("left,right,gamma,kinds", PATTERNS)
def test_every_pattern(left, right, gamma, kinds):
    sol = solve(left, right, gamma)
    assert sol.pattern == kinds
    pos = sol.wave_positions(0.1, 0.0)
    assert [w["kind"] for w in pos][1] == "contact"
    edges = []
    for w in pos:
        if w["kind"] == "rarefaction":
            # head runs into the undisturbed gas
            if w["side"] == "left":
                assert w["x_head"] <= w["x_tail"]
            else:
                assert w["x_head"] >= w["x_tail"]
            edges += sorted([w["x_head"], w["x_tail"]])
        else:
            assert w["x_head"] == w["x_tail"]
            edges.append(w["x_head"])
    assert edges == sorted(edges)
    # far field is undisturbed, star region between
    x = np.array([-1e3, 1e3])
    rho, u, p, e = sol.sample(x, 0.1, 0.0)
    assert np.allclose([rho[0], u[0], p[0]], left)
    assert np.allclose([rho[1], u[1], p[1]], right)
    assert np.allclose(e, p / ((gamma - 1.0) * rho))
    xc = pos[1]["x_head"]
    rho, u, p, _ = sol.sample(np.array([xc - 1e-9, xc + 1e-9]), 0.1, 0.0)
    assert np.allclose(p, sol.p_star) and np.allclose(u, sol.u_star)
    assert np.allclose(rho, [sol.rho_star_left, sol.rho_star_right])


def _rh_fluxes(rho, u, p, S, gamma):
    w = u - S
    h = gamma / (gamma - 1.0) * p / rho
    return np.array([rho * w, rho * w * w + p, rho * w * (h + 0.5 * w * w)])


@pytest.mark.parametrize("left,right,gamma,kinds", PATTERNS)
def test_rankine_hugoniot_across_shocks(left, right, gamma, kinds):
    sol = solve(left, right, gamma)
    t = 0.05
    for w in sol.waves:
        if w.kind != "shock":
            continue
        xs = w.speed_head * t
        eps = 1e-9 * max(1.0, abs(xs))
        rho, u, p, _ = sol.sample(np.array([xs - eps, xs + eps]), t, 0.0)
        assert not np.isclose(rho[0], rho[1])
        a = _rh_fluxes(rho[0], u[0], p[0], w.speed_head, gamma)
        b = _rh_fluxes(rho[1], u[1], p[1], w.speed_head, gamma)
        scale = np.abs(np.array([rho[0] * w.speed_head, p.max(), p.max() * abs(w.speed_head)]))
        assert np.all(np.abs(a - b) <= 1e-8 * (np.abs(a) + scale))


@pytest.mark.parametrize("left,right,gamma,kinds", PATTERNS)
def test_fans_are_isentropic_and_continuous(left, right, gamma, kinds):
    sol = solve(left, right, gamma)
    t = 0.1
    for w in sol.waves:
        if w.kind != "rarefaction":
            continue
        state = sol.left if w.side == "left" else sol.right
        lo, hi = sorted((w.speed_head * t, w.speed_tail * t))
        x = np.linspace(lo, hi, 101)
        rho, u, p, _ = sol.sample(x, t, 0.0)
        assert np.allclose(p / rho**gamma, state[2] / state[0] ** gamma, rtol=1e-10)
        c = np.sqrt(gamma * p / rho)
        sgn = 1.0 if w.side == "left" else -1.0
        invariant = u + sgn * 2.0 * c / (gamma - 1.0)
        assert np.allclose(invariant, invariant[0], rtol=1e-10, atol=1e-12)
        # continuity at both edges
        eps = 1e-10
        for edge in (lo, hi):
            a = np.array(sol.sample(np.array([edge - eps, edge + eps]), t, 0.0)[:3])
            assert np.allclose(a[:, 0], a[:, 1], rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("left,right,gamma,kinds", PATTERNS)
def test_mirror_symmetry(left, right, gamma, kinds):
    sol = solve(left, right, gamma)
    mirrored = solve((right[0], -right[1], right[2]), (left[0], -left[1], left[2]), gamma)
    assert _close(mirrored.p_star, sol.p_star, rel=1e-10, abs_=1e-14)
    assert _close(mirrored.u_star, -sol.u_star, rel=1e-10, abs_=1e-12)
    assert mirrored.pattern == sol.pattern[::-1]
    x = np.linspace(-0.5, 0.5, 201)
    a = sol.sample(x, 0.1, 0.0)
    b = mirrored.sample(-x, 0.1, 0.0)
    inner = np.abs(x) > 0  # (discontinuities may sit on a sample point)
    for fa, fb, sign in zip(a, b, (1, -1, 1, 1), strict=True):
        agree = np.isclose(fa, sign * fb, rtol=1e-9, atol=1e-12)
        assert agree[inner].mean() > 0.98


def test_vacuum_raises_with_condition_values():
    with pytest.raises(VacuumError) as info:
        solve((1.0, -5.0, 0.4), (1.0, 5.0, 0.4), 1.4)
    msg = str(info.value)
    assert "(2/(gamma-1))(cL+cR)" in msg and "uR-uL" in msg and "10" in msg
    assert isinstance(info.value, ValueError)
    p, u = star_pu(1.0, -5.0, 0.4, 1.0, 5.0, 0.4, 1.4, 1e-6, 20)
    assert p == 0.0 and u == 0.0
    with pytest.raises(ValueError):
        solve((1.0, 0.0, -1.0), (1.0, 0.0, 1.0), 1.4)


def test_star_pu_matches_solve_on_random_states():
    rng = np.random.default_rng(12345)
    n_checked = 0
    for _ in range(400):
        rhoL, rhoR, pL, pR = 10.0 ** rng.uniform(-3, 3, 4)
        uL, uR = rng.uniform(-1.0, 1.0, 2) * np.sqrt(max(pL / rhoL, pR / rhoR)) * 3.0
        gamma = rng.choice([1.4, 1.46, 5.0 / 3.0])
        try:
            sol = solve((rhoL, uL, pL), (rhoR, uR, pR), gamma)
        except VacuumError:
            p, u = star_pu(rhoL, uL, pL, rhoR, uR, pR, gamma, 1e-6, 20)
            assert p == 0.0 and np.isfinite(u)
            continue
        # GSPH's settings: tolerance 1e-6, at most 20 Newton iterations
        p, u = star_pu(rhoL, uL, pL, rhoR, uR, pR, gamma, 1e-6, 20)
        assert np.isfinite(p) and np.isfinite(u) and p > 0.0
        assert _close(p, sol.p_star, rel=1e-6, abs_=0.0)
        vscale = abs(uL) + abs(uR) + np.sqrt(gamma * pL / rhoL) + np.sqrt(gamma * pR / rhoR)
        assert abs(u - sol.u_star) <= 1e-6 * vscale
        n_checked += 1
    assert n_checked > 200


def test_pressure_function_derivative():
    for p_k, rho_k in ((1.0, 1.0), (0.1, 0.125)):
        c_k = math.sqrt(1.4 * p_k / rho_k)
        for p in (0.05, 0.3, 0.9, 2.0):
            f, df = pressure_function(p, rho_k, p_k, c_k, 1.4)
            h = 1e-6 * p
            fp, _ = pressure_function(p + h, rho_k, p_k, c_k, 1.4)
            fm, _ = pressure_function(p - h, rho_k, p_k, c_k, 1.4)
            assert math.isclose(df, (fp - fm) / (2 * h), rel_tol=1e-6)
        assert pressure_function(p_k, rho_k, p_k, c_k, 1.4)[0] == 0.0


@pytest.mark.parametrize("gamma", [1.4, 5.0 / 3.0, 7.0])
def test_rarefaction_series_is_pow_to_round_off(gamma):
    """Near p = p_K the rarefaction's (p/p_K)^z - 1 is a binomial series
    (riemann._pow1m, |x| < _SERIES_X): within a few ulp of expm1(z log1p x)
    on both sides of the switch; and star_pu's per-solve form of the wave
    (riemann._wave) is pressure_function to round-off, on both branches."""
    from psph_bench.exact import riemann as R

    z = (gamma - 1.0) / (2.0 * gamma)
    xs = np.concatenate([-np.logspace(-14, np.log10(R._SERIES_X), 200) * (1 - 1e-12),
                         np.logspace(-14, np.log10(R._SERIES_X), 200) * (1 - 1e-12)])
    for x in xs:
        ref = math.expm1(z * math.log1p(x))
        assert abs(R._pow1m(x, z) - ref) <= 1e-15 * abs(ref)
    p_k, rho_k = 0.7, 0.9
    c_k = math.sqrt(gamma * p_k / rho_k)
    A, B = 2.0 / ((gamma + 1.0) * rho_k), (gamma - 1.0) / (gamma + 1.0) * p_k
    for p in p_k * np.concatenate([np.linspace(0.05, 3.0, 60), 1 + np.linspace(-0.02, 0.02, 41)]):
        # Toro's eqs. 4.6-4.8 and 4.37 as printed, with pow
        if p > p_k:
            q = math.sqrt(A / (B + p))
            f, df = (p - p_k) * q, q * (1.0 - 0.5 * (p - p_k) / (B + p))
        else:
            f = 2.0 * c_k / (gamma - 1.0) * ((p / p_k) ** z - 1.0)
            df = (p / p_k) ** (-(gamma + 1.0) / (2.0 * gamma)) / (rho_k * c_k)
        for g, dg in (pressure_function(p, rho_k, p_k, c_k, gamma),
                      R._wave(p, p_k, c_k, A, B, 1.0 / p_k, 1.0 / (rho_k * c_k), z,
                              2.0 / (gamma - 1.0))):
            assert g == pytest.approx(f, rel=1e-13, abs=1e-15 * c_k)
            assert dg == pytest.approx(df, rel=1e-13)


def _toro_two_rarefaction(rhoL, uL, pL, rhoR, uR, pR, gamma):
    """Toro's eq. 4.46 as printed (pow throughout): p* and u* of two rarefactions."""
    z = (gamma - 1.0) / (2.0 * gamma)
    cL, cR = math.sqrt(gamma * pL / rhoL), math.sqrt(gamma * pR / rhoR)
    p = ((cL + cR - 0.5 * (gamma - 1.0) * (uR - uL)) / (cL / pL**z + cR / pR**z)) ** (1.0 / z)
    plr = (pL / pR) ** z
    u = (plr * uL / cL + uR / cR + 2.0 * (plr - 1.0) / (gamma - 1.0)) / (plr / cL + 1.0 / cR)
    return p, u, cL + cR


@pytest.mark.parametrize("gamma", [1.1, 1.4, 5.0 / 3.0])
def test_two_rarefactions_are_closed_form(gamma):
    """Both waves rarefactions: star_pu returns Toro's closed form (eq. 4.46,
    riemann._two_rarefaction) without iterating (max_iter 0), to round-off,
    on both sides of the series switch (near-equal states, a smooth flow's
    pairs) and for gamma = 1.1, where 1/z = 22 takes pow."""
    rng = np.random.default_rng(7)
    cases = [(1.0, -2.0, 0.4, 1.0, 2.0, 0.4)]  # Toro's test 2 (the 123 problem)
    for _ in range(300):
        pL = 10.0 ** rng.uniform(-2, 2)
        ratio = 1.0 + 10.0 ** rng.uniform(-9, 0) * rng.choice([-1.0, 1.0])
        rhoL, rhoR = 10.0 ** rng.uniform(-1, 1, 2)
        c = math.sqrt(gamma * pL / rhoL)
        du = c * 10.0 ** rng.uniform(-8, 0)  # expanding: u_R > u_L
        cases.append((rhoL, -0.5 * du, pL, rhoR, 0.5 * du, pL * ratio))
    n_closed = 0
    for st in cases:
        p_ref, u_ref, cs = _toro_two_rarefaction(*st, gamma)
        if p_ref >= min(st[2], st[5]):
            continue  # one wave is a shock: not this case
        p, u = star_pu(*st, gamma, 1e-6, 0)
        assert p == pytest.approx(p_ref, rel=1e-12)
        assert abs(u - u_ref) <= 1e-12 * cs
        assert (p, u) == star_pu(*st, gamma, 1e-6, 20)
        n_closed += 1
    assert n_closed > 100
    p, u = star_pu(*cases[0], 1.4, 1e-6, 0)
    assert p == pytest.approx(0.00189, abs=5e-6) and abs(u) < 1e-14  # Toro's table 4.3


@pytest.mark.parametrize(
    "left,right",
    [
        ((1.0, 0.0, 1.0), (0.8, 0.0, 0.75)),
        ((1.0, 0.0, 1.0), (0.7, 0.0, 0.65)),
        ((0.7, 0.1, 0.65), (1.0, 0.0, 1.0)),
        ((1.0, 0.05, 1.0), (1.0, -0.05, 1.0)),
    ],
)
def test_hllc_close_to_exact_for_mild_sod_like_jumps(left, right):
    sol = solve(left, right, 1.4)
    p, u = hllc_pu(*left, *right, 1.4)
    assert math.isclose(p, sol.p_star, rel_tol=0.03)
    vscale = math.sqrt(1.4 * left[2] / left[0])
    assert abs(u - sol.u_star) <= 0.03 * max(abs(sol.u_star), 0.1 * vscale)


def test_hllc_exact_for_isolated_shock_and_contact():
    # Batten's wave speeds make HLLC exact for an isolated shock and contact
    sol = solve((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.4)
    post = (sol.rho_star_right, sol.u_star, sol.p_star)
    p, u = hllc_pu(*post, 0.125, 0.0, 0.1, 1.4)
    assert _close(p, sol.p_star, rel=1e-10) and _close(u, sol.u_star, rel=1e-10)
    p, u = hllc_pu(1.0, 0.3, 2.0, 0.2, 0.3, 2.0, 1.4)
    assert _close(p, 2.0, rel=1e-12) and _close(u, 0.3, rel=1e-12)
    # full Sod: HLLC's single star state is a cruder estimate (documented)
    p, _ = hllc_pu(1.0, 0.0, 1.0, 0.125, 0.0, 0.1, 1.4)
    assert 0.1 < p < sol.p_star


def test_compiled_solvers_never_raise_on_bad_input():
    for args in [
        (0.0, 0.0, 1.0, 1.0, 0.0, 1.0),
        (1.0, 0.0, -1.0, 1.0, 0.0, 1.0),
        (1.0, 0.0, np.nan, 1.0, 0.0, 1.0),
    ]:
        p, u = star_pu(*args, 1.4, 1e-6, 20)
        assert p == 0.0
        p, u = hllc_pu(*args, 1.4)
        assert p == 0.0


def test_exact_json():
    sol = solve((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 1.4)
    d = exact_json(sol, 0.2, 0.1, (-0.5, 0.5), 11)
    assert set(d) == {
        "gamma",
        "t",
        "p_star",
        "u_star",
        "rho_star_left",
        "rho_star_right",
        "waves",
        "x",
        "rho",
        "u",
        "p",
    }
    assert d["x"][0] == -0.5 and d["x"][-1] == 0.5 and len(d["rho"]) == 11
    assert [w["kind"] for w in d["waves"]] == ["rarefaction", "contact", "shock"]
    assert set(d["waves"][0]) == {"kind", "x_head", "x_tail"}
    assert math.isclose(d["waves"][2]["x_head"], 0.1 + 0.2 * sol.waves[2].speed_head)
    json.dumps(d, allow_nan=False)
    assert isinstance(sol, RiemannSolution)
