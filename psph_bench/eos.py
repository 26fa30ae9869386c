"""Ideal-gas equation of state, P = (gamma - 1) rho e, c = sqrt(gamma P / rho).

The paper's eq. 9 writes p = (gamma-1) rho and calls it Tait's equation; the
shock tubes need the ideal gas with an energy equation (a listed departure).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def ideal_gas(rho, e, gamma, P, c):
    """Fill P and c (arrays of len(rho)) in place."""
    for i in range(rho.shape[0]):
        P[i] = (gamma - 1.0) * rho[i] * e[i]
        c[i] = np.sqrt(gamma * P[i] / rho[i]) if P[i] > 0.0 else 0.0


def energy_for_sound_speed(c0: float, gamma: float) -> float:
    """Specific internal energy e with c = c0: c^2 = gamma (gamma-1) e."""
    return c0 * c0 / (gamma * (gamma - 1.0))
