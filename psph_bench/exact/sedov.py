"""Sedov--Taylor point blast in a cold uniform gas: the self-similar solution.

A point energy E released at t = 0 in gas of density rho0 and zero pressure
drives a strong shock to

    r_s(t) = xi0 (E t^2 / rho0)^(1 / (d + 2)),    xi0 = alpha^(-1 / (d + 2)),

d = 1, 2, 3 (planar, cylindrical, spherical). Behind it the flow is
self-similar in lambda = r / r_s (Sedov 1959, *Similarity and Dimensional
Methods in Mechanics*, ch. IV; Kamm & Timmes 2007, LA-UR-07-2849, give the
same solution in closed parametric form). Here it is computed the suite's
own way: with u = r_s' F(lambda) lambda, rho = rho0 g(lambda),
P = rho0 r_s'^2 h(lambda), the Euler equations (mass, momentum, entropy)
become three ODEs in x = ln lambda,

    F_x + (F - 1) G_x = -d F
    (F - 1) F_x + Z H_x = -a F - (F - 1) F
    (F - 1) (H_x - gamma G_x) = -2 a

with G = ln g, H = ln h, Z = h / (g lambda^2), a = (delta - 1) / delta and
delta = 2 / (d + 2) (r_s' = delta r_s / t). They are integrated inwards
from the strong-shock (Rankine--Hugoniot) state at lambda = 1,

    F = 2 / (gamma + 1),  g = (gamma + 1) / (gamma - 1),  h = 2 / (gamma + 1),

to lambda_c = 1e-3 with an 8th-order Runge--Kutta method (rtol 1e-12). The
centre is a fixed point, F -> 1/gamma, g ~ lambda^(d/(gamma-1)), h -> const,
which repels an inward integration (round-off grows there like a negative
power of lambda), so inside lambda_c the profile continues as that power
law from its values at lambda_c (F has converged to 1e-6 well before). The
energy integral is carried along as a fourth component (plus the
closed-form tail below lambda_c),

    1 = alpha^(-1) delta^2 sigma_d I,   I = int_0^1 (g f^2 / 2 + h / (gamma - 1)) lambda^(d-1) dlambda,

f = F lambda, sigma_d = 2, 2 pi, 4 pi. So alpha = delta^2 sigma_d I and
E = alpha rho0 r_s^(d+2) / t^2. Planar (d = 1) E is the energy of the whole
slab, both sides of the plane (sigma_1 = 2); Kamm & Timmes quote the one-
sided alpha, half of ours. Published values (Kamm & Timmes 2007, table 3,
gamma = 1.4): alpha = 0.5385 (planar, one-sided), 0.9840 (cylindrical),
0.8511 (spherical); xi0 = 1.15379 for gamma = 5/3 cylindrical (SWIFT's
SedovBlast_2D), 1.1517 spherical.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from scipy.integrate import solve_ivp

__all__ = ["SedovSolution", "solve", "similarity_profiles"]

_X_C = math.log(1e-3)
_SIGMA = {1: 2.0, 2: 2.0 * math.pi, 3: 4.0 * math.pi}


def _rhs(x, y, dim, gamma, a):
    F, G, H, _ = y
    lam = math.exp(x)
    # 1/Z (-> 0 at the centre, where g -> 0) keeps every term finite.
    Zi = math.exp(G - H) * lam * lam
    w = F - 1.0
    G_x = ((-a * F + (dim - 1) * F * w) * Zi + 2.0 * a / w) / (gamma - w * w * Zi)
    F_x = -dim * F - w * G_x
    H_x = gamma * G_x - 2.0 * a / w
    f = F * lam
    q = (0.5 * math.exp(G) * f * f + math.exp(H) / (gamma - 1.0)) * lam**dim
    return [F_x, G_x, H_x, -q]


@lru_cache(maxsize=32)
def similarity_profiles(dim: int, gamma: float):
    """Integrate the similarity ODEs once per (dim, gamma).

    Returns
    -------
    alpha : float
        Energy constant, E = alpha rho0 r_s^(d+2) / t^2.
    sol : scipy OdeSolution
        Dense output of (F, ln g, ln h, J) in x = ln lambda on [ln 1e-3, 0].
    """
    if dim not in _SIGMA:
        raise ValueError(f"dim must be 1, 2 or 3, got {dim}")
    if not 1.0 < gamma:
        raise ValueError(f"gamma must exceed 1, got {gamma}")
    delta = 2.0 / (dim + 2.0)
    a = (delta - 1.0) / delta
    y0 = [2.0 / (gamma + 1.0), math.log((gamma + 1.0) / (gamma - 1.0)),
          math.log(2.0 / (gamma + 1.0)), 0.0]
    s = solve_ivp(_rhs, (0.0, _X_C), y0, args=(dim, gamma, a), method="DOP853",
                  rtol=1e-12, atol=1e-14, dense_output=True)
    if s.status != 0:  # pragma: no cover - the standard family integrates cleanly
        raise RuntimeError(f"Sedov similarity integration failed: {s.message}")
    lam_c = math.exp(_X_C)
    tail = math.exp(s.y[2, -1]) / (gamma - 1.0) * lam_c**dim / dim  # kinetic part ~ g -> 0
    alpha = delta**2 * _SIGMA[dim] * (s.y[3, -1] + tail)
    return alpha, s.sol


@dataclass(frozen=True)
class SedovSolution:
    """The blast of energy ``E`` in density ``rho0`` (gamma, dim); call :meth:`profile`."""

    dim: int
    gamma: float
    E: float = 1.0
    rho0: float = 1.0
    alpha: float = field(init=False)

    def __post_init__(self):
        object.__setattr__(self, "alpha", similarity_profiles(self.dim, float(self.gamma))[0])

    @property
    def xi0(self) -> float:
        """r_s = xi0 (E t^2 / rho0)^(1/(d+2))."""
        return self.alpha ** (-1.0 / (self.dim + 2.0))

    def shock_radius(self, t: float) -> float:
        return self.xi0 * (self.E * t * t / self.rho0) ** (1.0 / (self.dim + 2.0))

    def shock_speed(self, t: float) -> float:
        return 2.0 / (self.dim + 2.0) * self.shock_radius(t) / t

    def post_shock(self, t: float) -> dict:
        """Immediately behind the shock: rho, v, P (strong-shock jump)."""
        g = self.gamma
        D = self.shock_speed(t)
        return {"rho": self.rho0 * (g + 1.0) / (g - 1.0), "v": 2.0 * D / (g + 1.0),
                "P": 2.0 * self.rho0 * D * D / (g + 1.0)}

    def profile(self, r, t: float):
        """Exact rho, radial v and P at radii ``r`` (shape of ``r``), time t > 0.

        Outside the shock the gas is undisturbed (rho0, 0, 0); inside
        lambda_c = 1e-3 the centre's power law continues (module docstring).
        """
        r = np.abs(np.asarray(r, dtype=float))
        rs, D = self.shock_radius(t), self.shock_speed(t)
        lam = r / rs
        inside = lam < 1.0
        with np.errstate(divide="ignore"):
            x = np.log(np.minimum(lam, 1.0)).ravel()
        _, sol = similarity_profiles(self.dim, float(self.gamma))
        F, G, H, _ = sol(np.maximum(x, _X_C))
        core = x < _X_C
        G = np.where(core, G + self.dim / (self.gamma - 1.0) * (x - _X_C), G)
        F, G, H = (q.reshape(r.shape) for q in (F, G, H))
        rho = np.where(inside, self.rho0 * np.exp(G), self.rho0)
        v = np.where(inside, D * F * lam, 0.0)
        P = np.where(inside, self.rho0 * D * D * np.exp(H), 0.0)
        return rho, v, P


def solve(dim: int, gamma: float, E: float = 1.0, rho0: float = 1.0) -> SedovSolution:
    """The Sedov--Taylor solution (see the module docstring)."""
    return SedovSolution(dim=int(dim), gamma=float(gamma), E=float(E), rho0=float(rho0))
