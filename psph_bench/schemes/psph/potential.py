"""P-SPH's pair potential and force shape (paper eqs. 12-13) and the
calibration of the pressure coupling's amplitude A on the reference lattice.

Plain numpy at the Python level: Figure 1, the calibration and the tests read
these; the compiled loops (``loops.py``) carry their own scalar copies of f.
The equations and the suite's reading of them are in the package docstring
(``psph_bench.schemes.psph``) and docs/schemes.md, "P-SPH".
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from psph_bench.density import eta_for_neighbours
from psph_bench.errors import Infeasible
from psph_bench.kernels import LATTICE_DENSITY, dw_q, lattice, w_q

#: Prefactor of the paper's eq. 13, 5.25/(6 pi) (literal coupling).
LITERAL_PREFACTOR = 5.25 / (6.0 * math.pi)


# ----------------------------------------------------------------------------
# The potential and its force (Python level: Figure 1, calibration, tests).


def core_constants(eps: float, zeta: float) -> tuple[float, float, float]:
    """(a, b, B) = (0.9 eps, 0.85 eps, 7 pi^2/(2 zeta)): the hard core, the
    attraction's pole and its weight (eq. 12), in the units of eps."""
    return 0.9 * eps, 0.85 * eps, 3.5 * math.pi**2 / zeta


