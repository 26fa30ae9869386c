"""Artificial viscosity and conductivity pair terms (paper eq. 10's second sum).

Shared by MPM and by P-SPH (which keeps MPM's dissipation by default). With
the averaged kernel-gradient magnitude Fbar_ij <= 0 and an approaching pair
(v_ij . e_ij < 0) the viscous acceleration repels, the viscous heating is
>= 0, and conduction carries e from hot to cold: tests check each sign.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def viscosity(vr, ci, cj, irho_bar, alpha, beta, Fbar):
    """(acceleration magnitude along e_ij per unit m_j, heating of i per unit m_j).

    v_sig = (c_i + c_j - beta v_ij.e_ij)/2 (Price's ndspmhd; PySPH).
    ``irho_bar`` is 1/rho_bar, rho_bar = (rho_i + rho_j)/2: the pair loops
    form one reciprocal per pair and multiply (a division costs several
    multiplications, and these loops are the run's hot spot).
    """
    if vr >= 0.0:
        return 0.0, 0.0
    vsig = 0.5 * (ci + cj - beta * vr)
    k = alpha * vsig * irho_bar * Fbar  # <= 0
    return k * vr, -0.5 * k * vr * vr


@njit(cache=True, inline="always")
def signal_term(vr, ci, cj, beta):
    """A pair's time-step signal speed c_i + c_j - beta min(v_ij.e_ij, 0).

    Every scheme's force loop takes c_max,i = max(c_i, max_j signal_term)
    over its force pass's pairs (solver.signal_speed is the reference).
    """
    return ci + cj - beta * min(vr, 0.0)


@njit(cache=True, inline="always")
def conduction(ei, ej, Pi, Pj, irho_bar, alpha_u, Fbar):
    """de_i/dt per unit m_j, v_sig,u = sqrt(|P_i - P_j| / rho_bar) (Price 2008);
    ``irho_bar`` = 1/rho_bar as in :func:`viscosity`."""
    vsig_u = np.sqrt(abs(Pi - Pj) * irho_bar)
    return alpha_u * vsig_u * irho_bar * (ei - ej) * Fbar
