"""The 2D Noh implosion (issue #15): closed form, metrics on synthetic profiles, set-up, tiny runs.

The closed form's mass balance and Rankine--Hugoniot jump are also checked
in tests/test_exact_scenes.py (1D, 2D and 3D); here the stream's own
equations, the 2D numbers, the metrics' windows and definitions on profiles
whose answers are known, the case's set-up, and one tiny run per scheme.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import quad

from psph_bench import config
from psph_bench.analysis import scenes
from psph_bench.cases import CASES
from psph_bench.cases import noh as noh_case
from psph_bench.errors import Infeasible
from psph_bench.exact import noh
from psph_bench.lattice import square_lattice
from psph_bench.schemes import SCHEMES
from tests.conftest import CONFIGS

GAMMA = 5.0 / 3.0
T = 0.6


def _cfg(*sets: str) -> dict:
    return config.load(CONFIGS / "noh.yaml", list(sets))


# ------------------------------------------------------------ closed form


def test_2d_numbers():
    post = noh.post_shock(GAMMA, 2)
    assert post["rho"] == pytest.approx(16.0) and post["P"] == pytest.approx(16.0 / 3.0)
    assert post["e"] == pytest.approx(0.5)  # all of the stream's kinetic energy, u0^2 / 2
    assert noh.shock_radius(T, GAMMA) == pytest.approx(0.2)
    rho, v_r, P = noh.profile(np.array([0.1, 0.3, 0.6]), T, GAMMA)
    np.testing.assert_allclose(rho, [16.0, 3.0, 2.0])
    np.testing.assert_allclose(v_r, [0.0, -1.0, -1.0])
    np.testing.assert_allclose(P, [16.0 / 3.0, 0.0, 0.0])


@pytest.mark.parametrize("r", [0.25, 0.4, 0.9])
def test_stream_solves_the_continuity_equation(r):
    """d rho / dt + (1/r) d(r rho v_r)/dr = 0 ahead of the shock (central differences)."""
    h = 1e-5
    drho_dt = (noh.pre_shock_density(r, T + h) - noh.pre_shock_density(r, T - h)) / (2 * h)

    def flux(s):
        return s * noh.pre_shock_density(s, T) * -1.0

    div = (flux(r + h) - flux(r - h)) / (2 * h) / r
    assert drho_dt + div == pytest.approx(0.0, abs=1e-8)


def test_shock_moves_as_the_mass_balance_demands():
    """The shocked disc grows by what the stream delivers: d/dt (rho_2 pi r_s^2) =
    2 pi r_s rho_1 (u0 + D), with rho_1 the stream's density at r_s."""
    D = noh.shock_speed(GAMMA)
    rs = noh.shock_radius(T, GAMMA)
    grow = 16.0 * 2.0 * math.pi * rs * D
    delivered = 2.0 * math.pi * rs * float(noh.pre_shock_density(rs, T)) * (1.0 + D)
    assert grow == pytest.approx(delivered, rel=1e-12)
    # and the disc of radius 1 + t holds, at t, the mass pi (1 + t)^2 once held
    mass, _ = quad(lambda s: noh.profile(s, T, GAMMA)[0] * 2 * math.pi * s, 0.0, 1.0,
                   points=[rs], epsabs=1e-12, epsrel=1e-12)
    assert mass == pytest.approx(math.pi * (1.0 + T) ** 2, rel=1e-10)


# ----------------------------------------------------- metrics, synthetic


def _lattice(n=400, half=0.7):
    x = square_lattice(n, n, (-half, -half), (half, half))
    return x, np.hypot(*x.T)


def _metrics(x, rho, **kw):
    kw.setdefault("r_max", 0.6)
    return scenes.noh_metrics(x, rho, T, gamma=GAMMA, **kw)


