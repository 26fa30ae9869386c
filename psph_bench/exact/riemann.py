"""Exact ideal-gas Riemann solver and compiled per-pair Riemann solvers.

The exact solution follows Toro, *Riemann Solvers and Numerical Methods for
Fluid Dynamics* (3rd ed.), chapter 4: the pressure function f_K (eqs. 4.6-4.8),
a Newton iteration for p* started from Toro's adaptive PVRS / two-rarefaction /
two-shock guess (section 4.3.2 and 9.5.1; the two-rarefaction value is
returned as it is when both waves are rarefactions, where it is exact,
eq. 4.46), the star velocity (eq. 4.9), the
star densities (eqs. 4.50, 4.53, 4.57, 4.60) and the self-similar sampling of
the rarefaction fans (eqs. 4.56, 4.63).

The same compiled ``pressure_function`` and ``star_pu`` serve two callers:

* :func:`solve` builds the reference solution of a shock-tube case
  (:class:`RiemannSolution`), sampled by ``x/t`` for the metrics;
* GSPH's compiled pair loop calls :func:`star_pu` (or :func:`hllc_pu`, the
  HLLC star state of Toro ch. 10 with Batten et al. 1997 wave speeds) once per
  pair; both take only scalars, allocate nothing and never raise. Under the
  linear equation of state P = c0^2 (rho - rho0) it calls
  :func:`star_isothermal` instead: P + c0^2 rho0 = c0^2 rho is an isothermal
  gas, whose exact Riemann problem has the same waves as the ideal gas's
  with the isothermal shock and rarefaction relations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = [
    "NoConvergence",
    "VacuumError",
    "Wave",
    "RiemannSolution",
    "pressure_function",
    "star_pu",
    "hllc_pu",
    "star_isothermal",
    "solve",
    "exact_json",
]


class VacuumError(ValueError):
    """The Riemann problem generates vacuum (the pressure positivity condition fails)."""


class NoConvergence(RuntimeError):
    """The star-state iteration did not converge (gamma -> 1, velocities near
    the float range): no exact solution to score against."""


# --------------------------------------------------------------------------------------
# Compiled kernels (scalars in, scalars out; no allocation, no exceptions)
# --------------------------------------------------------------------------------------


@njit(cache=True)
def pressure_function(p, rho_k, p_k, c_k, gamma):
    """Toro's pressure function f_K(p) and its derivative (eqs. 4.6-4.8, 4.37).

    Parameters
    ----------
    p : float
        Trial star pressure (> 0).
    rho_k, p_k, c_k : float
        Density, pressure and sound speed of the undisturbed state K (left or right).
    gamma : float
        Ratio of specific heats.

    Returns
    -------
    f, df : float
        f_K(p) (velocity change across the K wave) and df_K/dp.
    """
    # The one implementation is _wave (star_pu calls it with the constants
    # formed once per solve); here they are formed per call.
    gp = 1.0 / (gamma + 1.0)
    return _wave(p, p_k, c_k, 2.0 * gp / rho_k, (gamma - 1.0) * gp * p_k, 1.0 / p_k,
                 1.0 / (rho_k * c_k), (gamma - 1.0) / (2.0 * gamma), 2.0 / (gamma - 1.0))


#: Below this |p/p_K - 1| the rarefaction's (p/p_K)^z - 1 is summed as a
#: binomial series (_pow1m) instead of calling pow: in a smooth flow nearly
#: every GSPH pair's states are that close, and pow was a third of the pair's
#: Riemann solve.
_SERIES_X = 1e-2


@njit(cache=True, inline="always")
def _pow1m(x, z):
    """(1 + x)^z - 1 for |x| < _SERIES_X, by its binomial series to x^8.

    The first term left out is C(z, 9) x^9, below 1e-18 |x| for 0 < z < 1,
    so the sum is pow's value to round-off, and it keeps the digits that
    rz - 1 loses to cancellation.
    """
    t = z * x
    s = t
    t *= (z - 1.0) * 0.5 * x
    s += t
    t *= (z - 2.0) * (1.0 / 3.0) * x
    s += t
    t *= (z - 3.0) * 0.25 * x
    s += t
    t *= (z - 4.0) * 0.2 * x
    s += t
    t *= (z - 5.0) * (1.0 / 6.0) * x
    s += t
    t *= (z - 6.0) * (1.0 / 7.0) * x
    s += t
    t *= (z - 7.0) * 0.125 * x
    return s + t


@njit(cache=True, inline="always")
def _wave(p, p_k, c_k, A_k, B_k, ipk, irc, z, g2):
    """pressure_function with the state's constants formed once per solve
    (A_k = 2/((gamma+1) rho_k), B_k = (gamma-1)/(gamma+1) p_k, ipk = 1/p_k,
    irc = 1/(rho_k c_k), z = (gamma-1)/(2 gamma), g2 = 2/(gamma-1)): one
    division per evaluation instead of three to five. The same function of
    p to round-off; star_pu evaluates it four times per pair in GSPH, where
    the divisions were most of a solve's 110 ns.
    """
    if p > p_k:
        t = 1.0 / (B_k + p)
        q = math.sqrt(A_k * t)
        return (p - p_k) * q, q * (1.0 - 0.5 * (p - p_k) * t)
    x = (p - p_k) * ipk
    if abs(x) < _SERIES_X:
        rz1 = _pow1m(x, z)
        rz = 1.0 + rz1
    else:
        rz = (p * ipk) ** z
        rz1 = rz - 1.0
    return g2 * c_k * rz1, rz * irc / (1.0 + x)


@njit(cache=True, inline="always")
def _two_rarefaction(pmin, pmax, cmin, cmax, du, gamma, z):
    """Toro's two-rarefaction pressure (eq. 4.46) and the waves' velocity jumps.

    Written about the lower pressure: with w = (pmin/pmax)^z - 1 and
    1 + y = (p_TR/pmin)^z = (cmin + cmax - (gamma-1) du/2) / (cmin + cmax (1 + w)),
    p_TR = pmin (1 + y)^(1/z), and the rarefactions' jumps f_K = 2 c_K/(gamma-1)
    ((p_TR/p_K)^z - 1) are g2 cmin y and g2 cmax (y + w + y w): no pow for
    them, and none at all near p_K, where (1 + x)^a - 1 is the binomial series
    (_pow1m; for the power 1/z only while 1/z <= 9, where the series' first
    omitted term is below 1e-18 |x|). In a smooth flow nearly half of GSPH's
    pairs take this guess, and its three pow calls were a third of a solve.

    Returns (p_TR, y, w); y <= 0 (p_TR <= pmin) is exactly the case of two
    rarefactions, where p_TR is the star pressure itself.
    """
    q = pmax / pmin - 1.0
    if q < _SERIES_X:
        w = _pow1m(-q / (1.0 + q), z)
    else:
        w = (pmin / pmax) ** z - 1.0
    y = (cmin + cmax - 0.5 * (gamma - 1.0) * du) / (cmin + cmax * (1.0 + w)) - 1.0
    iz = 1.0 / z
    if abs(y) < _SERIES_X and iz <= 9.0:
        return pmin * (1.0 + _pow1m(y, iz)), y, w
    return pmin * (1.0 + y) ** iz, y, w


@njit(cache=True, inline="always")
def star_pu(rhoL, uL, pL, rhoR, uR, pR, gamma, tol, max_iter):
    """Star pressure and velocity of the exact ideal-gas Riemann problem.

    When both waves are rarefactions the two-rarefaction value is the exact
    solution (Toro eq. 4.46): it is returned with its star velocity, without
    iterating. Otherwise a Newton iteration on f_L(p) + f_R(p) + (u_R - u_L)
    = 0 starts from Toro's adaptive guess (section 9.5.1: PVRS, else the
    two-rarefaction, else the two-shock approximation), safeguarded by a
    bracket (f is increasing and concave, f(0) < 0 when no vacuum forms), so
    every iterate stays positive and finite.

    Parameters
    ----------
    rhoL, uL, pL, rhoR, uR, pR : float
        Left and right states (density, normal velocity, pressure).
    gamma : float
        Ratio of specific heats.
    tol : float
        Relative change of p between iterates at which to stop.
    max_iter : int
        Iteration cap (GSPH uses 20).

    Returns
    -------
    p_star, u_star : float
        On vacuum generation (or a non-positive density or pressure) the
        function returns ``p_star = 0`` and ``u_star = (uL + uR)/2`` instead of
        raising.
    """
    if not (rhoL > 0.0 and pL > 0.0 and rhoR > 0.0 and pR > 0.0):
        return 0.0, 0.5 * (uL + uR)
    cL = math.sqrt(gamma * pL / rhoL)
    cR = math.sqrt(gamma * pR / rhoR)
    du = uR - uL
    g2 = 2.0 / (gamma - 1.0)
    if g2 * (cL + cR) <= du:
        return 0.0, 0.5 * (uL + uR)
    um = 0.5 * (uL + uR)
    # The waves' constants, formed once per solve (_wave); the two-shock
    # guess uses A_K and B_K too.
    gp = 1.0 / (gamma + 1.0)
    AL = 2.0 * gp / rhoL
    AR = 2.0 * gp / rhoR
    BL = (gamma - 1.0) * gp * pL
    BR = (gamma - 1.0) * gp * pR
    z = (gamma - 1.0) / (2.0 * gamma)
    ppv = max(0.5 * (pL + pR) - 0.125 * du * (rhoL + rhoR) * (cL + cR), 0.0)
    left_low = pL < pR
    pmin, pmax = (pL, pR) if left_low else (pR, pL)
    p_tr = 0.0
    if ppv < pmax:
        # Two rarefactions need u_R > u_L, hence ppv < pmax: only these pairs
        # can be two rarefactions, and for them the closed form is p* itself.
        cmin, cmax = (cL, cR) if left_low else (cR, cL)
        p_tr, y, w = _two_rarefaction(pmin, pmax, cmin, cmax, du, gamma, z)
        if y <= 0.0:  # p* <= pmin: u* = um + (f_R - f_L)/2 at p*
            fmin = g2 * cmin * y
            fmax = g2 * cmax * (y + w + y * w)
            return p_tr, um + (0.5 * (fmax - fmin) if left_low else 0.5 * (fmin - fmax))
    # Toro's adaptive choice of the Newton start
    if pmax <= 2.0 * pmin and pmin <= ppv <= pmax:
        p = ppv
    elif ppv < pmin:
        p = p_tr
    else:  # two-shock: Toro's g_K(ppv) is _wave's q at ppv
        qL = math.sqrt(AL / (BL + ppv))
        qR = math.sqrt(AR / (BR + ppv))
        p = (qL * pL + qR * pR - du) / (qL + qR)
    if not (p > 0.0) or not math.isfinite(p):
        p = 0.5 * min(pL, pR)
    # The rest of _wave's constants: only an iterated pair needs them.
    ipL = 1.0 / pL
    ipR = 1.0 / pR
    ircL = 1.0 / (rhoL * cL)
    ircR = 1.0 / (rhoR * cR)
    lo = 0.0  # f(lo) < 0
    hi = math.inf  # f(hi) > 0
    for _ in range(max_iter):
        fL, dfL = _wave(p, pL, cL, AL, BL, ipL, ircL, z, g2)
        fR, dfR = _wave(p, pR, cR, AR, BR, ipR, ircR, z, g2)
        f = fL + fR + du
        if f == 0.0:
            return p, um + 0.5 * (fR - fL)
        if f < 0.0:
            lo = p
        else:
            hi = p
        p_new = p - f / (dfL + dfR)
        if not (lo < p_new < hi) and not (p_new > 0.0 and abs(p_new - p) < 0.5 * tol * (p_new + p)):
            # Newton left the bracket (overshoot below zero from above the root)
            p_new = 0.5 * (lo + hi) if hi < math.inf else 2.0 * p
        change = 2.0 * abs(p_new - p) / (p_new + p)
        if change < tol:
            # u* at p_new from this iterate's f and f' (error O((p_new - p)^2),
            # below tol^2 p^2): saves the two pressure functions of a final pass.
            dp = p_new - p
            return p_new, um + 0.5 * ((fR + dfR * dp) - (fL + dfL * dp))
        p = p_new
    fL, _ = _wave(p, pL, cL, AL, BL, ipL, ircL, z, g2)
    fR, _ = _wave(p, pR, cR, AR, BR, ipR, ircR, z, g2)
    return p, um + 0.5 * (fR - fL)


@njit(cache=True)
def _isothermal_wave(rho, rho_k, c):
    """u-jump f_K and df_K/d(ln rho) of the isothermal wave from rho_k to rho.

    Shock (rho > rho_k): f = c (rho - rho_k)/sqrt(rho rho_k) = 2 c sinh(y/2),
    y = ln(rho/rho_k); rarefaction: f = c y. Increasing and convex in y.
    """
    y = math.log(rho / rho_k)
    if y > 0.0:
        return 2.0 * c * math.sinh(0.5 * y), c * math.cosh(0.5 * y)
    return c * y, c


@njit(cache=True)
def star_isothermal(rhoL, uL, rhoR, uR, c, tol, max_iter):
    """Star density and velocity of the exact isothermal Riemann problem (sound speed c).

    Solves f_L(rho*) + f_R(rho*) + (u_R - u_L) = 0 by Newton in ln rho*, from
    the two-rarefaction solution rho* = sqrt(rho_L rho_R) e^{(u_L - u_R)/(2c)}
    (exact when both waves are rarefactions). In y = ln rho the function is
    increasing and convex, so after the first step every Newton iterate lies
    above the root and the iteration decreases monotonically to it; no vacuum
    forms. ``tol`` is the change of ln rho* at which to stop. A non-positive
    density gives (rho* = 0, mean u) instead of raising.

    Returns
    -------
    rho_star, u_star : float
    """
    if not (rhoL > 0.0 and rhoR > 0.0 and c > 0.0):
        return 0.0, 0.5 * (uL + uR)
    du = uR - uL
    y = 0.5 * (math.log(rhoL) + math.log(rhoR)) - 0.5 * du / c
    fL, dfL = _isothermal_wave(math.exp(y), rhoL, c)
    fR, dfR = _isothermal_wave(math.exp(y), rhoR, c)
    for _ in range(max_iter):
        g = fL + fR + du
        dy = -g / (dfL + dfR)
        y += dy
        fL, dfL = _isothermal_wave(math.exp(y), rhoL, c)
        fR, dfR = _isothermal_wave(math.exp(y), rhoR, c)
        if abs(dy) < tol:
            break
    return math.exp(y), 0.5 * (uL + uR) + 0.5 * (fR - fL)


@njit(cache=True)
def hllc_pu(rhoL, uL, pL, rhoR, uR, pR, gamma):
    """Star pressure and velocity of the HLLC approximate Riemann solver.

    Toro ch. 10 (eqs. 10.37, 10.42) with the Batten et al. (1997) wave-speed
    estimates S_L = min(u_L - c_L, u~ - c~), S_R = max(u_R + c_R, u~ + c~) from
    Roe averages. The star velocity is the contact speed S*; the star pressure
    p* = p_L + rho_L (S_L - u_L)(S* - u_L) is clipped at zero (it can go
    negative in strong rarefactions). Non-positive inputs give (0, mean u).

    Returns
    -------
    p_star, u_star : float
    """
    if not (rhoL > 0.0 and pL > 0.0 and rhoR > 0.0 and pR > 0.0):
        return 0.0, 0.5 * (uL + uR)
    cL = math.sqrt(gamma * pL / rhoL)
    cR = math.sqrt(gamma * pR / rhoR)
    sqL = math.sqrt(rhoL)
    sqR = math.sqrt(rhoR)
    HL = gamma / (gamma - 1.0) * pL / rhoL + 0.5 * uL * uL
    HR = gamma / (gamma - 1.0) * pR / rhoR + 0.5 * uR * uR
    u_roe = (sqL * uL + sqR * uR) / (sqL + sqR)
    H_roe = (sqL * HL + sqR * HR) / (sqL + sqR)
    c2 = (gamma - 1.0) * (H_roe - 0.5 * u_roe * u_roe)
    c_roe = math.sqrt(c2) if c2 > 0.0 else 0.0
    SL = min(uL - cL, u_roe - c_roe)
    SR = max(uR + cR, u_roe + c_roe)
    mL = rhoL * (SL - uL)
    mR = rhoR * (SR - uR)
    denom = mL - mR
    if denom == 0.0:
        return 0.5 * (pL + pR), 0.5 * (uL + uR)
    s_star = (pR - pL + mL * uL - mR * uR) / denom
    p_star = pL + mL * (s_star - uL)
    if p_star < 0.0:
        p_star = 0.0
    return p_star, s_star


# --------------------------------------------------------------------------------------
# Reference solution
# --------------------------------------------------------------------------------------


@dataclass
class Wave:
    """One wave of the exact solution.

    ``speed_head`` is the front of a rarefaction (moving into the undisturbed
    gas), ``speed_tail`` its back (next to the star region); for a shock or the
    contact both equal the wave speed.
    """

    kind: str  # "rarefaction" | "shock" | "contact"
    side: str  # "left" | "right" | "contact"
    speed_head: float
    speed_tail: float


class RiemannSolution:
    """Exact solution of one ideal-gas Riemann problem (built by :func:`solve`).

    Attributes
    ----------
    gamma : float
    left, right : tuple of float
        Undisturbed states (rho, u, p).
    p_star, u_star : float
        Star-region pressure and velocity.
    rho_star_left, rho_star_right : float
        Densities left and right of the contact.
    waves : list of Wave
        Left wave, contact, right wave (ordered by x).
    """

    def __init__(
        self,
        gamma: float,
        left: tuple[float, float, float],
        right: tuple[float, float, float],
        p_star: float,
        u_star: float,
    ) -> None:
        self.gamma = float(gamma)
        self.left = tuple(float(v) for v in left)
        self.right = tuple(float(v) for v in right)
        self.p_star = float(p_star)
        self.u_star = float(u_star)
        g = self.gamma
        rhoL, uL, pL = self.left
        rhoR, uR, pR = self.right
        self.c_left = math.sqrt(g * pL / rhoL)
        self.c_right = math.sqrt(g * pR / rhoR)
        g6 = (g - 1.0) / (g + 1.0)
        waves = []
        # left wave
        if self.p_star > pL:
            q = self.p_star / pL
            self.rho_star_left = rhoL * (q + g6) / (g6 * q + 1.0)
            s = uL - self.c_left * math.sqrt((g + 1.0) / (2.0 * g) * q + (g - 1.0) / (2.0 * g))
            waves.append(Wave("shock", "left", s, s))
        else:
            self.rho_star_left = rhoL * (self.p_star / pL) ** (1.0 / g)
            c_star = self.c_left * (self.p_star / pL) ** ((g - 1.0) / (2.0 * g))
            waves.append(Wave("rarefaction", "left", uL - self.c_left, self.u_star - c_star))
        waves.append(Wave("contact", "contact", self.u_star, self.u_star))
        # right wave
        if self.p_star > pR:
            q = self.p_star / pR
            self.rho_star_right = rhoR * (q + g6) / (g6 * q + 1.0)
            s = uR + self.c_right * math.sqrt((g + 1.0) / (2.0 * g) * q + (g - 1.0) / (2.0 * g))
            waves.append(Wave("shock", "right", s, s))
        else:
            self.rho_star_right = rhoR * (self.p_star / pR) ** (1.0 / g)
            c_star = self.c_right * (self.p_star / pR) ** ((g - 1.0) / (2.0 * g))
            waves.append(Wave("rarefaction", "right", uR + self.c_right, self.u_star + c_star))
        self.waves: list[Wave] = waves

    def __repr__(self) -> str:
        kinds = ", ".join(f"{w.side} {w.kind}" for w in self.waves)
        return (
            f"RiemannSolution(gamma={self.gamma}, left={self.left}, right={self.right}, "
            f"p_star={self.p_star:.6g}, u_star={self.u_star:.6g}, waves=[{kinds}])"
        )

    @property
    def pattern(self) -> tuple[str, str]:
        """Kinds of the (left, right) non-linear waves, e.g. ("rarefaction", "shock")."""
        return self.waves[0].kind, self.waves[2].kind

    def sample(
        self, x: np.ndarray | float, t: float, x0: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Sample the solution at positions x and time t (Toro section 4.5).

        Parameters
        ----------
        x : array_like, shape (n,)
            Positions.
        t : float
            Time since the discontinuity at ``x0`` was released (t > 0; t = 0
            returns the initial condition).
        x0 : float
            Initial position of the discontinuity.

        Returns
        -------
        rho, u, p, e : ndarray, shape (n,)
            Density, velocity, pressure, specific internal energy p/((gamma-1) rho).
        """
        x = np.asarray(x, dtype=float)
        g = self.gamma
        rhoL, uL, pL = self.left
        rhoR, uR, pR = self.right
        cL, cR = self.c_left, self.c_right
        rho = np.empty_like(x)
        u = np.empty_like(x)
        p = np.empty_like(x)
        if t <= 0.0:
            left = x < x0
            rho[:] = np.where(left, rhoL, rhoR)
            u[:] = np.where(left, uL, uR)
            p[:] = np.where(left, pL, pR)
            return rho, u, p, p / ((g - 1.0) * rho)
        s = (x - x0) / t
        wl, _, wr = self.waves
        on_left = s <= self.u_star

        # left of the contact: undisturbed left, fan, or star-left
        if wl.kind == "shock":
            undist = on_left & (s < wl.speed_head)
            fan = np.zeros_like(on_left)
        else:
            undist = on_left & (s < wl.speed_head)
            fan = on_left & (s >= wl.speed_head) & (s < wl.speed_tail)
        star = on_left & ~undist & ~fan
        rho[undist], u[undist], p[undist] = rhoL, uL, pL
        rho[star], u[star], p[star] = self.rho_star_left, self.u_star, self.p_star
        if fan.any():
            sf = s[fan]
            base = 2.0 / (g + 1.0) + (g - 1.0) / ((g + 1.0) * cL) * (uL - sf)
            rho[fan] = rhoL * base ** (2.0 / (g - 1.0))
            u[fan] = 2.0 / (g + 1.0) * (cL + 0.5 * (g - 1.0) * uL + sf)
            p[fan] = pL * base ** (2.0 * g / (g - 1.0))

        # right of the contact
        on_right = ~on_left
        if wr.kind == "shock":
            undist = on_right & (s > wr.speed_head)
            fan = np.zeros_like(on_right)
        else:
            undist = on_right & (s > wr.speed_head)
            fan = on_right & (s <= wr.speed_head) & (s > wr.speed_tail)
        star = on_right & ~undist & ~fan
        rho[undist], u[undist], p[undist] = rhoR, uR, pR
        rho[star], u[star], p[star] = self.rho_star_right, self.u_star, self.p_star
        if fan.any():
            sf = s[fan]
            base = 2.0 / (g + 1.0) - (g - 1.0) / ((g + 1.0) * cR) * (uR - sf)
            rho[fan] = rhoR * base ** (2.0 / (g - 1.0))
            u[fan] = 2.0 / (g + 1.0) * (-cR + 0.5 * (g - 1.0) * uR + sf)
            p[fan] = pR * base ** (2.0 * g / (g - 1.0))

        e = p / ((g - 1.0) * rho)
        return rho, u, p, e

    def wave_positions(self, t: float, x0: float = 0.0) -> list[dict]:
        """Absolute wave positions at time t, ordered by x.

        Returns
        -------
        list of dict
            ``{"kind", "side", "x_head", "x_tail"}`` per wave; head is the
            front of a rarefaction (in the undisturbed gas), head == tail for a
            shock or the contact.
        """
        return [
            {
                "kind": w.kind,
                "side": w.side,
                "x_head": float(x0 + w.speed_head * t),
                "x_tail": float(x0 + w.speed_tail * t),
            }
            for w in self.waves
        ]


