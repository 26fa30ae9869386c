"""MPM's ``mpm.dissipation_kernel``: the kernel gradient of the viscosity and
conductivity terms, ``mean`` (0.5 (F_i(H_i)/Omega_i + F_j(H_j)/Omega_j),
docs/schemes.md; the default) or ``hbar`` (F(r, (H_i + H_j)/2) without Omega,
PySPH's form). Either keeps the pair force symmetric; ``hbar`` is checked
against the pair terms written out by hand.
"""

from __future__ import annotations

import numpy as np
import pytest

from psph_bench import config, kernels
from psph_bench.cases import shock_tube as riemann
from psph_bench.config import ConfigError
from psph_bench.schemes import SCHEMES
from psph_bench.solver import Particles, Simulation
from tests.conftest import CONFIGS
from tests.test_schemes import NGB, _lattice

HBAR = "mpm.dissipation_kernel=hbar"


def _cfg(dim: int, *sets: str) -> dict:
    base = CONFIGS / ("sod.yaml" if dim == 1 else "settling.yaml")
    return config.load(base, [f"neighbours.mpm={NGB[dim]['mpm']}", *sets])


def _pair(*sets: str, m=(0.01, 0.012)) -> Simulation:
    cfg = _cfg(1, *sets)
    cfg["stability"]["h_bound_fraction"] = 1.0  # an isolated pair sits at its H bound
    p = Particles(x=np.array([[0.40], [0.46]]), v=np.array([[0.3], [-0.2]]),
                  m=np.array(m), e=np.array([1.0, 1.5]),
                  spacing=np.array([0.03, 0.03]), dim=1, box_lo=np.array([0.0]),
                  box_hi=np.array([1.0]), periodic=(False,), walls=False, energy=True,
                  ids=np.arange(2))
    return Simulation(cfg, SCHEMES["mpm"], p)


def test_hbar_pair_terms_by_hand():
    """The dissipative part (the run minus the same run with alpha = alpha_u = 0)
    equals the viscosity and conduction written out with F(r, Hbar)."""
    on = _pair(HBAR, "mpm.alpha=1.0", "mpm.alpha_u=1.0", "mpm.beta=2.0")
    off = _pair(HBAR, "mpm.alpha=0.0", "mpm.alpha_u=0.0")
    assert np.array_equal(on.H, off.H) and on.H[0] != on.H[1]  # unequal H: the forms differ
    dx = on.x[0, 0] - on.x[1, 0]
    r = abs(dx)
    vr = (on.v[0, 0] - on.v[1, 0]) * dx / r
    assert vr < 0.0  # approaching, so the viscosity acts
    Hb = 0.5 * (on.H[0] + on.H[1])
    F = float(kernels.dWdr(np.array([r]), Hb, 1, on.kid)[0])
    rho_bar = 0.5 * (on.rho[0] + on.rho[1])
    c = on.c
    k = 1.0 * 0.5 * (c[0] + c[1] - 2.0 * vr) / rho_bar * F
    cond = np.sqrt(abs(on.P[0] - on.P[1]) / rho_bar) / rho_bar * F
    for i, j in ((0, 1), (1, 0)):
        acc = on.m[j] * k * vr * (on.x[i, 0] - on.x[j, 0]) / r
        heat = on.m[j] * (-0.5 * k * vr * vr + cond * (on.e[i] - on.e[j]))
        assert on.a[i, 0] - off.a[i, 0] == pytest.approx(acc, rel=1e-12)
        assert on.dedt[i] - off.dedt[i] == pytest.approx(heat, rel=1e-12)
    # the viscous heating is positive, conduction takes e from hot (1) to cold (0)
    assert on.dedt[1] - off.dedt[1] < -on.m[0] * 0.5 * k * vr * vr


def test_hbar_pair_force_bitwise_antisymmetric():
    sim = _pair(HBAR, m=(0.01, 0.01))  # equal masses: m_i m_j s is then one product
    F = sim.m[:, None] * sim.a
    assert F[0, 0] != 0.0 and F[0, 0] == -F[1, 0]
    ref = _pair(m=(0.01, 0.01))
    assert not np.array_equal(ref.a, sim.a)  # the option changes the terms


@pytest.mark.parametrize("dim,n_side", [(1, 64), (2, 16)])
def test_momentum_round_off_with_hbar(dim, n_side):
    sim = Simulation(_cfg(dim, HBAR), SCHEMES["mpm"],
                     _lattice(dim, n_side, seed=3, periodic=True))
    F = sim.m[:, None] * sim.a
    total = np.abs(F.sum(axis=0))
    scale = np.abs(F).sum(axis=0)
    assert np.all(total <= 1e-13 * scale), (total, scale)


def test_sod_energy_and_accuracy_with_hbar():
    cfg = config.load(CONFIGS / "sod.yaml", ["gamma=1.4", HBAR])
    sim = Simulation(cfg, SCHEMES["mpm"], riemann.setup(cfg, "mpm"))
    sim.run(cfg["t_end"], [0.0, cfg["t_end"]], lambda s: None)
    assert abs(sim.energies()["E_tot"] - sim.E0) / sim.E0 < 1e-5  # KDK error, measured ~1.5e-6
    x = sim.x[:, 0]
    rho = riemann.exact(cfg).sample(x, cfg["t_end"], cfg["x0"])[0]
    w = (x > -0.4) & (x < 0.4)
    assert float(np.mean(np.abs(sim.rho[w] - rho[w]))) < 3.0e-3


def test_bad_dissipation_kernel_is_refused():
    with pytest.raises(ConfigError) as err:
        config.load(CONFIGS / "sod.yaml", ["mpm.dissipation_kernel=harmonic"])
    assert err.value.key == "mpm.dissipation_kernel"
    assert "must be one of mean, hbar" in str(err.value)
