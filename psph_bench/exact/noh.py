"""Noh's implosion (Noh 1987, J. Comput. Phys. 72, 78) in 1, 2 or 3 dimensions.

A cold gas (rho0, P = 0) streams at unit speed u0 towards the origin. A
shock is reflected from it and moves out at the speed D = u0 (gamma - 1) / 2,
so r_s = D t (= t / 3 for gamma = 5/3). Ahead of it the flow is a free
convergent stream whose density piles up geometrically,

    rho = rho0 (1 + u0 t / r)^(d - 1),   v = -u0 r_hat,   P = 0     (r > r_s)

and behind it the gas is at rest with

    rho = rho0 ((gamma + 1) / (gamma - 1))^d,   P = rho u0^2 (gamma - 1) / 2,
    e = u0^2 / 2                                                      (r < r_s)

(2D, gamma = 5/3: rho = 16, P = 16/3). These follow from the Rankine--Hugoniot
conditions of a strong shock moving at D into gas of density
rho0 ((gamma + 1)/(gamma - 1))^(d - 1) and velocity -u0.
"""

from __future__ import annotations

import numpy as np

__all__ = ["shock_speed", "shock_radius", "post_shock", "pre_shock_density", "profile"]


def shock_speed(gamma: float, u0: float = 1.0) -> float:
    """Outward speed of the reflected shock, u0 (gamma - 1) / 2."""
    return u0 * (gamma - 1.0) / 2.0


def shock_radius(t: float, gamma: float, u0: float = 1.0) -> float:
    """r_s(t) = u0 (gamma - 1) t / 2."""
    return shock_speed(gamma, u0) * t


def pre_shock_density(r, t: float, dim: int = 2, rho0: float = 1.0, u0: float = 1.0):
    """Density of the free convergent stream, rho0 (1 + u0 t / r)^(d - 1)."""
    r = np.asarray(r, dtype=float)
    return rho0 * (1.0 + u0 * t / r) ** (dim - 1)


def post_shock(gamma: float, dim: int = 2, rho0: float = 1.0, u0: float = 1.0) -> dict:
    """The uniform state behind the shock: rho, P, e (velocity 0)."""
    rho = rho0 * ((gamma + 1.0) / (gamma - 1.0)) ** dim
    P = rho * u0**2 * (gamma - 1.0) / 2.0
    return {"rho": rho, "P": P, "e": P / ((gamma - 1.0) * rho)}


def profile(r, t: float, gamma: float, dim: int = 2, rho0: float = 1.0, u0: float = 1.0):
    """Exact rho, radial velocity v_r and P at radii ``r`` (shape of ``r``) at time t > 0."""
    r = np.asarray(r, dtype=float)
    rs = shock_radius(t, gamma, u0)
    post = post_shock(gamma, dim, rho0, u0)
    inside = r < rs
    safe = np.where(inside, 1.0, r)
    rho = np.where(inside, post["rho"], pre_shock_density(safe, t, dim, rho0, u0))
    v_r = np.where(inside, 0.0, -u0)
    P = np.where(inside, post["P"], 0.0)
    return rho, v_r, P
