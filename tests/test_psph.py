"""P-SPH (docs/schemes.md, "P-SPH"): shape functions, calibration, conservation, checks, control."""

import math

import numpy as np
import pytest

import psph_bench.cases.settling as settling_case
import psph_bench.cases.shock_tube as riemann_case
from psph_bench import config, neighbours
from psph_bench.errors import Infeasible, Unstable
from psph_bench.schemes import SCHEMES, psph
from psph_bench.solver import Particles, Simulation

EPS, ZETA = 0.45, 1.0


# --- shape functions -------------------------------------------------------------


def test_force_is_minus_phi_prime_times_one_minus_q():
    q = np.linspace(0.42, 0.99, 40)
    h = 1e-6
    dphi = (psph.phi(q + h, EPS, ZETA, 1.0) - psph.phi(q - h, EPS, ZETA, 1.0)) / (2 * h)
    np.testing.assert_allclose(psph.force_shape(q, EPS, ZETA), -dphi * (1 - q), rtol=1e-6)


def test_true_potential_is_the_integral_of_the_force():
    from scipy.integrate import quad

    q = np.linspace(0.42, 0.99, 25)
    h = 1e-6
    dPhi = (psph.Phi(q + h, EPS, ZETA) - psph.Phi(q - h, EPS, ZETA)) / (2 * h)
    np.testing.assert_allclose(dPhi, -psph.force_shape(q, EPS, ZETA), rtol=1e-6, atol=1e-6)
    for s in (0.45, 0.6, 0.9):
        ref = quad(lambda t: float(psph.force_shape(t, EPS, ZETA)), s, 1.0, epsabs=1e-12)[0]
        assert float(psph.Phi(s, EPS, ZETA)) == pytest.approx(ref, rel=1e-9, abs=1e-9)
    assert float(psph.Phi(1.0, EPS, ZETA)) == 0.0
    # sigma shifts phi only
    d = psph.phi(q, EPS, ZETA, 2.0) - psph.phi(q, EPS, ZETA, 1.0)
    np.testing.assert_allclose(d, 3 * math.pi**2, rtol=1e-12)


def test_zero_of_the_force_and_its_signs():
    q0 = psph.q0(EPS, ZETA)
    assert q0 == pytest.approx(0.557, abs=1e-3)
    assert abs(float(psph.force_shape(q0, EPS, ZETA))) < 1e-8
    assert psph.force_shape(q0 - 0.05, EPS, ZETA) > 0  # repulsive below q0
    assert psph.force_shape(q0 + 0.05, EPS, ZETA) < 0  # attractive above
    assert np.isnan(psph.force_shape(0.9 * EPS, EPS, ZETA))  # the hard core
    q = np.linspace(0.42, 0.99, 30)
    h = 1e-6
    df = (psph.force_shape(q + h, EPS, ZETA) - psph.force_shape(q - h, EPS, ZETA)) / (2 * h)
    np.testing.assert_allclose(psph.force_shape_derivative(q, EPS, ZETA), df, rtol=1e-5,
                               atol=1e-5)


# --- calibration and feasibility -----------------------------------------------------


def test_calibration_uses_the_solved_lattice_h():
    cal = psph.calibrate(1, 4.0, EPS, ZETA)
    assert cal.n_inside == 2  # 1D P-SPH at 4 neighbours: the two nearest only
    assert cal.H_lattice < cal.H_nominal  # the C4 lattice density bias (+0.8 %)
    assert cal.density_bias == pytest.approx(0.008, abs=5e-4)
    assert cal.A * cal.sum_f == pytest.approx(cal.sum_w, rel=1e-12)
    cal2 = psph.calibrate(2, 15.0, EPS, ZETA)
    assert cal2.n_inside == 18 and cal2.A > 0


@pytest.mark.parametrize("dim, n_ngb, kind", [(2, 40.0, "core"), (2, 10.0, "sum"),
                                              (1, 5.2, "core"), (1, 3.4, "sum")])
