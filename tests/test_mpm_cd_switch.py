"""MPM's Cullen-Dehnen switch (``mpm.switch: cullen_dehnen``).

alpha_loc = alpha_max H^2 A / (c^2 + H^2 A) with A = xi max(-d(div v)/dt, 0):
zero in steady compression or expansion, up where compression grows; alpha
jumps up to alpha_loc and decays in tau = H/(C c) otherwise. The curl that
enters xi is checked on a shear flow with a known curl; the pair force stays
symmetric (momentum to round-off) and Sod keeps its energy.
"""

from __future__ import annotations

import numpy as np
import pytest

from psph_bench import config
from psph_bench.cases import shock_tube as riemann
from psph_bench.schemes import SCHEMES, mpm
from psph_bench.solver import Particles, Simulation
from tests.conftest import CONFIGS
from tests.test_mpm_switch import _cfg, _uniform_at_rest
from tests.test_schemes import _lattice

CD = "mpm.switch=cullen_dehnen"


def test_alpha_loc_by_hand():
    div = np.array([-2.0, -2.0, 1.0, -3.0])
    prev = np.array([-1.0, -2.0, 0.5, -1.0])  # growing, steady, expanding, growing
    H, c, dt = np.array([0.1, 0.1, 0.1, 0.2]), np.array([1.0, 1.0, 1.0, 2.0]), 0.5
    got = mpm.cd_alpha_loc(div, prev, dt, np.zeros(0), H, c, 1.0)
    A = np.array([2.0, 0.0, 0.0, 4.0])  # -d(div v)/dt where compression grows
    np.testing.assert_allclose(got, H**2 * A / (c**2 + H**2 * A), rtol=1e-15)
    assert got[1] == 0.0 and got[2] == 0.0
    # Shear: xi = div^2/(div^2 + curl^2) scales A down; all shear, no trigger.
    curl = np.array([2.0, 0.0, 0.0, 1e12])
    got = mpm.cd_alpha_loc(div, prev, dt, curl, H, c, 0.8)
    xi0 = 4.0 / (4.0 + 4.0)
    assert got[0] == pytest.approx(0.8 * 0.01 * xi0 * 2.0 / (1.0 + 0.01 * xi0 * 2.0), rel=1e-14)
    assert got[3] < 1e-20


def test_update_jumps_up_and_decays_exactly():
    al = np.array([0.2, 0.9, 0.5, 0.1])
    loc = np.array([0.7, 0.3, 0.0, 0.05])
    inv_tau = np.array([10.0, 10.0, 10.0, 10.0])
    out = mpm.advance_alpha_cd(al, loc, inv_tau, 0.1, 1.0, 0.03)
    assert out[0] == 0.7  # alpha_loc above alpha: the jump
    target = np.maximum(loc[1:], 0.1)
    np.testing.assert_allclose(out[1:], target + (al[1:] - target) * np.exp(-0.3), rtol=1e-14)
    assert out[3] == 0.1  # at alpha_min it stays
    assert np.all((out >= 0.1) & (out <= 1.0))


def test_alpha_decays_at_rest_with_tau():
    cfg = _cfg(1, CD, "gamma=1.4", "mpm.alpha_min=0.1", "mpm.switch_decay=0.1")
    sim = Simulation(cfg, SCHEMES["mpm"], _uniform_at_rest(64))
    tau = sim.H / (0.1 * sim.c)  # Cullen & Dehnen's h is the support radius H
    seen = []
    sim.run(2.0 * float(tau[0]), [], lambda s: None,
            on_step=lambda s: seen.append((s.t, s.params.alpha_i.copy())))
    assert len(seen) > 20 and np.all(sim.params.alpha_loc < 1e-12)  # round-off only
    for t, al in seen:
        np.testing.assert_allclose(al, 0.1 + 0.9 * np.exp(-t / tau), rtol=1e-9)


def test_curl_of_a_shear_flow():
    """v_x = A sin(2 pi y / L) in a periodic box: div v = 0, curl v = -2 pi A/L cos(2 pi y/L)."""
    n = 24  # a regular hexagonal lattice, 24 x 24 in a periodic box
    a = 1.0 / n
    box = np.array([1.0, n * a * np.sqrt(3) / 2])
    jj, ii = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    x = np.stack([(ii + 0.5 * (jj % 2) + 0.25) * a, (jj + 0.5) * a * np.sqrt(3) / 2],
                 axis=-1).reshape(-1, 2)
    L, amp, N = box[1], 0.05, x.shape[0]
    v = np.zeros_like(x)
    v[:, 0] = amp * np.sin(2 * np.pi * x[:, 1] / L)
    p = Particles(x=x, v=v, m=np.full(N, np.prod(box) / N), e=np.ones(N),
                  spacing=np.full(N, np.sqrt(np.prod(box) / N)), dim=2, box_lo=np.zeros(2),
                  box_hi=box, periodic=(True, True), walls=False, energy=True, rho0=None,
                  ids=np.arange(N))
    sim = Simulation(_cfg(2, CD), SCHEMES["mpm"], p)
    peak = 2 * np.pi * amp / L
    exact = np.abs(peak * np.cos(2 * np.pi * sim.x[:, 1] / L))
    assert np.ptp(exact) > 0.8 * peak  # the lattice samples the whole cosine
    assert np.max(np.abs(sim.params.curl - exact)) < 0.03 * peak
    assert np.max(np.abs(sim.params.div)) < 1e-10 * peak  # no compression in a shear flow


@pytest.mark.parametrize("dim,n_side", [(1, 64), (2, 16)])
def test_momentum_round_off_with_cd(dim, n_side):
    sim = Simulation(_cfg(dim, CD), SCHEMES["mpm"], _lattice(dim, n_side, seed=3, periodic=True))
    sim.params.alpha_i[:] = np.random.default_rng(7).uniform(0.1, 1.0, sim.n)
    sim.evaluate_forces()
    F = sim.m[:, None] * sim.a
    assert np.all(np.abs(F.sum(axis=0)) <= 1e-13 * np.abs(F).sum(axis=0))


def test_sod_alpha_at_the_shock_and_energy():
    cfg = config.load(CONFIGS / "sod.yaml", ["gamma=1.4", CD])
    sim = Simulation(cfg, SCHEMES["mpm"], riemann.setup(cfg, "mpm"))
    sim.run(cfg["t_end"], [0.0, cfg["t_end"]], lambda s: None)
    assert abs(sim.energies()["E_tot"] - sim.E0) / sim.E0 < 1e-5  # KDK error, measured ~1.5e-6
    x, al = sim.x[:, 0], sim.params.alpha_i
    shock = riemann.exact(cfg).waves[2]
    x_sh = cfg["x0"] + shock.speed_head * cfg["t_end"]
    Hs = float(np.median(sim.H[np.abs(x - x_sh) < 0.03]))
    assert abs(x[np.argmax(al)] - x_sh) < 3 * Hs and al.max() > 0.5
    assert np.all(np.abs(al[x < -0.3] - 0.1) < 1e-3)  # the undisturbed dense gas
    rho = riemann.exact(cfg).sample(x, cfg["t_end"], cfg["x0"])[0]
    w = (x > -0.4) & (x < 0.4)
    assert float(np.mean(np.abs(sim.rho[w] - rho[w]))) < 3.5e-3
