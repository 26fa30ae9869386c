"""Taylor--Green vortex: the decaying exact solution of the incompressible Navier--Stokes equations.

Periodic unit box, wavenumber 2 pi, amplitude U, density rho0, kinematic
viscosity nu = U / Re (unit box length), b = -8 pi^2 / Re = -2 (2 pi)^2 nu:

    u = -U e^{b t} cos(2 pi x) sin(2 pi y)
    v =  U e^{b t} sin(2 pi x) cos(2 pi y)
    p = -rho0 U^2 e^{2 b t} (cos 4 pi x + cos 4 pi y) / 4

(issue #15's scene notes; Taylor & Green 1937). The field is divergence-free, its
nonlinear term is a pure gradient balanced by p, and the viscous term decays
it at the rate b; the kinetic energy decays as e^{2 b t}, the same rate
that a weakly-compressible run (c0 = 10 U) should reproduce to O(Ma^2).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["decay_rate", "velocity", "pressure", "kinetic_energy"]


def decay_rate(Re: float) -> float:
    """b = -8 pi^2 / Re (velocity amplitude ~ e^{b t})."""
    return -8.0 * math.pi**2 / Re


def velocity(x, t: float, U: float = 1.0, Re: float = 100.0) -> np.ndarray:
    """Exact velocity at positions ``x`` (shape (n, 2)) and time t, shape (n, 2)."""
    x = np.asarray(x, dtype=float)
    amp = U * math.exp(decay_rate(Re) * t)
    kx, ky = 2.0 * math.pi * x[:, 0], 2.0 * math.pi * x[:, 1]
    return np.column_stack([-amp * np.cos(kx) * np.sin(ky), amp * np.sin(kx) * np.cos(ky)])


def pressure(x, t: float, U: float = 1.0, Re: float = 100.0, rho0: float = 1.0) -> np.ndarray:
    """Exact pressure (zero mean; add any background) at positions ``x``, shape (n,)."""
    x = np.asarray(x, dtype=float)
    amp2 = rho0 * U**2 * math.exp(2.0 * decay_rate(Re) * t)
    return -0.25 * amp2 * (np.cos(4.0 * math.pi * x[:, 0]) + np.cos(4.0 * math.pi * x[:, 1]))


def kinetic_energy(t: float, U: float = 1.0, Re: float = 100.0, rho0: float = 1.0) -> float:
    """Total kinetic energy in the unit box, rho0 U^2 e^{2 b t} / 4."""
    return 0.25 * rho0 * U**2 * math.exp(2.0 * decay_rate(Re) * t)