def test_plateau_and_centre_of_a_known_profile():
    """rho = 10 + 40 r inside the shock: the plateau mean is the area-weighted
    mean over 0.05 < r < 0.15, 10 + 40 (2/3)(b^3 - a^3)/(b^2 - a^2); the centre's
    minimum is the value at the innermost site and its mean the area mean over r < 0.05."""
    x, r = _lattice()
    rho = np.where(r < 0.2, 10.0 + 40.0 * r, noh.pre_shock_density(np.maximum(r, 1e-9), T))
    m = _metrics(x, rho)
    a, b = 0.05, 0.15
    assert m["plateau_rho"] == pytest.approx(10 + 40 * (2 / 3) * (b**3 - a**3) / (b**2 - a**2),
                                             rel=1e-3)
    assert m["centre_min_rho"] == pytest.approx(10.0 + 40.0 * r.min())
    assert m["centre_mean_rho"] == pytest.approx(10.0 + 40.0 * (2 / 3) * 0.05, rel=2e-3)
    assert m["l1_rho_preshock"] < 1e-14


def test_preshock_l1_sees_only_its_window():
    """Errors inside 1.5 r_s and beyond r_max are ignored; a 2 % excess inside
    the window counts in full, over exactly the window's particles."""
    x, r = _lattice()
    rho = noh.profile(r, T, GAMMA)[0]
    bad = np.where((r > 0.2) & (r < 0.3), 1.5, 1.0) * np.where(r > 0.6, 0.5, 1.0)
    assert _metrics(x, rho * bad)["l1_rho_preshock"] < 1e-14
    half = (r > 0.3) & (r < 0.45)
    m = _metrics(x, rho * np.where(half, 1.02, 1.0))
    inside = (r > 0.3) & (r < 0.6)
    assert m["l1_rho_preshock"] == pytest.approx(0.02 * half.sum() / inside.sum(), rel=1e-9)


@pytest.mark.parametrize("r_jump", [0.19, 0.2, 0.226])
def test_shock_radius_of_a_smeared_jump(r_jump):
    """A tanh jump from 16 to the stream, width 0.01: the half-jump level (10)
    is crossed within a bin of the jump's own half-level radius."""
    x, r = _lattice()
    rho_out = noh.pre_shock_density(np.maximum(r, 1e-9), T)
    s = 0.5 * (1.0 - np.tanh((r - r_jump) / 0.01))
    rho = rho_out + (16.0 - rho_out) * s
    m = _metrics(x, rho, dr=0.004)
    # the profile's own crossing of 10: solve 10 = rho_out + (16 - rho_out) s(r) near r_jump
    grid = np.linspace(r_jump - 0.03, r_jump + 0.03, 60001)
    ro = noh.pre_shock_density(grid, T)
    prof = ro + (16.0 - ro) * 0.5 * (1.0 - np.tanh((grid - r_jump) / 0.01))
    want = grid[np.argmin(np.abs(prof - 10.0))]
    assert m["shock_radius"] == pytest.approx(want, abs=0.004)


# ------------------------------------------------------------------ set-up


def test_preset_is_the_scene():
    cfg = _cfg()
    assert cfg["case"] == "noh" and CASES["noh"] is noh_case
    assert cfg["dimension"] == 2 and cfg["gamma"] == pytest.approx(GAMMA, rel=1e-15)
    assert cfg["t_end"] == T and cfg["lattice"] == "square"
    assert set(cfg["schemes"]) == set(SCHEMES)


