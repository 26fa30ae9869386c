"""Equations of state: the ideal gas every case uses, and a linear barotropic one.

* ``ideal_gas``: P = (gamma - 1) rho e, c = sqrt(gamma P / rho), e integrated.
  The paper's eq. 9 writes p = (gamma-1) rho and calls it Tait's equation; the
  shock tubes need the ideal gas with an energy equation (a listed departure).
* ``linear``: the weakly compressible P = c0^2 (rho - rho0), c = c0, no energy
  equation. P is negative where rho < rho0 (the solver allows that for this
  EOS only). Its internal energy is what the pressure's work stores,
  e(rho) = int_rho0^rho P/rho'^2 drho' = c0^2 (ln(rho/rho0) + rho0/rho - 1),
  so E_kin + sum m e(rho) is the conserved total of an inviscid run. A case
  declares it (``Particles.eos``); only the Taylor-Green vortex offers it.

The solver calls ``fill(rho, e, gamma, P, c)`` once per force evaluation: a
barotropic EOS writes e(rho) into ``e`` (the solver keeps it as the state's
internal energy); the ideal gas reads ``e``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = ["IdealGas", "Linear", "EOS_NAMES", "ideal_gas", "linear", "energy_for_sound_speed"]


@njit(cache=True)
def ideal_gas(rho, e, gamma, P, c):
    """Fill P and c (arrays of len(rho)) in place."""
    for i in range(rho.shape[0]):
        P[i] = (gamma - 1.0) * rho[i] * e[i]
        c[i] = np.sqrt(gamma * P[i] / rho[i]) if P[i] > 0.0 else 0.0


@njit(cache=True)
def linear(rho, c0, rho0, e, P, c):
    """Fill P = c0^2 (rho - rho0), c = c0 and e = e(rho) in place."""
    c2 = c0 * c0
    for i in range(rho.shape[0]):
        P[i] = c2 * (rho[i] - rho0)
        c[i] = c0
        e[i] = c2 * (math.log(rho[i] / rho0) + rho0 / rho[i] - 1.0) if rho[i] > 0.0 else np.inf


@dataclass(frozen=True)
class IdealGas:
    """The ideal gas of the run's ``gamma`` (every case's default)."""

    name = "ideal_gas"
    barotropic = False  # e is a state variable, integrated
    p_min = 0.0  # the solver's state check: P below this is a failed state

    def fill(self, rho, e, gamma, P, c) -> None:
        ideal_gas(rho, e, gamma, P, c)


@dataclass(frozen=True)
class Linear:
    """P = c0^2 (rho - rho0): weakly compressible, barotropic."""

    c0: float
    rho0: float
    name = "linear"
    barotropic = True
    p_min = -math.inf

    def fill(self, rho, e, gamma, P, c) -> None:
        linear(rho, self.c0, self.rho0, e, P, c)


#: The ``eos`` values a case may offer (the Taylor-Green case's key).
EOS_NAMES = ("ideal_gas", "linear")


def energy_for_sound_speed(c0: float, gamma: float) -> float:
    """Specific internal energy e with c = c0: c^2 = gamma (gamma-1) e."""
    return c0 * c0 / (gamma * (gamma - 1.0))
