"""Pressure-equilibrium square (Saitoh & Makino 2013, ApJ 768, 44, section 4.2).

A dense square (rho = rho_in, side ``side``) in a light periodic medium
(rho_out), one uniform pressure, at rest. It is static: v = 0 and P = P0
everywhere at all times, and the square keeps its shape. The only answer
needed is the geometry, shared by the set-up and the ``escaped`` metric.
"""

from __future__ import annotations

import numpy as np

__all__ = ["SAITOH_MAKINO", "inside", "density"]

SAITOH_MAKINO = {"rho_in": 4.0, "rho_out": 1.0, "P0": 2.5, "side": 0.5,
                 "centre": (0.5, 0.5), "box": (1.0, 1.0), "gamma": 5.0 / 3.0}
"""The scene's numbers (issue #15's scene notes)."""


def inside(x, side: float = 0.5, centre=(0.5, 0.5), box=(1.0, 1.0), margin: float = 0.0) -> np.ndarray:
    """True where the (periodic, minimum-image) point lies in the square grown by ``margin``.

    Parameters
    ----------
    x : array_like, shape (n, 2)
    margin : float
        Added to the half-side on every face (negative shrinks it).
    """
    d = np.asarray(x, dtype=float) - np.asarray(centre, dtype=float)
    b = np.asarray(box, dtype=float)
    d -= b * np.round(d / b)
    return np.all(np.abs(d) < 0.5 * side + margin, axis=1)


def density(x, rho_in: float = 4.0, rho_out: float = 1.0, side: float = 0.5,
            centre=(0.5, 0.5), box=(1.0, 1.0)) -> np.ndarray:
    """The exact (initial and final) density at positions ``x``, shape (n,)."""
    return np.where(inside(x, side, centre, box), rho_in, rho_out)
