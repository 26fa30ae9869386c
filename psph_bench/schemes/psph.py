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
start check solve density and H by bisection (``_density``); the pre-pass's
Jacobi pushes are under-relaxed (``PREPASS_RELAX``); the control's xi uses the
mean particle mass.

Length conventions: ``eps_unit: support`` takes eps in units of H as written;
``eps_unit: spacing`` takes it in units of the local mean particle spacing
(m_i/rho_i)^(1/d). The density solve makes H_i = eta_H (m_i/rho_i)^(1/d)
exactly, so the spacing reading is eps_q = eps / eta_H in units of H, the same
for every particle and every step of a run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from psph_bench import neighbours
from psph_bench.boundaries import mirror_extend
from psph_bench.density import eta_for_neighbours, solve_density
from psph_bench.dissipation import conduction, signal_term, viscosity
from psph_bench.errors import Infeasible, Unstable
from psph_bench.kernels import KERNEL_IDS, LATTICE_DENSITY, V_D, dw_q, lattice, w_q
from psph_bench.solver import SEARCH_SLACK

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

#: Prefactor of the paper's eq. 13, 5.25/(6 pi) (literal coupling).
LITERAL_PREFACTOR = 5.25 / (6.0 * math.pi)
#: A pair closer than xi (1 - XI_TOL) is corrected (rounding leaves r = xi (1 - 1e-16)).
XI_TOL = 1e-9
#: Under-relaxation of the pre-pass's Jacobi pushes: full steps oscillate in a
#: crowded random start (18 neighbours in 2D: no convergence in 500 iterations;
#: with 1/2: 335).
PREPASS_RELAX = 0.5
#: Relative force excess of eq. 16 beyond which the paper refuses a correction.
FORCE_EXCESS = 0.05


# ----------------------------------------------------------------------------
# The potential and its force (Python level: Figure 1, calibration, tests).


def _core(eps: float, zeta: float) -> tuple[float, float, float]:
    return 0.9 * eps, 0.85 * eps, 3.5 * math.pi**2 / zeta


