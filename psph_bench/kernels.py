"""Compactly supported SPH kernels, written in q = r/H with support radius H.

Three kernels, all in SWIFT's convention (``src/kernel_hydro.h``): the support
is q in [0, 1) and W(r, H) = sigma_d f(q) / H^d.

* Wendland C4 (Wendland 1995; Dehnen & Aly 2012, MNRAS 425, 1068, Table 1),
  the kernel of the paper's tables (paper section 5):

  - 1D: f(q) = (1-q)^5 (1 + 5q + 8q^2),          sigma_1 = 3/2
  - 2D: f(q) = (1-q)^6 (1 + 6q + 35/3 q^2),      sigma_2 = 9/pi
  - 3D: same f as 2D,                            sigma_3 = 495/(32 pi)

* M4 cubic spline (Schoenberg 1946; Monaghan & Lattanzio 1985), rescaled to
  support H (the usual h of a 2h support is H/2):

  - f(q) = 1 - 6q^2 + 6q^3 for q < 1/2, 2 (1-q)^3 for 1/2 <= q < 1
  - sigma_1 = 4/3, sigma_2 = 40/(7 pi), sigma_3 = 8/pi

* Truncated Gaussian (PySPH's default kernel for MPM, ``pysph.base.kernels.
  Gaussian``): exp(-(r/h)^2) cut at r = 3h, so H = 3h and f(q) = exp(-9 q^2).
  It is renormalised over the truncated support (PySPH is not: its mass is
  short by erfc(3) = 2.2e-5 in 1D, 4.4e-4 in 3D) and, like PySPH's, jumps by e^-9 = 1.2e-4
  of its peak at q = 1. On a lattice it has almost no density bias (Poisson
  summation: the first alias is suppressed by exp(-pi^2 h^2/dx^2)): 1e-5 at
  PySPH's h = 1.2 dx (N_ngb = 7.2 in 1D), against C4's 7e-4 at 6.

  - sigma_1 = 3 / (sqrt(pi) erf 3), sigma_2 = 9 / (pi (1 - e^-9)),
    sigma_3 = 1 / (4 pi (sqrt(pi) erf(3) / 108 - e^-9 / 18))

The normalisations are checked by quadrature in ``tests/test_kernels.py``.
``KERNEL_GAMMA`` holds gamma_K = H/h, where h = 2 sigma_K and sigma_K^2 =
(1/d) int r^2 W d^dr is the kernel's variance per dimension (Dehnen & Aly
2012, eq. 4 and Table 1; SWIFT's ``kernel_gamma``); the test recomputes the
values from the second moment.

The compiled functions take the dimension and kernel id as small ints and
branch on them; they are ``inline="always"`` so that a pair loop that passes
literal or loop-invariant values pays nothing for the branches.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

WENDLAND_C4 = 0
CUBIC_SPLINE = 1
GAUSSIAN = 2
KERNEL_IDS = {"wendland_c4": WENDLAND_C4, "cubic_spline": CUBIC_SPLINE, "gaussian": GAUSSIAN}

# gamma_K = H/h (Dehnen & Aly 2012, Table 1), keyed by (kernel id, dim).
KERNEL_GAMMA = {
    (0, 1): 1.936492,
    (0, 2): 2.171239,
    (0, 3): 2.207940,
    (1, 1): 1.732051,
    (1, 2): 1.778002,
    (1, 3): 1.825742,
    (2, 1): 2.121764,
    (2, 2): 2.122500,
    (2, 3): 2.123985,
}

# Volume of the unit ball, V_d: N_ngb = n V_d H^d (docs/schemes.md, "Neighbour count and smoothing length").
V_D = (0.0, 2.0, math.pi, 4.0 * math.pi / 3.0)

_C4_NORM_1D = 1.5
_C4_NORM_2D = 9.0 / math.pi
_C4_NORM_3D = 495.0 / (32.0 * math.pi)
_CS_NORM_1D = 4.0 / 3.0
_CS_NORM_2D = 40.0 / (7.0 * math.pi)
_CS_NORM_3D = 8.0 / math.pi
_G_NORM_1D = 3.0 / (math.sqrt(math.pi) * math.erf(3.0))
_G_NORM_2D = 9.0 / (math.pi * (1.0 - math.exp(-9.0)))
_G_NORM_3D = 1.0 / (4.0 * math.pi * (math.sqrt(math.pi) * math.erf(3.0) / 108.0
                                      - math.exp(-9.0) / 18.0))


@njit(cache=True)
def _gauss(q, dim, deriv):
    """sigma_d f(q) or sigma_d f'(q) of the Gaussian: an ordinary call, not
    inlined, so that every pair loop's compiled code stays as small as with
    the two polynomial kernels (inlined, it cost 50 % more cold compile)."""
    norm = _G_NORM_1D if dim == 1 else (_G_NORM_2D if dim == 2 else _G_NORM_3D)
    w = norm * math.exp(-9.0 * q * q)
    return -18.0 * q * w if deriv else w


@njit(cache=True, inline="always")
def hpow(H, dim):
    """H**dim by multiplication (dim is 1, 2 or 3)."""
    if dim == 1:
        return H
    if dim == 2:
        return H * H
    return H * H * H


@njit(cache=True, inline="always")
def w_q(q, dim, kid):
    """Dimensionless kernel sigma_d f(q); W = w_q / H**dim, zero for q >= 1.

    Parameters
    ----------
    q : float, r/H >= 0
    dim : int, 1, 2 or 3
    kid : int, ``WENDLAND_C4``, ``CUBIC_SPLINE`` or ``GAUSSIAN``
    """
    if q >= 1.0:
        return 0.0
    if kid == WENDLAND_C4:
        t = 1.0 - q
        t2 = t * t
        if dim == 1:
            return _C4_NORM_1D * (t2 * t2 * t) * (1.0 + q * (5.0 + 8.0 * q))
        t3 = t2 * t
        f = t3 * t3 * (1.0 + q * (6.0 + q * (35.0 / 3.0)))
        if dim == 2:
            return _C4_NORM_2D * f
        return _C4_NORM_3D * f
    if kid == GAUSSIAN:
        return _gauss(q, dim, False)
    if q < 0.5:
        f = 1.0 + q * q * (-6.0 + 6.0 * q)
    else:
        t = 1.0 - q
        f = 2.0 * t * t * t
    if dim == 1:
        return _CS_NORM_1D * f
    if dim == 2:
        return _CS_NORM_2D * f
    return _CS_NORM_3D * f


@njit(cache=True, inline="always")
def dw_q(q, dim, kid):
    """sigma_d f'(q) (<= 0); grad_i W_ij = dw_q / H**(dim+1) * e_ij, e_ij = x_ij/r_ij.

    The C4 derivatives are factored so that they vanish linearly at q = 0
    (no 0/0 in grad W at the particle itself):
    1D: f' = -14 q (1-q)^4 (1 + 4q); 2D/3D: f' = -56/3 q (1-q)^5 (1 + 5q).
    Gaussian: f' = -18 q exp(-9 q^2) (the jump at q = 1 carries no force).
    """
    if q >= 1.0:
        return 0.0
    if kid == WENDLAND_C4:
        t = 1.0 - q
        t2 = t * t
        t4 = t2 * t2
        if dim == 1:
            return _C4_NORM_1D * (-14.0 * q) * t4 * (1.0 + 4.0 * q)
        g = (-56.0 / 3.0) * q * t4 * t * (1.0 + 5.0 * q)
        if dim == 2:
            return _C4_NORM_2D * g
        return _C4_NORM_3D * g
    if kid == GAUSSIAN:
        return _gauss(q, dim, True)
    if q < 0.5:
        g = q * (-12.0 + 18.0 * q)
    else:
        t = 1.0 - q
        g = -6.0 * t * t
    if dim == 1:
        return _CS_NORM_1D * g
    if dim == 2:
        return _CS_NORM_2D * g
    return _CS_NORM_3D * g


@njit(cache=True, inline="always")
def dWdH(q, H, dim, kid):
    """Partial derivative of W(r, H) with respect to H at fixed r.

    W = w_q(r/H) / H^d, so dW/dH = -(d w_q + q dw_q) / H^(d+1); this is the
    ingredient of the grad-h term Omega (Price 2012, section 2.4, with H for h).
    """
    return -(dim * w_q(q, dim, kid) + q * dw_q(q, dim, kid)) / (hpow(H, dim) * H)


def kernel_id(kernel: str | int) -> int:
    """Kernel id from a name in ``KERNEL_IDS`` (or an id, passed through)."""
    if isinstance(kernel, (int, np.integer)):
        if int(kernel) not in KERNEL_IDS.values():
            raise ValueError(f"unknown kernel id {kernel}")
        return int(kernel)
    try:
        return KERNEL_IDS[kernel]
    except KeyError:
        raise ValueError(f"unknown kernel {kernel!r}; choose one of {sorted(KERNEL_IDS)}") from None


def _check_dim(dim: int) -> int:
    if dim not in (1, 2, 3):
        raise ValueError(f"dim must be 1, 2 or 3, got {dim}")
    return int(dim)


@njit(cache=True)
def _w_q_array(q, dim, kid, deriv):
    out = np.empty_like(q)
    for k in range(q.size):
        out[k] = dw_q(q[k], dim, kid) if deriv else w_q(q[k], dim, kid)
    return out


def W(r, H, dim: int, kernel: str | int = "wendland_c4") -> np.ndarray:
    """Kernel value W(r, H) for arrays r >= 0 and H > 0 (broadcast together)."""
    dim, kid = _check_dim(dim), kernel_id(kernel)
    r, H = np.broadcast_arrays(np.asarray(r, dtype=np.float64), np.asarray(H, dtype=np.float64))
    q = np.ascontiguousarray(r / H).ravel()
    return (_w_q_array(q, dim, kid, False).reshape(r.shape)) / H**dim


def dWdr(r, H, dim: int, kernel: str | int = "wendland_c4") -> np.ndarray:
    """Radial derivative dW/dr (<= 0) for arrays r >= 0 and H > 0."""
    dim, kid = _check_dim(dim), kernel_id(kernel)
    r, H = np.broadcast_arrays(np.asarray(r, dtype=np.float64), np.asarray(H, dtype=np.float64))
    q = np.ascontiguousarray(r / H).ravel()
    return (_w_q_array(q, dim, kid, True).reshape(r.shape)) / H ** (dim + 1)


def lattice(dim: int, H: float) -> tuple[np.ndarray, float]:
    """Lattice sites covering the ball of radius H about the origin site, and n.

    Unit nearest-neighbour spacing: 1D uniform, 2D hexagonal, 3D fcc (the
    reference lattices of docs/schemes.md, "The amplitude A").
    """
    if dim == 1:
        k = math.ceil(H) + 1
        return np.arange(-k, k + 1, dtype=np.float64)[:, None], 1.0
    if dim == 2:
        k = math.ceil(2.0 * H) + 2
        i, j = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1), indexing="ij")
        pts = np.stack([i + 0.5 * j, (math.sqrt(3.0) / 2.0) * j], axis=-1).reshape(-1, 2)
        return pts, 2.0 / math.sqrt(3.0)
    # fcc: cubic cell of side a = sqrt(2) (nearest neighbours at distance 1), 4 sites per cell.
    a = math.sqrt(2.0)
    k = math.ceil(H / a) + 1
    g = np.arange(-k, k + 1)
    cells = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    basis = np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]])
    pts = (cells[:, None, :] + basis[None, :, :]).reshape(-1, 3) * a
    return pts, 4.0 / a**3


#: Sites per unit volume of the unit-spacing lattice :func:`lattice` builds in 1, 2, 3 D.
LATTICE_DENSITY = (0.0, 1.0, 2.0 / math.sqrt(3.0), math.sqrt(2.0))


def lattice_bias(dim: int, n_ngb: float, kernel: str | int = "wendland_c4") -> float:
    """Relative density error of SPH summation on a perfect lattice.

    The lattice (unit nearest-neighbour spacing) is uniform in 1D, hexagonal
    in 2D and fcc in 3D. H follows from the target neighbour count,
    H = (N_ngb / (n V_d))^(1/d), and the summation includes the self term.

    Returns
    -------
    float
        (rho_sum - rho_true) / rho_true.
    """
    dim, kid = _check_dim(dim), kernel_id(kernel)
    if not n_ngb > 0.0:
        raise ValueError("n_ngb must be positive")
    H = (n_ngb / (LATTICE_DENSITY[dim] * V_D[dim])) ** (1.0 / dim)
    pts, n = lattice(dim, H)
    r = np.sqrt(np.sum(pts * pts, axis=1))
    rho_sum = float(np.sum(W(r, H, dim, kid)))  # m = 1/n, so rho_true = 1
    return rho_sum / n - 1.0
