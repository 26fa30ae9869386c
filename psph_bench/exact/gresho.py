"""Gresho--Chan vortex: a steady rotating flow in pressure balance.

Gresho & Chan (1990), in the form used by Liska & Wendroff (2003, SIAM J.
Sci. Comput. 25, 995), Springel (2010, MNRAS 401, 791, section 8.2) and
issue #15's scene notes: uniform density rho0, azimuthal velocity

    v_phi = 5 r          (r < 0.2)
            2 - 5 r      (0.2 <= r < 0.4)
            0            (r >= 0.4)

and the pressure from radial balance dP/dr = rho0 v_phi^2 / r with
P(0) = P0 = 5 (for rho0 = 1):

    P = P0 + 12.5 r^2                                  (r < 0.2)
        P0 + 4 + 12.5 r^2 - 20 r + 4 ln(r / 0.2)       (0.2 <= r < 0.4)
        P0 - 2 + 4 ln 2                                (r >= 0.4)

(times rho0 on every term but P0). The flow is an exact steady solution of
the inviscid Euler equations for any equation of state, so the answer at
any time is the initial state; gamma does not enter.
"""

from __future__ import annotations

import numpy as np

__all__ = ["R_INNER", "R_OUTER", "v_phi", "pressure", "fields"]

R_INNER = 0.2
R_OUTER = 0.4


def v_phi(r) -> np.ndarray:
    """Azimuthal velocity v_phi(r), shape of ``r`` (continuous, peak 1 at r = 0.2)."""
    r = np.asarray(r, dtype=float)
    return np.where(r < R_INNER, 5.0 * r, np.where(r < R_OUTER, 2.0 - 5.0 * r, 0.0))


def pressure(r, rho0: float = 1.0, P0: float = 5.0) -> np.ndarray:
    """Pressure P(r) balancing the rotation, P(0) = ``P0``, shape of ``r``."""
    r = np.asarray(r, dtype=float)
    rs = np.maximum(r, R_INNER)  # keeps log() finite where the branch is not taken
    inner = 12.5 * r**2
    middle = 4.0 + 12.5 * r**2 - 20.0 * r + 4.0 * np.log(rs / R_INNER)
    outer = -2.0 + 4.0 * np.log(2.0)
    return P0 + rho0 * np.where(r < R_INNER, inner, np.where(r < R_OUTER, middle, outer))


def fields(x, centre=(0.5, 0.5), rho0: float = 1.0, P0: float = 5.0, box=None):
    """Exact velocity and pressure at positions ``x``.

    Parameters
    ----------
    x : array_like, shape (n, 2)
        Positions.
    centre : array_like, shape (2,)
        Vortex centre.
    box : array_like, shape (2,), optional
        Periodic box lengths; distances to the centre then use the minimum image.

    Returns
    -------
    v : ndarray, shape (n, 2)
        Cartesian velocity v_phi(r) (-sin phi, cos phi).
    P : ndarray, shape (n,)
        Pressure.
    """
    d = np.asarray(x, dtype=float) - np.asarray(centre, dtype=float)
    if box is not None:
        b = np.asarray(box, dtype=float)
        d -= b * np.round(d / b)
    r = np.hypot(d[:, 0], d[:, 1])
    vp = v_phi(r)
    safe = np.where(r > 0.0, r, 1.0)
    v = np.column_stack([-vp * d[:, 1] / safe, vp * d[:, 0] / safe])
    return v, pressure(r, rho0, P0)
