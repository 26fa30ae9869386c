"""Kelvin--Helmholtz set-up of McNally, Lyra & Passy (2012, ApJS 201, 18) and its linear growth rate.

Periodic unit box, two smoothed shear layers at y = 1/4 and 3/4 (their
eq. 1--4, docs/scenes.md): densities rho1 (outside, |y - 1/2| > 1/4) and rho2
(inside), velocities U1 and U2, smoothing length L, uniform pressure P0,
seeded with v_y = A sin(2 pi x / lambda).

The growth rate is not known in closed form for the smoothed layers, so the
suite computes it: the compressible Euler equations linearised about
(rho(y), U(y), P0), perturbations ~ exp(i k x + sigma t), give (the density
perturbation decouples: it is carried, not felt, since P0 is uniform)

    sigma u' = -i k U u' - U_y v' - i k p' / rho
    sigma v' = -i k U v' - (1 / rho) dp'/dy
    sigma p' = -i k U p' - gamma P0 (i k u' + dv'/dy)

an eigenproblem on the periodic y interval. It is discretised by Fourier
collocation on N points of a mapped grid, y = s - a sin(4 pi (s - 1/4)) / (4 pi),
which packs the points into the layers by a factor 1/(1 - a); the growth
rate is the largest Re sigma. The full spectrum is computed once on a coarse
grid (N = 64) and the unstable eigenvalue followed to the requested N by
shift-invert Arnoldi. For the McNally numbers (rho 1/2, U +-0.5, L = 0.025,
P0 = 2.5, gamma = 5/3, k = 4 pi) it converges at second order in 1/N to
sigma = 2.832 (N = 512: 2.8321; see the tests); the classical incompressible
vortex-sheet rate k dU sqrt(rho1 rho2) / (rho1 + rho2) = 5.92 is the limit
L -> 0, P0 -> infinity.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.linalg import eigvals, toeplitz
from scipy.sparse.linalg import eigs

__all__ = ["MCNALLY", "profile", "initial_velocity", "vortex_sheet_rate", "linear_growth_rate"]

MCNALLY = {"rho1": 1.0, "rho2": 2.0, "U1": 0.5, "U2": -0.5, "L": 0.025, "P0": 2.5,
           "gamma": 5.0 / 3.0, "amplitude": 0.01, "wavelength": 0.5}
"""McNally et al.'s parameters (their section 3)."""


def profile(y, rho1=1.0, rho2=2.0, U1=0.5, U2=-0.5, L=0.025):
    """Density, x-velocity and dU/dy of the smoothed layers at heights ``y`` (any shape).

    ``y`` is taken modulo 1; McNally et al. eq. 1--4.
    """
    y = np.mod(np.asarray(y, dtype=float), 1.0)
    rm, um = 0.5 * (rho1 - rho2), 0.5 * (U1 - U2)
    conds = [y < 0.25, y < 0.5, y < 0.75]
    e = [np.exp(np.minimum((y - 0.25) / L, 0.0)), np.exp(np.minimum((0.25 - y) / L, 0.0)),
         np.exp(np.minimum((y - 0.75) / L, 0.0)), np.exp(np.minimum((0.75 - y) / L, 0.0))]
    rho = np.select(conds, [rho1 - rm * e[0], rho2 + rm * e[1], rho2 + rm * e[2]], rho1 - rm * e[3])
    U = np.select(conds, [U1 - um * e[0], U2 + um * e[1], U2 + um * e[2]], U1 - um * e[3])
    dU = np.select(conds, [-um * e[0] / L, -um * e[1] / L, um * e[2] / L], um * e[3] / L)
    return rho, U, dU


def initial_velocity(x, y, amplitude=0.01, wavelength=0.5, **layers):
    """Velocity field (v_x, v_y) of the set-up at points (x, y), arrays of one shape."""
    _, U, _ = profile(y, **layers)
    return U, amplitude * np.sin(2.0 * math.pi * np.asarray(x, dtype=float) / wavelength)


def vortex_sheet_rate(k, rho1, rho2, U1, U2) -> float:
    """Classical incompressible vortex-sheet growth rate k |U1 - U2| sqrt(rho1 rho2) / (rho1 + rho2)."""
    return float(k * abs(U1 - U2) * math.sqrt(rho1 * rho2) / (rho1 + rho2))


def _fourier_derivative(n: int) -> np.ndarray:
    """Fourier collocation first-derivative matrix on n equispaced points of [0, 1), n even."""
    h = 2.0 * math.pi / n
    k = np.arange(1, n)
    col = np.concatenate([[0.0], 0.5 * (-1.0) ** k / np.tan(0.5 * k * h)])
    return 2.0 * math.pi * toeplitz(col, -col)


def _operator(n, a, k, P0, gamma, layers) -> np.ndarray:
    s = np.arange(n) / n
    y = s - a * np.sin(4.0 * math.pi * (s - 0.25)) / (4.0 * math.pi)
    dyds = 1.0 - a * np.cos(4.0 * math.pi * (s - 0.25))
    D = _fourier_derivative(n) / dyds[:, None]
    rho, U, dU = profile(y, **layers)
    ikU = np.diag(-1j * k * U)
    Z = np.zeros((n, n))
    return np.block([
        [ikU, np.diag(-dU), np.diag(-1j * k / rho)],
        [Z, ikU, -D / rho[:, None]],
        [-1j * k * gamma * P0 * np.eye(n), -gamma * P0 * D, ikU]])


@lru_cache(maxsize=32)  # a few seconds each; a study asks for the same numbers per run
def linear_growth_rate(n: int = 256, *, a: float = 0.8, rho1=1.0, rho2=2.0, U1=0.5, U2=-0.5,
                       L=0.025, P0=2.5, gamma=5.0 / 3.0, wavelength=0.5,
                       n_coarse: int = 64) -> complex:
    """Most unstable eigenvalue sigma (growth rate Re sigma) of the linearised set-up.

    Parameters
    ----------
    n : int
        Collocation points across the periodic y interval (even).
    a : float
        Grid packing, 0 <= a < 1 (the layers get 1/(1 - a) times the points).
    n_coarse : int
        Grid of the full dense spectrum that seeds the shift-invert iteration.

    Returns
    -------
    complex
        sigma; its real part is the growth rate of v_y, its imaginary part
        -k times the phase speed.
    """
    if n % 2 or n_coarse % 2:
        raise ValueError("n and n_coarse must be even")
    if not 0.0 <= a < 1.0:
        raise ValueError(f"a must lie in [0, 1), got {a}")
    k = 2.0 * math.pi / wavelength
    layers = {"rho1": rho1, "rho2": rho2, "U1": U1, "U2": U2, "L": L}
    w = eigvals(_operator(min(n, n_coarse), a, k, P0, gamma, layers))
    sigma = complex(w[np.argmax(w.real)])
    m = n_coarse
    while m < n:  # follow the eigenvalue up the grid, doubling
        m = min(2 * m, n)
        # k=2: the two layers give a nearly degenerate pair (even and odd).
        # A fixed start vector: ARPACK's default is random, which made the
        # answer's last bits differ from process to process.
        v0 = np.random.default_rng(0).standard_normal(3 * m).astype(complex)
        w = eigs(_operator(m, a, k, P0, gamma, layers), k=2, sigma=sigma,
                 return_eigenvectors=False, tol=1e-12, v0=v0)
        sigma = complex(w[np.argmax(w.real)])
    return sigma