@pytest.mark.parametrize("n,lattice", [(4418, "square"), (17671, "square"), (4418, "hexagonal")])
def test_setup_is_the_cold_convergent_stream(n, lattice):
    p = noh_case.setup(_cfg(f"particles.n={n}", f"lattice={lattice}", "t_end=0.3"), "mpm")
    r = np.hypot(*p.x.T)
    assert abs(p.x.shape[0] - n) < 0.02 * n  # the nearest lattice cut to the disc
    assert np.all(r < noh_case.RADIUS) and p.periodic == (False, False) and not p.walls
    assert np.ptp(p.m) == 0.0 and p.energy and p.damping_time == 0.0
    # the mass is the disc's to within the lattice's ragged edge
    assert p.m.sum() == pytest.approx(math.pi * noh_case.RADIUS**2, rel=0.02)
    moving = r > 0
    np.testing.assert_allclose(p.v[moving], -p.x[moving] / r[moving, None], rtol=1e-14)
    assert np.all(p.v[~moving] == 0.0)  # a site on the origin starts at rest
    np.testing.assert_allclose(np.sum(p.m[:, None] * p.v, axis=0), 0.0, atol=1e-12)
    rho_lattice = p.m / p.spacing**2
    P = (GAMMA - 1.0) * rho_lattice * p.e
    np.testing.assert_allclose(P, noh_case.P_COLD, rtol=1e-12)
    assert sorted(p.ids) == list(range(p.x.shape[0]))


def test_anchor_resolution_is_pysphs_spacing():
    assert noh_case.positions(_cfg("particles.n=17671"))[2] == pytest.approx(0.02)
    assert noh_case.positions(_cfg())[2] == pytest.approx(0.04)


def test_a_run_whose_edge_reaches_the_window_is_infeasible():
    with pytest.raises(Infeasible, match="free edge"):
        noh_case.setup(_cfg("t_end=0.8"), "mpm")
    with pytest.raises(Infeasible, match="free edge"):
        noh_case.setup(_cfg("particles.n=300"), "mpm")


# --------------------------------------------------------------- tiny runs

#: A coarse disc (dx = 0.06, 20 neighbours) run to t = 0.45 (r_s = 0.15).
TINY = ["particles.n=1963", "t_end=0.45", "neighbours.mpm=20", "neighbours.gsph=20",
        "output.snapshots=2"]


TINY_MEASURED = {"mpm": (10.86, 0.1753), "gsph": (10.68, 0.1708)}  # plateau_rho, shock_radius


@pytest.mark.parametrize("scheme", list(SCHEMES))
def test_tiny_run(cli, tmp_path, scheme):
    """MPM and GSPH finish with a shock near r_s; P-SPH's cold gas turns to negative
    pressure before the shock forms (docs/scenes.md, Noh), which the run must say."""
    args = ["run", CONFIGS / "noh.yaml", "--scheme", scheme, "--results", tmp_path, "--json",
            "--quiet"]
    for s in TINY:
        args += ["--set", s]
    res = cli(*args)
    assert res.exit_code == 0, res.output
    s = json.loads(res.output.strip().splitlines()[-1])
    assert s["momentum_error"] < 1e-10
    if scheme == "psph":
        assert s["status"] == "unstable" and "negative" in s["status_reason"], s["status_reason"]
        assert 0.0 < s["t_reached"] < 0.45
        return
    assert s["status"] in ("stable", "inaccurate"), s["status_reason"]
    assert s["t_reached"] == pytest.approx(0.45)
    m = s["metrics"]
    # (r < r_s/4 = 0.025 holds no particle this coarse: centre_min_rho is null)
    for k in ("plateau_rho", "l1_rho_preshock", "shock_radius"):
        assert isinstance(m[k], float) and math.isfinite(m[k]), k
    assert 0.5 * m["shock_radius_exact"] < m["shock_radius"] < 2.0 * m["shock_radius_exact"]
    assert m["plateau_rho"] > 4.0  # compressed well beyond the stream's 4 at the shock
    # This coarse run is far from the exact 16 and r_s = 0.15, so the bounds
    # above are the physics'; the measured values (2026-12-25, source
    # 55feb3290e) are pinned to 5 % as a regression check: the stream at
    # 0.8 instead of 1 (36 % less kinetic energy) gave 10.2 / 10.0 and
    # 0.145 / 0.133, inside the bounds above.
    plateau, radius = TINY_MEASURED[scheme]
    assert m["plateau_rho"] == pytest.approx(plateau, rel=0.05)
    assert m["shock_radius"] == pytest.approx(radius, rel=0.05)