def _check_state(name: str, state) -> tuple[float, float, float]:
    try:
        rho, u, p = (float(v) for v in state)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} state must be (rho, u, p), got {state!r}") from exc
    if not (rho > 0.0 and p > 0.0 and math.isfinite(rho * u * p)):
        raise ValueError(
            f"{name} state must have finite, positive density and pressure, got "
            f"rho={rho}, u={u}, p={p}"
        )
    return rho, u, p


def solve(left, right, gamma: float, tol: float = 1e-12) -> RiemannSolution:
    """Solve the ideal-gas Riemann problem exactly.

    Parameters
    ----------
    left, right : tuple of float
        Undisturbed states (rho, u, p) left and right of the discontinuity.
    gamma : float
        Ratio of specific heats (> 1).
    tol : float
        Relative tolerance of the Newton iteration on p*.

    Returns
    -------
    RiemannSolution

    Raises
    ------
    VacuumError
        If the pressure positivity condition (2/(gamma-1)) (c_L + c_R) > u_R - u_L
        fails (the waves leave a vacuum between them).
    ValueError
        If a state has a non-positive density or pressure, or gamma <= 1.
    """
    if not gamma > 1.0:
        raise ValueError(f"gamma must be > 1, got {gamma}")
    rhoL, uL, pL = _check_state("left", left)
    rhoR, uR, pR = _check_state("right", right)
    cL = math.sqrt(gamma * pL / rhoL)
    cR = math.sqrt(gamma * pR / rhoR)
    crit = 2.0 / (gamma - 1.0) * (cL + cR)
    du = uR - uL
    if crit <= du:
        raise VacuumError(
            "the Riemann problem generates vacuum: the pressure positivity condition "
            f"(2/(gamma-1))(cL+cR) > uR-uL fails, (2/(gamma-1))(cL+cR) = {crit:.6g} "
            f"<= uR-uL = {du:.6g} (gamma={gamma}, cL={cL:.6g}, cR={cR:.6g})"
        )
    p_star, u_star = star_pu(rhoL, uL, pL, rhoR, uR, pR, float(gamma), float(tol), 200)
    # converged check: the residual of the pressure equation, relative to the velocity scale
    fL, _ = pressure_function(p_star, rhoL, pL, cL, gamma)
    fR, _ = pressure_function(p_star, rhoR, pR, cR, gamma)
    resid = abs(fL + fR + du)
    scale = cL + cR + abs(uL) + abs(uR)
    if not (p_star > 0.0 and math.isfinite(u_star)) or resid > max(1e-8, 10.0 * tol) * scale:
        raise NoConvergence(
            f"exact Riemann solver did not converge: p*={p_star}, residual {resid:.3g}"
        )
    return RiemannSolution(gamma, (rhoL, uL, pL), (rhoR, uR, pR), p_star, u_star)


