"""MPM: Price (2012) variational SPH with grad-h terms (paper eq. 10).

Momentum: dv_i/dt = -sum_j m_j [P_i/(Omega_i rho_i^2) grad_i W_ij(H_i)
+ P_j/(Omega_j rho_j^2) grad_i W_ij(H_j)] + artificial viscosity; energy:
de_i/dt = P_i/(Omega_i rho_i^2) sum_j m_j v_ij . grad_i W_ij(H_i) + viscous
heating + artificial conductivity (Price 2008). Parameters: ``mpm.alpha``,
``mpm.beta`` (2, as Price's code), ``mpm.alpha_u``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, prange

from psph_bench.dissipation import conduction, viscosity
from psph_bench.kernels import dw_q

NAME = "mpm"
LABEL = "MPM"
PAPER = "Price (2012) variational SPH, grad-h, AV + AC (Perea & Cordero eq. 10)"
KAPPA = 1.0


class Params(NamedTuple):
    alpha: float
    beta: float
    alpha_u: float


def setup(cfg: dict, sim) -> Params:
    c = cfg["mpm"]
    return Params(float(c["alpha"]), float(c["beta"]), float(c["alpha_u"]))


def force_kappa(params: Params) -> float:
    return KAPPA


@njit(cache=True, parallel=True)
def _forces(x, v, m, e, H, rho, omega, P, c, start, nbr, dx, r, n_real, dim, kid,
            alpha, beta, alpha_u, energy, a, dedt):
    for i in prange(n_real):
        Ai = P[i] / (omega[i] * rho[i] * rho[i])
        Hi1 = H[i] ** (dim + 1)
        du = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            rij = r[k]
            if rij <= 0.0 or rij >= max(H[i], H[j]):
                continue
            Fi = dw_q(rij / H[i], dim, kid) / Hi1
            Fj = dw_q(rij / H[j], dim, kid) / H[j] ** (dim + 1)
            Aj = P[j] / (omega[j] * rho[j] * rho[j])
            vr = 0.0
            for d in range(dim):
                vr += (v[i, d] - v[j, d]) * dx[k, d]
            vr /= rij
            Fbar = 0.5 * (Fi / omega[i] + Fj / omega[j])
            rho_bar = 0.5 * (rho[i] + rho[j])
            acc, heat = viscosity(vr, c[i], c[j], rho_bar, alpha, beta, Fbar)
            s = -m[j] * (Ai * Fi + Aj * Fj) + m[j] * acc
            for d in range(dim):
                a[i, d] += s * dx[k, d] / rij
            if energy:
                du += m[j] * (Ai * vr * Fi + heat
                              + conduction(e[i], e[j], P[i], P[j], rho_bar, alpha_u, Fbar))
        dedt[i] = du


def forces(sim, nl, params: Params, a, dedt) -> float:
    _forces(sim.xe, sim.ve, sim.me, sim.ee, sim.He, sim.rhoe, sim.omegae, sim.Pe, sim.ce,
            nl.start, nl.nbr, nl.dx, nl.r, sim.n, sim.dim, sim.kid,
            params.alpha, params.beta, params.alpha_u, sim.energy, a, dedt)
    return np.inf


def after_drift(sim, params, dt) -> None:
    return None


def extra_energy(sim, params) -> float:
    return 0.0


def diagnostics(sim, params) -> dict:
    return {}


def snapshot_fields(sim, params) -> dict:
    return {"GradHTerms": (sim.omega, "grad-h correction Omega_i (Price 2012)")}