def test_infeasible_lattices_are_classified_with_numbers(dim, n_ngb, kind):
    with pytest.raises(Infeasible) as exc:
        psph.calibrate(dim, n_ngb, EPS, ZETA)
    nums = exc.value.numbers
    if kind == "core":
        assert "hard core" in exc.value.reason
        assert nums["q"] <= nums["core"] == pytest.approx(0.9 * EPS)
    else:
        assert "no positive pressure response" in exc.value.reason
        assert nums["sum_f"] <= 0


def test_feasible_neighbour_ranges():
    (lo, hi), = psph.feasible_range(1, EPS, ZETA, "support", n_lo=3.0, n_hi=6.0,
                                    resolution=1e-2)
    assert lo == pytest.approx(3.64, abs=0.02) and hi == pytest.approx(4.96, abs=0.02)


def test_simulation_setup_refuses_an_infeasible_count():
    cfg = config.load("configs/settling.yaml", ["schemes=[psph]", "neighbours.psph=40"])
    with pytest.raises(Infeasible) as exc:
        Simulation(cfg, SCHEMES["psph"], settling_case.setup(cfg, "psph"))
    assert exc.value.numbers["q"] <= exc.value.numbers["core"]


# --- helpers: periodic lattices ---------------------------------------------------------


def _lattice_particles(dim, n_side, jitter, rng, e_field=None, v_scale=0.0, rho0=None):
    if dim == 1:
        x = (np.arange(n_side) + 0.5)[:, None].astype(float)
        box = np.array([float(n_side)])
    else:
        ny = n_side if n_side % 2 == 0 else n_side + 1
        i, j = np.meshgrid(np.arange(n_side), np.arange(ny), indexing="ij")
        x = np.stack([i + 0.5 * (j % 2) + 0.25, (j + 0.5) * math.sqrt(3) / 2], -1).reshape(-1, 2)
        box = np.array([float(n_side), ny * math.sqrt(3) / 2])
    n = x.shape[0]
    x = x + jitter * (rng.random(x.shape) - 0.5)
    vol = float(np.prod(box))
    e = np.ones(n) if e_field is None else e_field(x)
    v = v_scale * (rng.random((n, dim)) - 0.5)
    return Particles(x=x, v=v, m=np.full(n, vol / n), e=e, spacing=np.full(n, (vol / n) ** (1 / dim)),
                     dim=dim, box_lo=np.zeros(dim), box_hi=box, periodic=(True,) * dim,
                     walls=False, energy=True, rho0=rho0)


def _cfg(dim, n_ngb, *extra):
    path = "configs/sod.yaml" if dim == 1 else "configs/settling.yaml"
    return config.load(path, ["schemes=[psph]", f"neighbours.psph={n_ngb}", *extra])


# --- the pressure gradient ------------------------------------------------------------------


def _kernel_gradient_acceleration(sim):
    """x-acceleration of the kernel-gradient pressure term with H_ij (no grad-h), for comparison."""
    from psph_bench.kernels import dWdr

    nl, n = sim.nl, sim.n
    rows = np.repeat(np.arange(n), np.diff(nl.start))
    j = nl.nbr
    F = dWdr(nl.r, 0.5 * (sim.He[rows] + sim.He[j]), sim.dim)
    s = -sim.me[j] * (sim.Pe[rows] / sim.rhoe[rows] ** 2 + sim.Pe[j] / sim.rhoe[j] ** 2) * F
    a = np.zeros(n)
    np.add.at(a, rows, s * nl.dx[:, 0] / nl.r)
    return a


@pytest.mark.parametrize("dim, n_side, n_ngb, tol_exact", [(1, 120, 4.0, 0.03),
                                                           (2, 24, 15.0, 0.075)])