def phi(q, eps: float, zeta: float, sigma: float) -> np.ndarray:
    """The paper's eq. 12 in q units, phi(q) = 2/(q-0.9eps)^2 - 7pi^2/(2 zeta (q-0.85eps)) + 3pi^2 sigma.

    Parameters
    ----------
    q : array, r/H; eps : hard-core parameter in units of H; zeta, sigma : depth, tail.

    Returns
    -------
    array of the shape of q, NaN at and inside the hard core q <= 0.9 eps.
    """
    a, b, B = core_constants(eps, zeta)
    q = np.asarray(q, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = 2.0 / (q - a) ** 2 - B / (q - b) + 3.0 * math.pi**2 * sigma
    return np.where(q > a, out, np.nan)


def force_shape(q, eps: float, zeta: float) -> np.ndarray:
    """Eq. 13's shape f(q) = [4/(q-0.9eps)^3 - 7pi^2/(2 zeta (q-0.85eps)^2)] (1-q) (> 0 repels).

    NaN inside the hard core (q <= 0.9 eps), 0 for q >= 1.
    """
    a, b, B = core_constants(eps, zeta)
    q = np.asarray(q, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = (4.0 / (q - a) ** 3 - B / (q - b) ** 2) * (1.0 - q)
    return np.where(q > a, np.where(q < 1.0, out, 0.0), np.nan)


def force_shape_derivative(q, eps: float, zeta: float) -> np.ndarray:
    """df/dq (the stiffness criterion's ingredient); NaN in the core, 0 for q >= 1."""
    a, b, B = core_constants(eps, zeta)
    q = np.asarray(q, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = 4.0 / (q - a) ** 3 - B / (q - b) ** 2
        dg = -12.0 / (q - a) ** 4 + 2.0 * B / (q - b) ** 3
        out = dg * (1.0 - q) - g
    return np.where(q > a, np.where(q < 1.0, out, 0.0), np.nan)


def Phi(q, eps: float, zeta: float) -> np.ndarray:
    """The force's true potential Phi(q) = int_q^1 f(s) ds (closed form; Phi' = -f, Phi(1) = 0).

    By parts, Phi = (1-q) phi_0(q) - int_q^1 phi_0 with phi_0 = phi at sigma = 0:
    Phi = (1-q) phi_0(q) - 2/(q-a) + 2/(1-a) + B ln((1-b)/(q-b)).
    NaN inside the hard core, 0 for q >= 1.
    """
    a, b, B = core_constants(eps, zeta)
    q = np.asarray(q, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        phi0 = 2.0 / (q - a) ** 2 - B / (q - b)
        out = ((1.0 - q) * phi0 - 2.0 / (q - a) + 2.0 / (1.0 - a)
               + B * np.log((1.0 - b) / (q - b)))
    return np.where(q > a, np.where(q < 1.0, out, 0.0), np.nan)


def q0(eps: float, zeta: float) -> float:
    """The zero of f in (0.9 eps, 1): repulsive below, attractive above (NaN if f > 0 throughout)."""
    from scipy.optimize import brentq

    a, b, B = core_constants(eps, zeta)
    if a >= 1.0:
        return float("nan")

    def g(s):
        return 4.0 / (s - a) ** 3 - B / (s - b) ** 2

    s = a + (1.0 - a) * np.linspace(1e-6, 1.0, 4001)
    gs = g(s)
    change = np.flatnonzero(np.sign(gs[1:]) != np.sign(gs[:-1]))
    if change.size == 0:
        return float("nan")
    k = int(change[0])
    return float(brentq(g, s[k], s[k + 1], xtol=1e-14, rtol=1e-14))


def eps_in_support_units(eps: float, eps_unit: str, n_ngb: float, dim: int) -> float:
    """eps in units of H: as given (support) or eps / eta_H (spacing; see the module docstring)."""
    if eps_unit == "support":
        return float(eps)
    if eps_unit == "spacing":
        return float(eps) / eta_for_neighbours(n_ngb, dim)
    raise ValueError(f"unknown psph.eps_unit {eps_unit!r} (support | spacing)")


# ----------------------------------------------------------------------------
# Calibration of A on the reference lattice.


class Calibration(NamedTuple):
    """A and the lattice it was fixed on (unit nearest-neighbour spacing)."""

    A: float
    H_lattice: float        # solved support radius on the lattice, in nn spacings
    H_nominal: float        # eta_H (1/n)^(1/d): the nominal one
    density_bias: float     # rho_sum / rho_true - 1 at H_lattice
    n_inside: int           # lattice neighbours with q < 1
    q_min: float            # nearest lattice neighbour's q
    sum_f: float            # sum_j r_j f(q_j)
    sum_w: float            # sum_j r_j |W'(q_j)|




def _lattice_sum_w(r, H, dim, kid):
    q = r / H
    return float(sum(w_q(float(s), dim, kid) for s in q))


def lattice_h(dim: int, n_ngb: float, kid: int = 0) -> tuple[float, float, float]:
    """Support radius the density-H solve gives on the reference lattice.

    Solves sum_j W(r_j, H) = (eta_H/H)^d (self term included, m = 1) for H
    in nearest-neighbour spacings. Returns (H, H_nominal, density bias).
    """
    from scipy.optimize import brentq

    eta = eta_for_neighbours(n_ngb, dim)
    n_lat = LATTICE_DENSITY[dim]
    H_nom = eta * (1.0 / n_lat) ** (1.0 / dim)
    pts, _ = lattice(dim, 2.0 * H_nom)
    r = np.sqrt(np.sum(pts * pts, axis=1))

    def g(H):
        return _lattice_sum_w(r, H, dim, kid) - eta**dim

    lo, hi = 0.25 * H_nom, 2.0 * H_nom
    if g(lo) >= 0.0 or g(hi) <= 0.0:
        raise Infeasible(f"the density-H solve has no solution on the {dim}D lattice at N_ngb = "
                         f"{n_ngb:g} (the self term alone exceeds m (eta_H/H)^d)", t=0.0,
                         n_ngb=float(n_ngb), dim=dim)
    H = float(brentq(g, lo, hi, xtol=1e-13, rtol=1e-13))
    bias = _lattice_sum_w(r, H, dim, kid) / H**dim / n_lat - 1.0
    return H, H_nom, float(bias)


def calibrate(dim: int, n_ngb: float, eps_q: float, zeta: float, kid: int = 0) -> Calibration:
    """A with sum_j r_j A f(q_j) = sum_j r_j |W'(q_j)| on the reference lattice.

    Raises
    ------
    Infeasible
        a lattice neighbour inside the hard core (q <= 0.9 eps), or
        sum_j r_j f(q_j) <= 0 (no positive pressure response); with the numbers.
    """
    H, H_nom, bias = lattice_h(dim, n_ngb, kid)
    pts, _ = lattice(dim, H)
    r = np.sqrt(np.sum(pts * pts, axis=1))
    r = np.sort(r[(r > 0.0) & (r < H)])
    q = r / H
    a = 0.9 * eps_q
    nums = dict(n_ngb=float(n_ngb), dim=dim, eps_q=float(eps_q), H_lattice=H, H_nominal=H_nom,
                n_inside=int(r.size))
    if r.size == 0:
        raise Infeasible(f"no lattice neighbour inside the support at N_ngb = {n_ngb:g}",
                         t=0.0, **nums)
    if q[0] <= a:
        raise Infeasible(f"lattice neighbour inside the hard core: q = {q[0]:.4f} <= 0.9 eps "
                         f"= {a:.4f} (N_ngb = {n_ngb:g}, {dim}D lattice, H = {H:.4f} spacings)",
                         t=0.0, q=float(q[0]), core=a, **nums)
    sum_f = float(np.sum(r * force_shape(q, eps_q, zeta)))
    sum_w = float(np.sum(r * np.abs([dw_q(float(s), dim, kid) for s in q])))
    if not sum_f > 0.0:
        raise Infeasible(f"no positive pressure response on the lattice: sum_j r_j f(q_j) = "
                         f"{sum_f:.4g} <= 0 (N_ngb = {n_ngb:g}, {dim}D lattice, nearest q = "
                         f"{q[0]:.4f}, q0 = {q0(eps_q, zeta):.4f})",
                         t=0.0, sum_f=sum_f, q=float(q[0]), **nums)
    return Calibration(sum_w / sum_f, H, H_nom, bias, int(r.size), float(q[0]), sum_f, sum_w)


def feasible_range(dim: int, eps: float = 0.45, zeta: float = 1.0, eps_unit: str = "support",
                   n_lo: float = 1.5, n_hi: float = 400.0, kid: int = 0,
                   resolution: float = 1e-3) -> list[tuple[float, float]]:
    """Intervals of N_ngb where the lattice calibration is feasible (edges to ``resolution``).

    Scans a log grid, then bisects every edge; returns [(lo, hi), ...].
    """
    def ok(n):
        try:
            calibrate(dim, n, eps_in_support_units(eps, eps_unit, n, dim), zeta, kid)
            return True
        except Infeasible:
            return False

    grid = np.geomspace(n_lo, n_hi, 600)
    flags = [ok(n) for n in grid]

    def edge(lo, hi, flag_lo):
        while hi - lo > resolution:
            mid = 0.5 * (lo + hi)
            if ok(mid) == flag_lo:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)

    out, start = [], (grid[0] if flags[0] else None)
    for k in range(1, grid.size):
        if flags[k] != flags[k - 1]:
            x = edge(grid[k - 1], grid[k], flags[k - 1])
            if flags[k]:
                start = x
            else:
                out.append((start, x))
                start = None
    if start is not None:
        out.append((start, float(grid[-1])))
    return [(float(lo), float(hi)) for lo, hi in out]
