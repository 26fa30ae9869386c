"""Physical (Navier--Stokes) viscosity: Morris, Fox & Zhu (1997) pair term.

Only a case that declares a kinematic viscosity nu > 0
(``solver.Particles.viscosity``; today the Taylor--Green vortex) gets this
term: the solver adds it after the scheme's forces, so no scheme module
knows about it and every other run is the inviscid one it was.

Morris et al.'s (1997, J. Comput. Phys. 136, 214) viscous term with mu = rho nu,

    dv_i/dt += sum_j m_j nu (1/rho_i + 1/rho_j) F_ij r_ij / (r_ij^2 + eta_ij^2) v_ij
    de_i/dt += -1/2 sum_j m_j nu (1/rho_i + 1/rho_j) F_ij r_ij / (r_ij^2 + eta_ij^2) |v_ij|^2

F_ij = (W'(r_ij, H_i) + W'(r_ij, H_j))/2 <= 0 is the mean kernel-gradient
magnitude (symmetric in i and j, so the pair forces are equal and opposite
and momentum is conserved to round-off), eta_ij = 0.1 h_ij with
h_ij = (H_i + H_j)/4 (Morris' 0.1 h; h = H/2 as the time step's) keeps the
denominator away from zero. In the continuum the sum is nu times the
Laplacian of v (Brookshaw's form: the second moment of x.grad W/r^2 is the
Laplacian), which is the whole viscous term of an incompressible fluid;
it leaves out nu grad(div v), small where the flow is nearly
incompressible, and it does not conserve angular momentum (the pair force
is along v_ij, not e_ij).

The heating term is minus half the pair's work on each partner, so the
kinetic energy the term removes, sum_i m_i v_i . dv_i/dt = 1/2 sum_ij m_i m_j
K_ij |v_ij|^2 <= 0 (K_ij the pair factor), is exactly the internal energy it
adds. Explicit diffusion needs dt <= C_nu h^2 / nu (Morris: C_nu = 0.125,
h = H/2); :func:`add` returns that limit.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from psph_bench.kernels import dw_q

__all__ = ["C_NU", "ETA", "pair_loop", "add", "time_step"]

#: Morris et al.'s (1997) diffusion number: dt <= C_NU h^2 / nu, h = H/2.
C_NU = 0.125
#: eta_ij = ETA h_ij (Morris' 0.1 h): the denominator's softening.
ETA = 0.1


@njit(cache=True, parallel=True)
def pair_loop(v, m, H, rho, start, nbr, dx, r, n_real, dim, kid, nu, energy, a, dedt):
    """Add the viscous acceleration to ``a`` (n_real, nv) and its heating to ``dedt`` (n_real,).

    ``v``, ``m``, ``H``, ``rho`` are the extended arrays (real particles, then
    ghosts) the scheme's pair loops read; ``start``, ``nbr``, ``dx``, ``r`` the
    CSR list (dx = x_i - x_j). Pairs at r >= max(H_i, H_j) (kept entries of a
    Verlet-skin list) contribute nothing. ``energy`` False leaves ``dedt``.
    """
    nv = dx.shape[1]
    eta2 = (0.25 * ETA) ** 2  # (ETA h_ij)^2 = ETA^2 (H_i + H_j)^2 / 16
    for i in prange(n_real):
        heat = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            rij = r[k]
            if rij <= 0.0 or rij >= max(H[i], H[j]):
                continue
            F = 0.5 * (dw_q(rij / H[i], dim, kid) / H[i] ** (dim + 1)
                       + dw_q(rij / H[j], dim, kid) / H[j] ** (dim + 1))
            Hs = H[i] + H[j]
            K = m[j] * nu * (1.0 / rho[i] + 1.0 / rho[j]) * F * rij / (rij * rij + eta2 * Hs * Hs)
            v2 = 0.0
            for d in range(nv):
                vd = v[i, d] - v[j, d]
                a[i, d] += K * vd
                v2 += vd * vd
            heat -= 0.5 * K * v2
        if energy:
            dedt[i] += heat


def time_step(H: np.ndarray, nu: float) -> float:
    """The explicit-diffusion limit min_i C_NU (H_i/2)^2 / nu."""
    return float(C_NU * (0.5 * np.min(H)) ** 2 / nu)


def add(sim, nl, a: np.ndarray, dedt: np.ndarray) -> float:
    """Add the term for ``sim``'s declared viscosity ``sim.nu`` to ``a`` and
    ``dedt`` (the scheme's forces, already filled) and return its time-step limit."""
    pair_loop(sim.ve, sim.me, sim.He, sim.rhoe, nl.start, nl.nbr, nl.dx, nl.r, sim.n, sim.dim,
              sim.kid, sim.nu, sim.energy, a, dedt)
    return time_step(sim.H, sim.nu)