def test_pressure_gradient_on_the_lattice(dim, n_side, n_ngb, tol_exact):
    """The calibrated force reproduces the kernel gradient's a = -grad P / rho on the lattice.

    P along x as a long sine wave. P-SPH matches the kernel-gradient term to 0.1 %;
    both miss -grad P / rho by the C4 kernel's own discretisation error on the
    lattice (2.7 % in 1D at 4 neighbours, 7 % on the 2D hexagonal lattice at 15).
    """
    rng = np.random.default_rng(0)
    L = float(n_side)
    k = 2 * math.pi / L
    p = _lattice_particles(dim, n_side, 0.0, rng, e_field=lambda x: 1 + 0.1 * np.sin(k * x[:, 0]))
    sim = Simulation(_cfg(dim, n_ngb), SCHEMES["psph"], p)
    a_exact = -(sim.gamma - 1) * 0.1 * k * np.cos(k * sim.x[:, 0])  # P = (g-1) rho e, rho uniform
    scale = np.max(np.abs(a_exact))
    assert np.max(np.abs(sim.a[:, 0] - a_exact)) < tol_exact * scale
    assert np.max(np.abs(sim.a[:, 0] - _kernel_gradient_acceleration(sim))) < 1e-3 * scale
    if dim == 2:
        assert np.max(np.abs(sim.a[:, 1])) < 1e-3 * scale


# --- conservation ---------------------------------------------------------------------------


@pytest.mark.parametrize("dim, n_side, n_ngb, coupling", [(1, 80, 4.0, "pressure"),
                                                          (2, 16, 15.0, "pressure"),
                                                          (1, 80, 4.0, "literal")])
def test_momentum_and_energy_rate_on_a_perturbed_lattice(dim, n_side, n_ngb, coupling):
    """Sum m a = 0 to round-off; d(E_kin + E_int)/dt = sum m (v.a + de/dt) = 0 (pressure)."""
    rng = np.random.default_rng(1)
    p = _lattice_particles(dim, n_side, 0.1, rng, e_field=lambda x: 1 + 0.3 * rng.random(len(x)),
                           v_scale=0.5)
    sim = Simulation(_cfg(dim, n_ngb, f"psph.coupling={coupling}"), SCHEMES["psph"], p)
    ma = sim.m[:, None] * sim.a
    scale = np.sum(np.abs(ma))
    assert np.all(np.abs(ma.sum(axis=0)) < 1e-13 * scale)
    if coupling == "pressure":
        rate = np.sum(sim.m * (np.sum(sim.v * sim.a, axis=1) + sim.dedt))
        assert abs(rate) < 1e-12 * np.sum(sim.m * np.abs(sim.dedt))
    p0 = sim.momentum()
    sim.run(0.02, [0, 0.02], lambda s: None)
    assert np.all(np.abs(sim.momentum() - p0) < 1e-12 * np.sum(sim.m[:, None] * np.abs(sim.v)))


def test_literal_force_is_minus_the_gradient_of_its_potential():
    """Literal coupling: m_i a_i = -dE_pot/dx_i at fixed H (extra_energy is its potential)."""
    rng = np.random.default_rng(5)
    p = _lattice_particles(1, 30, 0.1, rng)
    sim = Simulation(_cfg(1, 4.0, "psph.coupling=literal", "psph.dissipation=false"),
                     SCHEMES["psph"], p)
    prm, H = sim.params, sim.H.copy()

    def e_pot(x):
        nl = neighbours.build(x, H, 1.0, sim.box_lo, sim.box_hi, sim.periodic)
        out = np.empty(len(x))
        psph.literal_potential(nl.start, nl.nbr, nl.r, H, len(x), prm.K * psph.LITERAL_PREFACTOR,
                                prm.core_q, prm.b_q, prm.B, out)
        return out.sum()

    assert e_pot(sim.x) == pytest.approx(sim.energies()["E_pot"], rel=1e-12)
    h = 1e-6
    grad = np.empty(sim.n)
    for i in range(sim.n):
        xp, xm = sim.x.copy(), sim.x.copy()
        xp[i, 0] += h
        xm[i, 0] -= h
        grad[i] = (e_pot(xp) - e_pot(xm)) / (2 * h)
    np.testing.assert_allclose(sim.m * sim.a[:, 0], -grad, atol=1e-6 * np.abs(grad).max())


