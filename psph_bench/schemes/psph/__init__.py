"""P-SPH: Perea & Cordero's potential-based pressure force (paper eqs. 12-16).

The suite's reading (docs/schemes.md, "P-SPH") in the dimensionless variable
q = r/H, with a = 0.9 eps, b = 0.85 eps, B = 7 pi^2/(2 zeta):

* eq. 12, the paper's potential:  phi(q) = 2/(q-a)^2 - B/(q-b) + 3 pi^2 sigma
* eq. 13, its force shape:         f(q) = [4/(q-a)^3 - B/(q-b)^2] (1-q) = -phi'(q) (1-q)
  (f > 0 repels; f vanishes at q0, diverges at the hard core q = a)
* the force's true potential:      Phi(q) = int_q^1 f ds (so eq. 13 != -grad eq. 12;
  sigma shifts phi only and changes neither f nor Phi)

Pressure coupling (default): the force shape replaces the kernel gradient of
MPM's symmetric pressure term, with H_ij = (H_i + H_j)/2, e_ij = x_ij/r_ij,

    dv_i/dt = sum_j m_j (P_i/rho_i^2 + P_j/rho_j^2) A f(q_ij)/H_ij^(d+1) e_ij
    de_i/dt = -(P_i/rho_i^2) sum_j m_j A f(q_ij)/H_ij^(d+1) (v_ij . e_ij)

(A f plays the part of MPM's -W'/H^(d+1) >= 0, so the pairwise work cancels and
E_kin + E_int is conserved), plus MPM's artificial viscosity and conductivity
(``psph.dissipation``; viscosity ``mpm.alpha``, ``mpm.beta``; conductivity
its own ``psph.alpha_u``, 1 as Price 2008, because the report's dissipation
study finds MPM's 0.1 leaves P-SPH's blast wave inaccurate). The dimensionless A is fixed once per run on the
reference lattice (1D uniform, 2D hexagonal, 3D fcc) at the H that the
density-H solve gives there: sum_j r_j A f(q_j) = sum_j r_j |W'(q_j)|.

Literal coupling (``psph.coupling: literal``): eq. 13 at face value,
a_i = (1/m_i) sum_j K 5.25/(6 pi H_ij) f(q_ij) e_ij; no work on e; the
conserved total adds sum_pairs K 5.25/(6 pi) Phi(q_ij) (``extra_energy``).

Also here: the hard-core pre-pass of the start (``prepass``), the start and
breach checks (a pair at q_ij <= 0.9 eps: ``infeasible`` at t = 0, ``unstable``
later, with q and t), the stiffness time-step criterion
dt <= C_s / sqrt(max_i sum_j |da_ij/dr_ij|), and the incompressibility control
of eqs. 14-16 after the drift (``incompressibility_control``; on when psph.eta
< 0.02 and the case has a rest density). Eq. 16's cap of the pair force at its
value at xi is moot here: the force is evaluated after the correction. Pairs
beyond the paper's 5 % force-excess rule are counted and corrected anyway.

Departures and choices, each documented where it is made: the pre-pass and the
start check solve density and H by bisection (``density_at``); the pre-pass's
Jacobi pushes are under-relaxed (``PREPASS_RELAX``); the control's xi uses the
mean particle mass.

Length conventions: ``eps_unit: support`` takes eps in units of H as written;
``eps_unit: spacing`` takes it in units of the local mean particle spacing
(m_i/rho_i)^(1/d). The density solve makes H_i = eta_H (m_i/rho_i)^(1/d)
exactly, so the spacing reading is eps_q = eps / eta_H in units of H, the same
for every particle and every step of a run.

Layout: this module is the Scheme interface (``setup``, ``forces``,
``after_drift``, ...) and the settling case's shared start; ``potential.py``
holds eqs. 12-13 and the calibration of A, ``loops.py`` the compiled pair
loops, ``control.py`` the pre-pass and the incompressibility control.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from psph_bench.density import eta_for_neighbours
from psph_bench.errors import Infeasible, Unstable
from psph_bench.kernels import KERNEL_IDS, V_D

# The scheme's names in one namespace (``schemes.psph.force_shape``, ...), as
# Figure 1, the report and the tests read them, wherever they are defined.
from psph_bench.schemes.psph.control import (  # noqa: F401
    Scene,
    density_at,
    incompressibility_control,
    min_pair,
    pair_q,
    prepass,
    safe_fraction,
    scene_from_sim,
)
from psph_bench.schemes.psph.loops import literal_potential, pair_forces  # noqa: F401
from psph_bench.schemes.psph.potential import (  # noqa: F401
    LITERAL_PREFACTOR,
    Phi,
    calibrate,
    core_constants,
    eps_in_support_units,
    feasible_range,
    force_shape,
    force_shape_derivative,
    phi,
    q0,
)

NAME = "psph"
LABEL = "P-SPH"
PAPER = ("Perea & Cordero P-SPH: potential eq. 12, force eq. 13 (pressure coupling), "
         "incompressibility control eqs. 14-16; MPM's AV + AC kept")
KAPPA = 1.0

#: The ``psph.`` keys this scheme owns: the values they accept (config.py checks them).
CHOICES = {"coupling": ("pressure", "literal"), "eps_unit": ("support", "spacing"),
           "xi_mode": ("spacing", "radius"), "control_relax": ("averaged", "plain")}
#: Ranges (config.py's notation). eta is a compressibility (0 = the control
#: always on); the hard core 0.9 eps must stay inside the support.
RANGES = {"epsilon": "(0, 1.1]", "zeta": "> 0", "sigma": "any", "eta": ">= 0",
          "alpha_u": ">= 0", "prepass_margin": ">= 0", "prepass_max_iter": ">= 0",
          "literal_k": ">= 0"}


# ----------------------------------------------------------------------------
# The Scheme interface.


class Params(NamedTuple):
    coupling: str           # pressure | literal
    literal: bool
    dissipation: bool
    eps: float              # as configured
    eps_unit: str
    eps_q: float            # in units of H
    core_q: float           # 0.9 eps_q, the hard core
    b_q: float              # 0.85 eps_q
    B: float                # 7 pi^2 / (2 zeta)
    zeta: float
    sigma: float
    q0: float               # zero of f
    A: float                # pressure-coupling amplitude (lattice calibration)
    K: float                # literal stiffness (energy units)
    alpha: float
    beta: float
    alpha_u: float
    stiffness: float        # C_s
    control: bool           # incompressibility control on
    eta_c: float            # compressibility coefficient eta (psph.eta)
    control_relax: str      # plain (the spec's Jacobi sum) | averaged (PBD averaging)
    xi_mode: str
    xi: float               # closest approach (length), 0 when the control is off
    stats: dict             # plain numbers updated during the run (diagnostics)


def _start_check(q, rows, nbr, core, where):
    qm, im, jm = min_pair(q, rows, nbr)
    if qm <= core:
        raise Infeasible(f"P-SPH start: pair ({im}, {jm}) at q = {qm:.4f} <= 0.9 eps = "
                         f"{core:.4f} (inside the hard core{where})", t=0.0, q=qm, core=core,
                         i=im, j=jm, pairs=int(np.count_nonzero(q <= core)) // 2)
    return qm


def _xi(cfg: dict, m_mean: float, rho0: float, dim: int) -> float:
    """Closest approach of eq. 15: spacing [m/((1-eta) rho0)]^(1/d) or radius (/V_d)."""
    ps = cfg["psph"]
    vol = m_mean / ((1.0 - float(ps["eta"])) * rho0)
    return (vol if ps["xi_mode"] == "spacing" else vol / V_D[dim]) ** (1.0 / dim)


def _control_on(cfg: dict, rho0) -> bool:
    return float(cfg["psph"]["eta"]) < 0.02 and rho0 is not None


def setup(cfg: dict, sim) -> Params:
    """Calibrate A, pre-pass the start (moving sim.x), check it; raises Infeasible."""
    if cfg["time"]["integrator"] != "kdk":
        # The control corrects x and the half-step velocity v^(n+1/2) after
        # the leapfrog's drift; PySPH's predictor-corrector has no such state.
        raise Infeasible(f"time.integrator = {cfg['time']['integrator']}: P-SPH's "
                         "incompressibility control acts on the leapfrog's half-step velocity, "
                         "so P-SPH runs with time.integrator = kdk only")
    ps = cfg["psph"]
    mp = cfg["mpm"]
    dim = sim.dim
    eps = float(ps["epsilon"])
    zeta = float(ps["zeta"])
    eps_q = eps_in_support_units(eps, ps["eps_unit"], sim.n_ngb, dim)
    a, b, B = core_constants(eps_q, zeta)
    cal = calibrate(dim, sim.n_ngb, eps_q, zeta, sim.kid)
    stats = {"calibration_" + k: (float(v) if isinstance(v, float) else int(v))
             for k, v in cal._asdict().items()}
    # Incompressibility control (eqs. 14-16): only with a rest density.
    control = _control_on(cfg, sim.p.rho0)
    xi = _xi(cfg, float(np.mean(sim.m)), sim.p.rho0, dim) if control else 0.0
    if control:
        stats["xi_in_spacings"] = xi / float(np.mean(sim.p.spacing))
    # Hard-core pre-pass; the start check uses the H solved at the final positions.
    scene = scene_from_sim(sim)
    if ps["prepass"]:
        x, H, _, info = prepass(scene, sim.x, eps_q, float(ps["prepass_margin"]),
                                int(ps["prepass_max_iter"]))
        sim.x[:] = x
        stats.update({"prepass_" + k: v for k, v in info.items()})
        where = " after the pre-pass"
    else:
        H = scene.H0
        where = "; psph.prepass is off"
    H, rho, src, nl = density_at(scene, sim.x, H)
    q, rows, nbr = pair_q(nl, np.concatenate([H, H[src]]), sim.n)
    inside = q < 1.0
    stats["start_q_min"] = _start_check(q[inside], rows[inside], nbr[inside], a, where)
    sim.H = H.copy()  # the solver's first Newton guess: at the root already
    # Literal stiffness K: reference pressure times particle volume.
    K = float(ps["literal_k"])
    gm1 = float(cfg["gamma"]) - 1.0
    if K <= 0.0:
        if sim.p.rho0 is not None:  # P_ref = (gamma-1) rho0 <e>, volume m/rho0
            K = gm1 * float(np.mean(sim.e)) * float(np.mean(sim.m))
        else:  # mean initial P times mean m/rho (solved density)
            K = float(np.mean(gm1 * rho * sim.e)) * float(np.mean(sim.m / rho))
    stats.update(hardcore_q_min_seen=float(stats["start_q_min"]), control_steps=0,
                 control_steps_with_pairs=0, control_pairs=0, control_pairs_max_step=0,
                 control_beyond_5pc=0, control_left=0, control_left_max_step=0,
                 control_degenerate=0, control_ke_removed=0.0, last_step_pairs=0,
                 last_step_beyond_5pc=0, last_step_left=0, last_step_ke_removed=0.0)
    return Params(
        coupling=str(ps["coupling"]), literal=ps["coupling"] == "literal",
        dissipation=bool(ps["dissipation"]), eps=eps, eps_unit=str(ps["eps_unit"]),
        eps_q=eps_q, core_q=a, b_q=b, B=B, zeta=zeta, sigma=float(ps["sigma"]),
        q0=q0(eps_q, zeta), A=cal.A, K=K, alpha=float(mp["alpha"]), beta=float(mp["beta"]),
        alpha_u=float(ps["alpha_u"]), stiffness=float(cfg["time"]["stiffness"]),
        control=control, eta_c=float(ps["eta"]), control_relax=str(ps["control_relax"]), xi_mode=str(ps["xi_mode"]), xi=float(xi),
        stats=stats)


def force_kappa(params: Params) -> float:
    return KAPPA


def forces(sim, nl, params: Params, a, dedt, vsig) -> float:
    """P-SPH force; raises on a pair inside the hard core; returns the stiffness dt."""
    n = sim.n
    stiff = np.empty(n)
    qmin = np.empty(n)
    jmin = np.empty(n, np.int64)
    amp = params.K if params.literal else params.A
    pair_forces(sim.xe, sim.ve, sim.me, sim.ee, sim.He, sim.rhoe, sim.omegae, sim.Pe, sim.ce,
            nl.start, nl.nbr, nl.dx, nl.r, n, sim.dim, sim.kid, params.literal, amp,
            params.core_q, params.b_q, params.B, params.alpha, params.beta, params.alpha_u,
            params.dissipation, sim.energy, a, dedt, stiff, qmin, jmin, vsig)
    i = int(np.argmin(qmin)) if n else 0
    qm = float(qmin[i]) if n else np.inf
    st = params.stats
    st["hardcore_q_min_seen"] = min(st["hardcore_q_min_seen"], qm)
    if qm <= params.core_q:
        nums = dict(q=qm, core=params.core_q, i=i, j=int(jmin[i]))
        if sim.t == 0.0 and sim.step_count == 0:
            raise Infeasible(f"P-SPH start: pair ({i}, {int(jmin[i])}) at q = {qm:.4f} <= "
                             f"0.9 eps = {params.core_q:.4f}", t=0.0, **nums)
        raise Unstable(f"hard-core breach: pair ({i}, {int(jmin[i])}) at q = {qm:.4f} <= "
                       f"0.9 eps = {params.core_q:.4f} at t = {sim.t:.6g}", t=sim.t, **nums)
    smax = float(stiff.max()) if n else 0.0
    return params.stiffness / math.sqrt(smax) if smax > 0.0 else np.inf


def after_drift(sim, params: Params, dt: float) -> None:
    """The incompressibility control (eqs. 14-16) on sim.x, sim.v (periodic box, no walls).

    sim.v is v^(n+1/2) here; the 5 % rule uses the H of the last force pass.
    """
    if not params.control:
        return None
    if sim.p.walls:
        raise NotImplementedError("P-SPH incompressibility control with mirror walls")
    out = incompressibility_control(sim.x, sim.v, sim.m, sim.H, params.xi, sim.box_lo,
                                    sim.box_hi, sim.periodic, params.eps_q, params.zeta,
                                    averaged=params.control_relax == "averaged")
    st = params.stats
    st["control_steps"] += 1
    st["control_steps_with_pairs"] += int(out["pairs"] > 0)
    st["control_pairs"] += out["pairs"]
    st["control_pairs_max_step"] = max(st["control_pairs_max_step"], out["pairs"])
    st["control_beyond_5pc"] += out["beyond"]
    st["control_left"] += out["left"]
    st["control_left_max_step"] = max(st["control_left_max_step"], out["left"])
    st["control_degenerate"] += out["degenerate"]
    st["control_ke_removed"] += out["ke_removed"]
    st["last_step_pairs"] = out["pairs"]
    st["last_step_beyond_5pc"] = out["beyond"]
    st["last_step_left"] = out["left"]
    st["last_step_ke_removed"] = out["ke_removed"]
    st["control_lambda_min"] = min(st.get("control_lambda_min", 1.0),
                                   out.get("lambda_min", 1.0))
    st["control_skipped"] = st.get("control_skipped", 0) + out.get("skipped", 0)
    return None


def extra_energy(sim, params: Params) -> float:
    """Literal coupling: sum_pairs K 5.25/(6 pi) Phi(q_ij) (H_ij as in the last force pass)."""
    if not params.literal:
        return 0.0
    out = np.empty(sim.n)
    literal_potential(sim.nl.start, sim.nl.nbr, sim.nl.r, sim.He, sim.n,
                       params.K * LITERAL_PREFACTOR, params.core_q, params.b_q, params.B, out)
    return float(out.sum())


def diagnostics(sim, params: Params) -> dict:
    """Calibration, pre-pass, hard-core and control numbers (plain Python numbers)."""
    d = {k: v for k, v in params._asdict().items() if k != "stats"}
    d.update(params.stats)
    d["control_pairs_per_step"] = (params.stats["control_pairs"]
                                   / max(params.stats["control_steps"], 1))
    return {k: (v.item() if isinstance(v, np.generic) else v) for k, v in d.items()}


def snapshot_fields(sim, params: Params) -> dict:
    rows = np.repeat(np.arange(sim.n), np.diff(sim.nl.start[: sim.n + 1]))
    q = sim.nl.r / (0.5 * (sim.He[rows] + sim.He[sim.nl.nbr]))
    qmin = np.full(sim.n, np.inf)
    np.minimum.at(qmin, rows, q)
    return {"PSPHPairQMin": (qmin, "smallest q_ij = r_ij/((H_i+H_j)/2) over the neighbours "
                                   f"(hard core at 0.9 eps = {params.core_q:.4g})")}


# ----------------------------------------------------------------------------
# The shared start of the settling case.


def shared_start_positions(cfg: dict, x: np.ndarray) -> np.ndarray:
    """P-SPH's pre-passed start from the raw settling positions (every scheme's, when
    ``shared_start`` is true): periodic box [0, box], equal masses rho0 V/N.

    Raises Infeasible when the pre-pass does not converge (no shared start exists).
    """
    ps = cfg["psph"]
    if not ps["prepass"]:
        return x
    x = np.ascontiguousarray(x, dtype=np.float64)
    n, dim = x.shape
    box = np.asarray(cfg["box"], dtype=float)
    vol = float(np.prod(box))
    n_ngb = float(cfg["neighbours"]["psph"])
    eta = eta_for_neighbours(n_ngb, dim)
    spacing = np.full(n, (vol / n) ** (1.0 / dim))
    H0 = eta * spacing
    hb = float(cfg["density"]["h_bound"])
    scene = Scene(np.full(n, cfg["rho0"] * vol / n), H0, H0 / hb, H0 * hb, spacing, dim,
                   np.zeros(dim), box, (True,) * dim, False, eta, KERNEL_IDS[cfg["kernel"]],
                   float(cfg["density"]["tol"]), int(cfg["density"]["max_iter"]))
    eps_q = eps_in_support_units(float(ps["epsilon"]), ps["eps_unit"], n_ngb, dim)
    x_new, _, _, _ = prepass(scene, x, eps_q, float(ps["prepass_margin"]),
                             int(ps["prepass_max_iter"]))
    return x_new