def phi(q, eps: float, zeta: float, sigma: float) -> np.ndarray:
    """The paper's eq. 12 in q units, phi(q) = 2/(q-0.9eps)^2 - 7pi^2/(2 zeta (q-0.85eps)) + 3pi^2 sigma.

    Parameters
    ----------
    q : array, r/H; eps : hard-core parameter in units of H; zeta, sigma : depth, tail.

    Returns
    -------
    array of the shape of q, NaN at and inside the hard core q <= 0.9 eps.
    """
    a, b, B = _core(eps, zeta)
    q = np.asarray(q, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = 2.0 / (q - a) ** 2 - B / (q - b) + 3.0 * math.pi**2 * sigma
    return np.where(q > a, out, np.nan)


def force_shape(q, eps: float, zeta: float) -> np.ndarray:
    """Eq. 13's shape f(q) = [4/(q-0.9eps)^3 - 7pi^2/(2 zeta (q-0.85eps)^2)] (1-q) (> 0 repels).

    NaN inside the hard core (q <= 0.9 eps), 0 for q >= 1.
    """
    a, b, B = _core(eps, zeta)
    q = np.asarray(q, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = (4.0 / (q - a) ** 3 - B / (q - b) ** 2) * (1.0 - q)
    return np.where(q > a, np.where(q < 1.0, out, 0.0), np.nan)


def force_shape_derivative(q, eps: float, zeta: float) -> np.ndarray:
    """df/dq (the stiffness criterion's ingredient); NaN in the core, 0 for q >= 1."""
    a, b, B = _core(eps, zeta)
    q = np.asarray(q, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = 4.0 / (q - a) ** 3 - B / (q - b) ** 2
        dg = -12.0 / (q - a) ** 4 + 2.0 * B / (q - b) ** 3
        out = dg * (1.0 - q) - g
    return np.where(q > a, np.where(q < 1.0, out, 0.0), np.nan)


def Phi(q, eps: float, zeta: float) -> np.ndarray:
    """The force's true potential Phi(q) = int_q^1 f(s) ds (closed form; Phi' = -f, Phi(1) = 0).

    By parts, Phi = (1-q) phi_0(q) - int_q^1 phi_0 with phi_0 = phi at sigma = 0:
    Phi = (1-q) phi_0(q) - 2/(q-a) + 2/(1-a) + B ln((1-b)/(q-b)).
    NaN inside the hard core, 0 for q >= 1.
    """
    a, b, B = _core(eps, zeta)
    q = np.asarray(q, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        phi0 = 2.0 / (q - a) ** 2 - B / (q - b)
        out = ((1.0 - q) * phi0 - 2.0 / (q - a) + 2.0 / (1.0 - a)
               + B * np.log((1.0 - b) / (q - b)))
    return np.where(q > a, np.where(q < 1.0, out, 0.0), np.nan)


def q0(eps: float, zeta: float) -> float:
    """The zero of f in (0.9 eps, 1): repulsive below, attractive above (NaN if f > 0 throughout)."""
    from scipy.optimize import brentq

    a, b, B = _core(eps, zeta)
    if a >= 1.0:
        return float("nan")

    def g(s):
        return 4.0 / (s - a) ** 3 - B / (s - b) ** 2

    s = a + (1.0 - a) * np.linspace(1e-6, 1.0, 4001)
    gs = g(s)
    change = np.flatnonzero(np.sign(gs[1:]) != np.sign(gs[:-1]))
    if change.size == 0:
        return float("nan")
    k = int(change[0])
    return float(brentq(g, s[k], s[k + 1], xtol=1e-14, rtol=1e-14))


def eps_in_support_units(eps: float, eps_unit: str, n_ngb: float, dim: int) -> float:
    """eps in units of H: as given (support) or eps / eta_H (spacing; see the module docstring)."""
    if eps_unit == "support":
        return float(eps)
    if eps_unit == "spacing":
        return float(eps) / eta_for_neighbours(n_ngb, dim)
    raise ValueError(f"unknown psph.eps_unit {eps_unit!r} (support | spacing)")


# ----------------------------------------------------------------------------
# Calibration of A on the reference lattice.


class Calibration(NamedTuple):
    """A and the lattice it was fixed on (unit nearest-neighbour spacing)."""

    A: float
    H_lattice: float        # solved support radius on the lattice, in nn spacings
    H_nominal: float        # eta_H (1/n)^(1/d): the nominal one
    density_bias: float     # rho_sum / rho_true - 1 at H_lattice
    n_inside: int           # lattice neighbours with q < 1
    q_min: float            # nearest lattice neighbour's q
    sum_f: float            # sum_j r_j f(q_j)
    sum_w: float            # sum_j r_j |W'(q_j)|




def _lattice_sum_w(r, H, dim, kid):
    q = r / H
    return float(sum(w_q(float(s), dim, kid) for s in q))


def lattice_h(dim: int, n_ngb: float, kid: int = 0) -> tuple[float, float, float]:
    """Support radius the density-H solve gives on the reference lattice.

    Solves sum_j W(r_j, H) = (eta_H/H)^d (self term included, m = 1) for H
    in nearest-neighbour spacings. Returns (H, H_nominal, density bias).
    """
    from scipy.optimize import brentq

    eta = eta_for_neighbours(n_ngb, dim)
    n_lat = LATTICE_DENSITY[dim]
    H_nom = eta * (1.0 / n_lat) ** (1.0 / dim)
    pts, _ = lattice(dim, 2.0 * H_nom)
    r = np.sqrt(np.sum(pts * pts, axis=1))

    def g(H):
        return _lattice_sum_w(r, H, dim, kid) - eta**dim

    lo, hi = 0.25 * H_nom, 2.0 * H_nom
    if g(lo) >= 0.0 or g(hi) <= 0.0:
        raise Infeasible(f"the density-H solve has no solution on the {dim}D lattice at N_ngb = "
                         f"{n_ngb:g} (the self term alone exceeds m (eta_H/H)^d)", t=0.0,
                         n_ngb=float(n_ngb), dim=dim)
    H = float(brentq(g, lo, hi, xtol=1e-13, rtol=1e-13))
    bias = _lattice_sum_w(r, H, dim, kid) / H**dim / n_lat - 1.0
    return H, H_nom, float(bias)


def calibrate(dim: int, n_ngb: float, eps_q: float, zeta: float, kid: int = 0) -> Calibration:
    """A with sum_j r_j A f(q_j) = sum_j r_j |W'(q_j)| on the reference lattice.

    Raises
    ------
    Infeasible
        a lattice neighbour inside the hard core (q <= 0.9 eps), or
        sum_j r_j f(q_j) <= 0 (no positive pressure response); with the numbers.
    """
    H, H_nom, bias = lattice_h(dim, n_ngb, kid)
    pts, _ = lattice(dim, H)
    r = np.sqrt(np.sum(pts * pts, axis=1))
    r = np.sort(r[(r > 0.0) & (r < H)])
    q = r / H
    a = 0.9 * eps_q
    nums = dict(n_ngb=float(n_ngb), dim=dim, eps_q=float(eps_q), H_lattice=H, H_nominal=H_nom,
                n_inside=int(r.size))
    if r.size == 0:
        raise Infeasible(f"no lattice neighbour inside the support at N_ngb = {n_ngb:g}",
                         t=0.0, **nums)
    if q[0] <= a:
        raise Infeasible(f"lattice neighbour inside the hard core: q = {q[0]:.4f} <= 0.9 eps "
                         f"= {a:.4f} (N_ngb = {n_ngb:g}, {dim}D lattice, H = {H:.4f} spacings)",
                         t=0.0, q=float(q[0]), core=a, **nums)
    sum_f = float(np.sum(r * force_shape(q, eps_q, zeta)))
    sum_w = float(np.sum(r * np.abs([dw_q(float(s), dim, kid) for s in q])))
    if not sum_f > 0.0:
        raise Infeasible(f"no positive pressure response on the lattice: sum_j r_j f(q_j) = "
                         f"{sum_f:.4g} <= 0 (N_ngb = {n_ngb:g}, {dim}D lattice, nearest q = "
                         f"{q[0]:.4f}, q0 = {q0(eps_q, zeta):.4f})",
                         t=0.0, sum_f=sum_f, q=float(q[0]), **nums)
    return Calibration(sum_w / sum_f, H, H_nom, bias, int(r.size), float(q[0]), sum_f, sum_w)


def feasible_range(dim: int, eps: float = 0.45, zeta: float = 1.0, eps_unit: str = "support",
                   n_lo: float = 1.5, n_hi: float = 400.0, kid: int = 0,
                   resolution: float = 1e-3) -> list[tuple[float, float]]:
    """Intervals of N_ngb where the lattice calibration is feasible (edges to ``resolution``).

    Scans a log grid, then bisects every edge; returns [(lo, hi), ...].
    """
    def ok(n):
        try:
            calibrate(dim, n, eps_in_support_units(eps, eps_unit, n, dim), zeta, kid)
            return True
        except Infeasible:
            return False

    grid = np.geomspace(n_lo, n_hi, 600)
    flags = [ok(n) for n in grid]

    def edge(lo, hi, flag_lo):
        while hi - lo > resolution:
            mid = 0.5 * (lo + hi)
            if ok(mid) == flag_lo:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)

    out, start = [], (grid[0] if flags[0] else None)
    for k in range(1, grid.size):
        if flags[k] != flags[k - 1]:
            x = edge(grid[k - 1], grid[k], flags[k - 1])
            if flags[k]:
                start = x
            else:
                out.append((start, x))
                start = None
    if start is not None:
        out.append((start, float(grid[-1])))
    return [(float(lo), float(hi)) for lo, hi in out]


# ----------------------------------------------------------------------------
# Compiled pair terms and loops.


@njit(cache=True, inline="always")
def _f(q, a, b, B):
    s = q - a
    t = q - b
    return (4.0 / (s * s * s) - B / (t * t)) * (1.0 - q)


@njit(cache=True, inline="always")
def _df(q, a, b, B):
    s = q - a
    t = q - b
    g = 4.0 / (s * s * s) - B / (t * t)
    dg = -12.0 / (s * s * s * s) + 2.0 * B / (t * t * t)
    return dg * (1.0 - q) - g


@njit(cache=True, inline="always")
def _Phi(q, a, b, B):
    phi0 = 2.0 / ((q - a) * (q - a)) - B / (q - b)
    return (1.0 - q) * phi0 - 2.0 / (q - a) + 2.0 / (1.0 - a) + B * np.log((1.0 - b) / (q - b))


@njit(cache=True, inline="always")
def _dissipation(i, j, k, rij, vr, e, H, rho, omega, P, c, dim, kid, alpha, beta, alpha_u):
    """MPM's AV acceleration (per unit m_j, along e_ij) and heating + conduction of i."""
    Fi = dw_q(rij / H[i], dim, kid) / H[i] ** (dim + 1)
    Fj = dw_q(rij / H[j], dim, kid) / H[j] ** (dim + 1)
    Fbar = 0.5 * (Fi / omega[i] + Fj / omega[j])
    irho_bar = 2.0 / (rho[i] + rho[j])
    acc, heat = viscosity(vr, c[i], c[j], irho_bar, alpha, beta, Fbar)
    return acc, heat + conduction(e[i], e[j], P[i], P[j], irho_bar, alpha_u, Fbar)


@njit(cache=True, parallel=True)
def _forces(x, v, m, e, H, rho, omega, P, c, start, nbr, dx, r, n_real, dim, kid,
            literal, amp, a_core, b_core, B, alpha, beta, alpha_u, dissipation, energy,
            acc, dedt, stiff, qmin, jmin, vsig):
    """The P-SPH pair loop: the potential's force, MPM's dissipation, the
    stiffness sum and the closest pair of each row.

    Pressure coupling (``literal`` False, ``amp`` = A): every pair term is
    symmetric in (i, j), so i and j get opposite terms. Literal eq. 13
    (``literal`` True, ``amp`` = K): a_i = (1/m_i) sum_j K 5.25/(6 pi H_ij)
    f(q_ij) e_ij, and no work on e. One loop for both, so that the parts the
    couplings share (the closest pair, the signal speed, the dissipation) are
    written once; the branch is uniform over a run.
    """
    Kc = amp * 5.25 / (6.0 * np.pi)
    for i in prange(n_real):
        Ai = P[i] / (rho[i] * rho[i])
        du = 0.0
        kk = 0.0
        qm = np.inf
        jm = -1
        best = c[i]
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            rij = r[k]
            Hij = 0.5 * (H[i] + H[j])
            q = rij / Hij
            if q < qm:
                qm = q
                jm = j
            if rij <= 0.0 or rij >= max(H[i], H[j]):
                continue
            vr = 0.0
            for d in range(dim):
                vr += (v[i, d] - v[j, d]) * dx[k, d]
            vr /= rij
            best = max(best, signal_term(vr, c[i], c[j], beta))
            s = 0.0
            if q < 1.0 and q > a_core:
                if literal:
                    s = Kc * _f(q, a_core, b_core, B) / (Hij * m[i])
                    kk += abs(Kc * _df(q, a_core, b_core, B) / (Hij * Hij * m[i]))
                else:
                    Hd1 = Hij ** (dim + 1)
                    pij = Ai + P[j] / (rho[j] * rho[j])
                    G = amp * _f(q, a_core, b_core, B) / Hd1
                    s = m[j] * pij * G
                    kk += abs(m[j] * pij * amp * _df(q, a_core, b_core, B) / (Hd1 * Hij))
                    if energy:
                        du -= m[j] * Ai * G * vr
            if dissipation:
                av, heat = _dissipation(i, j, k, rij, vr, e, H, rho, omega, P, c, dim, kid,
                                        alpha, beta, alpha_u)
                s += m[j] * av
                if energy:
                    du += m[j] * heat
            for d in range(dim):
                acc[i, d] += s * dx[k, d] / rij
        dedt[i] = du
        vsig[i] = best
        stiff[i] = kk
        qmin[i] = qm
        jmin[i] = jm


@njit(cache=True, parallel=True)
def _literal_potential(start, nbr, r, H, n_real, Kc, a_core, b_core, B, out):
    """Per-particle half of sum_j Kc Phi(q_ij) (each pair is seen from both sides)."""
    for i in prange(n_real):
        s = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            q = r[k] / (0.5 * (H[i] + H[j]))
            if q < 1.0 and q > a_core:
                s += _Phi(q, a_core, b_core, B)
        out[i] = 0.5 * Kc * s


@njit(cache=True, parallel=True)
def _close_counts(start, nbr, r, H, n_real, q_target, xi, tol, out):
    """Close pairs per particle (the Jacobi averaging of the control)."""
    for i in prange(n_real):
        c = 0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            target = max(q_target * 0.5 * (H[i] + H[j]), xi)
            if 0.0 < r[k] < target * (1.0 - tol):
                c += 1
        out[i] = c


@njit(cache=True, parallel=True)
def _pair_push(start, nbr, dx, r, m, v, H, n_real, q_target, xi, mass_weighted, fix_v,
               a_core, b_core, B, tol, dxo, dvo, count, beyond, degenerate, ncl, averaged):
    """Jacobi pair corrections: every listed pair closer than its target is set to it.

    Target distance: max(q_target (H_i+H_j)/2, xi) (pre-pass: xi = 0; control:
    q_target = 0). The separation
    deficit is shared by m_j/(m_i+m_j) (mass_weighted) or 1/2; with fix_v the
    approaching normal velocity is removed in the same shares (momentum kept).
    beyond counts pairs whose force f(r/H_ij) exceeds f(xi/H_ij) by more than 5 %.
    """
    dim = dx.shape[1]
    for i in prange(n_real):
        for d in range(dim):
            dxo[i, d] = 0.0
            dvo[i, d] = 0.0
        nc = 0
        nb = 0
        ndg = 0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            rij = r[k]
            Hij = 0.5 * (H[i] + H[j])
            target = max(q_target * Hij, xi)
            if rij >= target * (1.0 - tol):
                continue
            if rij <= 0.0:
                ndg += 1
                continue
            w = m[j] / (m[i] + m[j]) if mass_weighted else 0.5
            if averaged:
                # Position-based-dynamics averaging: a pair's correction is
                # divided by the larger close-pair count of its two particles
                # (the same factor on both sides keeps momentum), so a
                # crowded particle is not pushed by the sum of all its pairs.
                nj = ncl[j] if j < n_real else ncl[i]
                w = w / max(1, max(ncl[i], nj))
            g = w * (target - rij) / rij
            for d in range(dim):
                dxo[i, d] += g * dx[k, d]
            if fix_v:
                vr = 0.0
                for d in range(dim):
                    vr += (v[i, d] - v[j, d]) * dx[k, d]
                vr /= rij
                if vr < 0.0:
                    for d in range(dim):
                        dvo[i, d] -= w * vr * dx[k, d] / rij
                qx = xi / Hij
                qr = rij / Hij
                if qr <= a_core or qx <= a_core:
                    nb += 1
                else:
                    fx = _f(qx, a_core, b_core, B)
                    if _f(qr, a_core, b_core, B) > fx + FORCE_EXCESS * abs(fx):
                        nb += 1
            nc += 1
        count[i] = nc
        beyond[i] = nb
        degenerate[i] = ndg


# ----------------------------------------------------------------------------
# Geometry helpers shared by the pre-pass (setup or shared start) and the control.


@dataclass
class _Scene:
    """What the density solve and the pair corrections need, without a Simulation."""

    m: np.ndarray
    H0: np.ndarray
    H_lo: np.ndarray
    H_hi: np.ndarray
    spacing: np.ndarray
    dim: int
    box_lo: np.ndarray
    box_hi: np.ndarray
    periodic: tuple
    walls: bool
    eta: float
    kid: int
    tol: float
    max_iter: int


def _scene_from_sim(sim) -> _Scene:
    c = sim.cfg["density"]
    return _Scene(sim.m, sim.H.copy(), sim.H_lo, sim.H_hi, np.asarray(sim.p.spacing, float),
                  sim.dim, sim.box_lo, sim.box_hi, sim.periodic, bool(sim.p.walls), sim.eta,
                  sim.kid, float(c["tol"]), int(c["max_iter"]))


def _extend(scene: _Scene, x: np.ndarray, depth: float):
    """Positions plus mirror ghosts (as Simulation._extend); returns (x_ext, src)."""
    if not scene.walls:
        return x, np.empty(0, dtype=np.int64)
    return mirror_extend(x, scene.box_lo[0], scene.box_hi[0], depth)


def _wrap(scene_or_sim, x: np.ndarray) -> None:
    for ax, per in enumerate(scene_or_sim.periodic):
        if per:
            lo, hi = scene_or_sim.box_lo[ax], scene_or_sim.box_hi[ax]
            x[:, ax] = lo + np.mod(x[:, ax] - lo, hi - lo)


def _density(scene: _Scene, x: np.ndarray, H_guess: np.ndarray):
    """The density-H solve at positions x, by bisection (robust from any start).

    ``solve_density`` with no Newton iterations bisects f(H) = rho_sum(H) -
    m (eta/H)^d on [H_lo, H_search]; f has one root (rho_sum H^d grows with H).
    Bisection is used because the Newton step of ``solve_density`` moves H up
    whenever df/dH <= 0, even where f > 0 (H too large): from a Poisson start a
    clustered particle's H then runs away to the H bound (see the report).
    A particle whose root lies beyond its search radius is searched again wider.

    Returns (H, rho, src, nl): solved H of the real particles, the ghost sources
    and the search list (radius 1.25 H, a superset of the pairs r < H_ij).
    """
    n = x.shape[0]
    H = H_guess.copy()
    for _attempt in range(12):
        H_search = np.minimum(H * SEARCH_SLACK, scene.H_hi)
        x_ext, src = _extend(scene, x, float(H_search.max()) * 1.0001)
        H_ext = np.concatenate([H_search, H_search[src]])
        nl = neighbours.build(x_ext, H_ext, 1.0, scene.box_lo, scene.box_hi, scene.periodic,
                              n_query=n)
        m_ext = np.concatenate([scene.m, scene.m[src]])
        rho, omega = np.empty(n), np.empty(n)
        iters, flags = np.empty(n, np.int64), np.empty(n, np.int64)
        Hs = H.copy()
        solve_density(m_ext, Hs, H_search, H_search, scene.H_lo, scene.H_hi, nl.start, nl.nbr,
                      nl.r, n, scene.dim, scene.kid, scene.eta, scene.tol, 0, rho, omega, iters,
                      flags, np.empty(n, np.int64))
        f = rho - scene.m * (scene.eta / Hs) ** scene.dim
        wider = (f < 0.0) & (Hs >= H_search * (1.0 - 2.0 * scene.tol)) & (H_search < scene.H_hi)
        if not np.any(wider):
            return Hs, rho, src, nl
        H = np.where(wider, H_search * SEARCH_SLACK, Hs)
    raise Infeasible("smoothing lengths kept growing past the neighbour search in the "
                     "P-SPH start", t=0.0)


def _pair_q(nl, H_ext: np.ndarray, n: int):
    """(q_ij, i, j) of every listed entry, q_ij = r_ij / ((H_i + H_j)/2)."""
    rows = np.repeat(np.arange(n), np.diff(nl.start[: n + 1]))
    q = nl.r / (0.5 * (H_ext[rows] + H_ext[nl.nbr]))
    return q, rows, nl.nbr


def _min_pair(q, rows, nbr):
    if q.size == 0:
        return np.inf, -1, -1
    k = int(np.argmin(q))
    return float(q[k]), int(rows[k]), int(nbr[k])


def prepass(scene: _Scene, x: np.ndarray, eps_q: float, margin: float, max_iter: int):
    """Hard-core pre-pass: push apart pairs closer than q = 0.9 eps + margin.

    Each iteration solves density and H at the current positions (the run's own
    H, not the nominal one: a Sod contact particle's H grows toward the sparse
    side), then moves every pair with q_ij < 0.9 eps + margin apart along e_ij
    toward that q, half each, Jacobi style (all corrections from the same
    positions, summed) and under-relaxed by PREPASS_RELAX. It has converged
    when no pair is closer than q = 0.9 eps + margin/2.

    Returns
    -------
    x : (N, d) the pre-passed positions
    H, rho : the solved H and density there
    info : dict of plain numbers (iterations, pairs, displacement in spacings)
    """
    n = x.shape[0]
    x = x.copy()
    x_raw = x.copy()
    a = 0.9 * eps_q
    q_t, q_ok = a + margin, a + 0.5 * margin
    H = scene.H0.copy()
    dxo = np.zeros_like(x)
    dvo = np.zeros_like(x)
    cnt, bey, deg = (np.zeros(n, np.int64) for _ in range(3))
    v0 = np.zeros_like(x)
    info = {}
    for it in range(max_iter + 1):
        H, rho, src, nl = _density(scene, x, H)
        H_ext = np.concatenate([H, H[src]])
        q, rows, nbr = _pair_q(nl, H_ext, n)
        qm, im, jm = _min_pair(q, rows, nbr)
        if it == 0:
            info["pairs_inside_core_raw"] = int(np.count_nonzero(q <= a)) // 2
            info["pairs_below_target_raw"] = int(np.count_nonzero(q < q_t)) // 2
            info["q_min_raw"] = qm
        if qm >= q_ok:
            break
        if it == max_iter:
            raise Infeasible(f"P-SPH hard-core pre-pass did not converge in {max_iter} "
                             f"iterations: closest pair q = {qm:.4f} (particles {im}, {jm}), "
                             f"target {q_t:.4f}, hard core {a:.4f}", t=0.0, q=qm, core=a,
                             iterations=max_iter,
                             pairs_below=int(np.count_nonzero(q < q_ok)) // 2)
        m_ext = np.concatenate([scene.m, scene.m[src]])
        _pair_push(nl.start, nl.nbr, nl.dx, nl.r, m_ext, v0, H_ext, n, q_t, 0.0, False, False,
                   a, 0.85 * eps_q, 1.0, 0.0, dxo, dvo, cnt, bey, deg,
                   np.zeros(1, np.int64), False)
        dxo *= PREPASS_RELAX
        if np.any(deg):
            raise Infeasible("P-SPH pre-pass: coincident particles (r = 0) in the start",
                             t=0.0, pairs=int(deg.sum()))
        x += dxo
        _wrap(scene, x)
    disp = x - x_raw
    for ax, per in enumerate(scene.periodic):
        if per:
            L = scene.box_hi[ax] - scene.box_lo[ax]
            disp[:, ax] -= L * np.round(disp[:, ax] / L)
    dn = np.sqrt(np.sum(disp**2, axis=1)) / scene.spacing
    info.update(iterations=int(it), q_min=float(qm), q_target=float(q_t),
                displacement_max=float(dn.max()), displacement_rms=float(np.sqrt(np.mean(dn**2))),
                particles_moved=int(np.count_nonzero(dn > 0.0)))
    return x, H, rho, info


def _count_close(x, xi, box_lo, box_hi, periodic) -> tuple[int, float]:
    """Pairs closer than xi (1 - XI_TOL) and the smallest pair distance below xi (inf if none)."""
    nl = neighbours.build(x, np.full(x.shape[0], xi), 1.0, box_lo, box_hi, periodic)
    close = nl.r < xi * (1.0 - XI_TOL)
    return int(np.count_nonzero(close)) // 2, float(nl.r.min()) if nl.r.size else np.inf


def _safe_fraction(x, dxo, H, core, box_lo, box_hi, periodic, halvings: int = 6) -> float:
    """Largest lambda in {1, 1/2, ..., 2^-halvings} whose step x + lambda dxo puts no
    pair inside the hard core (q_ij <= core); 0 if none does.

    Scaling every correction by one factor keeps the step momentum-conserving
    and order-independent; it stops the control from pushing a particle out
    of one close pair into a third particle's core (measured: a first-step
    breach at q = 0.38 with the unguarded step, 15 neighbours).
    """
    # A pair with q_ij <= core has r_ij <= core (H_i + H_j)/2 <= core max(H_i, H_j),
    # so a list at that radius (nudged up: the list's test is strict) holds
    # every pair the test can find: the same answer as a list at the full
    # support, with about core^dim of its pairs (profiled: five full builds a
    # step were 70 % of a 2D P-SPH step).
    kappa = core * (1.0 + 1e-9)
    lam = 1.0
    for _ in range(halvings + 1):
        xt = x + lam * dxo
        for ax, per in enumerate(periodic):
            if per:
                L = box_hi[ax] - box_lo[ax]
                xt[:, ax] = box_lo[ax] + np.mod(xt[:, ax] - box_lo[ax], L)
        nl = neighbours.build(xt, H, kappa, box_lo, box_hi, periodic)
        q, _, _ = _pair_q(nl, H, x.shape[0])
        if q.size == 0 or float(q.min()) > core:
            return lam
        lam *= 0.5
    return 0.0


def incompressibility_control(x, v, m, H, xi, box_lo, box_hi, periodic, eps_q, zeta,
                              sweeps: int = 1, count_left: bool = True,
                              averaged: bool = False):
    """Eqs. 14-16 as the suite runs them, in place on x and v (no ghosts).

    Every pair closer than xi is moved apart along e_ij to xi, the deficit
    shared by m_j/(m_i+m_j), and its approaching normal velocity removed in the
    same shares (momentum and centre of mass kept). All corrections come from
    the positions before any is applied and are summed (Jacobi), so the result
    does not depend on pair order. One sweep is one application (the run's);
    a particle in several close pairs gets the sum of their pushes, so in a
    crowded set one sweep leaves some pairs (new or old) closer than xi:
    ``count_left`` counts them.

    Parameters
    ----------
    x, v : (N, d) positions and velocities, changed in place
    m, H : (N,) masses and support radii (H for the 5 % force-excess rule)
    xi : closest approach; box_lo, box_hi, periodic: the box (periodic images)
    eps_q, zeta : the potential's parameters (eps in units of H)

    Returns
    -------
    dict : pairs (corrections made), beyond (of those, pairs whose force
    f(r/H_ij) exceeds f(xi/H_ij) by more than 5 %: applied anyway), left
    (pairs closer than xi afterwards, -1 if not counted), r_min_left,
    ke_removed, degenerate (coincident pairs, not corrected).
    """
    n, dim = x.shape
    a, b, B = _core(eps_q, zeta)
    ke0 = 0.5 * float(np.sum(m[:, None] * v**2))
    dxo = np.zeros_like(x)
    dvo = np.zeros_like(x)
    cnt, bey, deg = (np.zeros(n, np.int64) for _ in range(3))
    out = {"pairs": 0, "beyond": 0, "degenerate": 0, "left": -1, "r_min_left": np.inf}
    Hxi = np.full(n, xi)
    for _sweep in range(sweeps):
        nl = neighbours.build(x, Hxi, 1.0, box_lo, box_hi, periodic)
        ncl = np.zeros(n, np.int64)
        if averaged:
            _close_counts(nl.start, nl.nbr, nl.r, H, n, 0.0, xi, XI_TOL, ncl)
        _pair_push(nl.start, nl.nbr, nl.dx, nl.r, m, v, H, n, 0.0, xi, True, True,
                   a, b, B, XI_TOL, dxo, dvo, cnt, bey, deg, ncl, averaged)
        pairs = int(cnt.sum()) // 2
        out["pairs"] += pairs
        out["beyond"] += int(bey.sum()) // 2
        out["degenerate"] += int(deg.sum()) // 2
        if pairs == 0:
            break
        # Guard with a margin: H changes in the next density solve.
        lam = (_safe_fraction(x, dxo, H, a * 1.02, box_lo, box_hi, periodic)
               if averaged else 1.0)
        out["lambda_min"] = min(out.get("lambda_min", 1.0), lam)
        if lam == 0.0:
            out["skipped"] = out.get("skipped", 0) + 1
            break
        x += lam * dxo
        v += lam * dvo
        for ax, per in enumerate(periodic):
            if per:
                x[:, ax] = box_lo[ax] + np.mod(x[:, ax] - box_lo[ax], box_hi[ax] - box_lo[ax])
    if count_left:
        if out["pairs"] == 0 and out["degenerate"] == 0:
            out["left"] = 0
        else:
            out["left"], out["r_min_left"] = _count_close(x, xi, box_lo, box_hi, periodic)
    out["ke_removed"] = ke0 - 0.5 * float(np.sum(m[:, None] * v**2))
    return out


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
    qm, im, jm = _min_pair(q, rows, nbr)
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
    a, b, B = _core(eps_q, zeta)
    cal = calibrate(dim, sim.n_ngb, eps_q, zeta, sim.kid)
    stats = {"calibration_" + k: (float(v) if isinstance(v, float) else int(v))
             for k, v in cal._asdict().items()}
    # Incompressibility control (eqs. 14-16): only with a rest density.
    control = _control_on(cfg, sim.p.rho0)
    xi = _xi(cfg, float(np.mean(sim.m)), sim.p.rho0, dim) if control else 0.0
    if control:
        stats["xi_in_spacings"] = xi / float(np.mean(sim.p.spacing))
    # Hard-core pre-pass; the start check uses the H solved at the final positions.
    scene = _scene_from_sim(sim)
    if ps["prepass"]:
        x, H, _, info = prepass(scene, sim.x, eps_q, float(ps["prepass_margin"]),
                                int(ps["prepass_max_iter"]))
        sim.x[:] = x
        stats.update({"prepass_" + k: v for k, v in info.items()})
        where = " after the pre-pass"
    else:
        H = scene.H0
        where = "; psph.prepass is off"
    H, rho, src, nl = _density(scene, sim.x, H)
    q, rows, nbr = _pair_q(nl, np.concatenate([H, H[src]]), sim.n)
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
    _forces(sim.xe, sim.ve, sim.me, sim.ee, sim.He, sim.rhoe, sim.omegae, sim.Pe, sim.ce,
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
    _literal_potential(sim.nl.start, sim.nl.nbr, sim.nl.r, sim.He, sim.n,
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
    scene = _Scene(np.full(n, cfg["rho0"] * vol / n), H0, H0 / hb, H0 * hb, spacing, dim,
                   np.zeros(dim), box, (True,) * dim, False, eta, KERNEL_IDS[cfg["kernel"]],
                   float(cfg["density"]["tol"]), int(cfg["density"]["max_iter"]))
    eps_q = eps_in_support_units(float(ps["epsilon"]), ps["eps_unit"], n_ngb, dim)
    x_new, _, _, _ = prepass(scene, x, eps_q, float(ps["prepass_margin"]),
                             int(ps["prepass_max_iter"]))
    return x_new