def exact_json(sol: RiemannSolution, t: float, x0: float, domain, points: int) -> dict:
    """JSON-ready description of the exact solution at time t (``psph exact --json``).

    Parameters
    ----------
    sol : RiemannSolution
    t : float
        Time.
    x0 : float
        Initial discontinuity position.
    domain : (float, float)
        Profile range [lo, hi], both ends included.
    points : int
        Number of evenly spaced profile points.

    Returns
    -------
    dict
        Keys ``gamma, t, p_star, u_star, rho_star_left, rho_star_right, waves,
        x, rho, u, p``; ``waves`` is ordered by x, each ``{"kind", "x_head",
        "x_tail"}``; profiles are lists of floats.
    """
    lo, hi = float(domain[0]), float(domain[1])
    x = np.linspace(lo, hi, int(points))
    rho, u, p, _ = sol.sample(x, t, x0)
    return {
        "gamma": sol.gamma,
        "t": float(t),
        "p_star": sol.p_star,
        "u_star": sol.u_star,
        "rho_star_left": float(sol.rho_star_left),
        "rho_star_right": float(sol.rho_star_right),
        "waves": [
            {"kind": w["kind"], "x_head": w["x_head"], "x_tail": w["x_tail"]}
            for w in sol.wave_positions(t, x0)
        ],
        "x": x.tolist(),
        "rho": rho.tolist(),
        "u": u.tolist(),
        "p": p.tolist(),
    }