def test_energy_conserved_on_sod():
    cfg = config.load("configs/sod.yaml", ["schemes=[psph]", "t_end=0.03"])
    sim = Simulation(cfg, SCHEMES["psph"], riemann_case.setup(cfg, "psph"))
    sim.run(cfg["t_end"], [0, cfg["t_end"]], lambda s: None)
    assert sim.t == cfg["t_end"]
    assert abs(sim.energies()["E_tot"] - sim.E0) < 2.5e-4 * abs(sim.E0)  # measured 5.4e-5
    assert sim.dt_binding["scheme"] > 0  # the stiffness criterion binds on Sod
    d = SCHEMES["psph"].diagnostics(sim, sim.params)
    assert d["hardcore_q_min_seen"] > d["core_q"]
    assert not d["control"]  # a gas without rho0: no incompressibility control


# --- hard-core checks -----------------------------------------------------------------------


def test_start_inside_the_core_is_infeasible_without_prepass_and_fixed_with_it():
    rng = np.random.default_rng(2)
    p = _lattice_particles(1, 60, 0.0, rng)
    p.x[10, 0] = p.x[11, 0] - 0.15  # q ~ 0.08
    with pytest.raises(Infeasible) as exc:
        Simulation(_cfg(1, 4.0, "psph.prepass=false"), SCHEMES["psph"], p)
    assert "start" in exc.value.reason and exc.value.numbers["q"] < 0.405
    sim = Simulation(_cfg(1, 4.0), SCHEMES["psph"], p)
    st = sim.params.stats
    assert st["prepass_pairs_inside_core_raw"] == 1 and st["prepass_iterations"] >= 1
    assert st["start_q_min"] >= 0.9 * EPS + 0.01
    assert 0 < st["prepass_displacement_max"] < 1


def test_breach_during_a_run_is_unstable_with_q_and_t():
    rng = np.random.default_rng(3)
    sim = Simulation(_cfg(1, 4.0), SCHEMES["psph"], _lattice_particles(1, 60, 0.0, rng))
    sim.t = 0.125
    sim.x[21, 0] = sim.x[20, 0] + 0.3
    with pytest.raises(Unstable) as exc:
        sim.evaluate_forces()
    assert "hard-core breach" in exc.value.reason
    assert exc.value.t == 0.125 and exc.value.numbers["q"] <= 0.9 * EPS


# --- incompressibility control ------------------------------------------------------------


def _min_image(d, box):
    return d - box * np.round(d / box)


def test_incompressibility_control_conserves_momentum_and_separates_pairs():
    """One application on a random set whose close pairs are isolated (no third
    particle within 2.5 xi, so no push, at most 0.8 xi here, can make a new pair).
    In a crowded set the summed (Jacobi) pushes leave pairs, which ``left`` counts."""
    rng = np.random.default_rng(4)
    box = np.array([1.0, 0.8])
    x = rng.random((400, 2)) * box
    xi = 0.2 * math.sqrt(box.prod() / 400)
    while True:  # drop particles with a second neighbour within 2.5 xi
        nl = neighbours.build(x, np.full(len(x), 2.5 * xi), 1.0, np.zeros(2), box,
                              (True, True))
        many = np.diff(nl.start) > 1
        if not many.any():
            break
        x = x[~many]
    n = len(x)
    nl = neighbours.build(x, np.full(n, xi), 1.0, np.zeros(2), box, (True, True))
    v = rng.normal(size=(n, 2))
    m = 0.5 + 1.5 * rng.random(n)  # shares m_j/(m_i+m_j) <= 0.8
    H = np.full(n, 3 * xi)
    close_before = int(np.count_nonzero(nl.r < xi)) // 2
    x1, v1 = x.copy(), v.copy()
    out = psph.incompressibility_control(x1, v1, m, H, xi, np.zeros(2), box, (True, True),
                                         EPS, ZETA)
    assert out["pairs"] == close_before >= 5
    assert out["left"] == 0
    nl = neighbours.build(x1, np.full(n, xi), 1.0, np.zeros(2), box, (True, True))
    assert nl.r.size == 0 or nl.r.min() >= xi * (1 - 1e-9)
    p0, p1 = (m[:, None] * v).sum(0), (m[:, None] * v1).sum(0)
    assert np.all(np.abs(p1 - p0) < 1e-13 * np.sum(m[:, None] * np.abs(v)))
    com_shift = (m[:, None] * _min_image(x1 - x, box)).sum(0)
    assert np.all(np.abs(com_shift) < 1e-15 * n)
    assert out["ke_removed"] >= 0
    # Jacobi: the result does not depend on the particle order
    perm = rng.permutation(n)
    x2, v2 = x[perm].copy(), v[perm].copy()
    psph.incompressibility_control(x2, v2, m[perm], H[perm], xi, np.zeros(2), box,
                                   (True, True), EPS, ZETA)
    np.testing.assert_allclose(x2, x1[perm], atol=1e-14)
    np.testing.assert_allclose(v2, v1[perm], atol=1e-13)


def test_safe_fraction_matches_the_full_support_check():
    """The guard's short list (radius core max H) finds the same lambda as a
    check of every pair within the support, over steps that breach the core at
    some fractions and not at others."""
    rng = np.random.default_rng(7)
    box = np.array([1.0, 0.6])
    n = 300
    x = rng.random((n, 2)) * box
    H = np.sqrt(box.prod() / n) * (2.0 + rng.random(n))
    core = 0.9 * EPS
    while True:  # a start outside the core: drop one particle of each close pair
        nl = neighbours.build(x, H, 1.0, np.zeros(2), box, (True, True))
        rows = np.repeat(np.arange(len(x)), np.diff(nl.start))
        close = nl.r / (0.5 * (H[rows] + H[nl.nbr])) <= 1.1 * core
        if not close.any():
            break
        keep = np.ones(len(x), bool)
        keep[np.maximum(rows, nl.nbr)[close]] = False
        x, H = x[keep], H[keep]
    n = len(x)

    def reference(dxo):
        lam = 1.0
        for _ in range(7):
            xt = np.mod(x + lam * dxo, box)
            nl = neighbours.build(xt, H, 1.0, np.zeros(2), box, (True, True))
            rows = np.repeat(np.arange(n), np.diff(nl.start))
            q = nl.r / (0.5 * (H[rows] + H[nl.nbr]))
            if q.size == 0 or q.min() > core:
                return lam
            lam *= 0.5
        return 0.0

    seen = set()
    for scale in (0.0, 0.05, 0.2, 0.5, 1.0, 2.0):
        dxo = scale * np.sqrt(box.prod() / n) * rng.standard_normal((n, 2))
        lam = psph.safe_fraction(x, dxo, H, core, np.zeros(2), box, (True, True))
        assert lam == reference(dxo)
        seen.add(lam)
    assert len(seen) >= 2  # both outcomes exercised


def test_settling_runs_at_a_feasible_count():
    # The default control (xi_mode: spacing) breaches the hard core in the first step
    # of a pre-passed random start (see the report); this checks the run machinery.
    cfg = config.load("configs/settling.yaml", ["schemes=[psph]", "neighbours.psph=15",
                                                "t_end=0.004", "psph.eta=0.05"])
    sim = Simulation(cfg, SCHEMES["psph"], settling_case.setup(cfg, "psph"))
    sim.run(cfg["t_end"], [0, cfg["t_end"]], lambda s: None)
    assert sim.t == cfg["t_end"]
    d = SCHEMES["psph"].diagnostics(sim, sim.params)
    assert d["prepass_pairs_inside_core_raw"] > 100 and d["prepass_q_min"] >= 0.415
    assert d["hardcore_q_min_seen"] > 0.405
    assert all(isinstance(v, (int, float, str, bool)) for v in d.values())


def test_shared_start_is_the_prepassed_start():
    ov = ["schemes=[psph]", "neighbours.psph=15", "particles.n=300", "psph.eta=0.05"]
    raw = settling_case.setup(config.load("configs/settling.yaml", ov), "psph")
    cfg = config.load("configs/settling.yaml", ov + ["shared_start=true"])
    shared = settling_case.setup(cfg, "mpm")  # every scheme gets P-SPH's pre-passed start
    assert np.max(np.abs(shared.x - raw.x)) > 0
    sim = Simulation(cfg, SCHEMES["psph"], settling_case.setup(cfg, "psph"))
    assert sim.params.stats["prepass_iterations"] == 0  # already pre-passed
    np.testing.assert_array_equal(sim.x, shared.x)
    assert sim.params.stats["start_q_min"] >= 0.9 * EPS + 0.01
