"""GSPH: Inutsuka (2002) Godunov SPH (Perea & Cordero eq. 11).

Inutsuka, S. (2002), "Reformulation of smoothed particle hydrodynamics with
Riemann solver", J. Comput. Phys. 179, 238. For every pair a 1D Riemann
problem along e_ij, between j (left) and i (right), gives P*_ij and v*_ij;
then (docs/schemes.md, "GSPH")

    dv_i/dt = - sum_j m_j P*_ij [V2_ij(H_i) grad_i W_ij(k H_i) + V2_ij(H_j) grad_i W_ij(k H_j)]
    de_i/dt = - sum_j m_j P*_ij (v*_ij e_ij - v_i) . [same bracket]

with k = sqrt(2) (the convolution of two kernels of support H has the
variance of one of support sqrt(2) H; ``gsph.sqrt2_kernel: false`` takes
k = 1, as PySPH does). v_i in the energy equation, and the velocities of the
Riemann states, are the driver's predicted v_hat = v^(n+1/2) + dt/2 a^n at the
new positions (Inutsuka's scheme is time-centred; KDK evaluates its one force
at t^(n+1), where it holds only this predictor). Total energy is conserved
pair by pair: v*_ij e_ij is the same vector for (i, j) and (j, i) while the
bracket changes sign, so sum_i m_i (v_i . a_i + de_i/dt) = 0 to round-off.

Specific volume V = 1/rho along e_ij (``gsph.v2``), integrated against the
product of the two kernels, which for a Gaussian exp(-r^2/h_G^2) is a
Gaussian of variance h_G^2/4 centred on the pair midpoint:

* ``linear`` (default): V(s) = C s + D, C = (1/rho_i -
  1/rho_j)/r_ij, D = (1/rho_i + 1/rho_j)/2, V2(h_G) = h_G^2 C^2/4 + D^2;
* ``cubic`` (Inutsuka's cubic spline of V): V(s) = a s^3 + b s^2 + c s + d
  through V and dV/ds = -(grad rho . e)/rho^2 at both particles, V2 =
  15 h_G^6 a^2/64 + 3 h_G^4 (2ac + b^2)/16 + h_G^2 (2bd + c^2)/4 + d^2;
* ``delta`` (point interpolation, W -> delta): V2_ij(H_i) = 1/rho_i^2 and
  V2_ij(H_j) = 1/rho_j^2, so the force is standard SPH with P* in place of
  P_i and P_j (as PySPH's ``Delta``; not 1/(rho_i rho_j)).

h_G maps the C4 (or cubic) kernel onto the Gaussian of the same variance:
h_G = sqrt(2) sigma_K, sigma_K = H/(2 gamma_K) (``v2_length: gaussian``, h_G
= 0.365 H in 1D) or h_G = H/2, PySPH's h (``v2_length: pysph``).

Reconstruction (``gsph.order: 2``; Inutsuka's half-time-step characteristic
term is left out: KDK evaluates the force at t^(n+1) with predicted
velocities): rho, P and v . e_ij at the pair midpoint from the particles' SPH
gradients, f_R = f_i - (grad f_i . e) r/2, f_L = f_j + (grad f_j . e) r/2.
The gradients are the linearly exact (renormalised) estimate

    grad f_i = M_i^-1 sum_j m_j (f_j - f_i) grad_i W_ij(H_i),
    M_i = sum_j m_j grad_i W_ij(H_i) (x_j - x_i)^T

(on a uniform lattice M_i ~ rho_i I and this is (1/rho_i) sum_j m_j (f_j -
f_i) grad_i W_ij; the matrix keeps it exact for linear fields where the
spacing jumps 8x at the Sod contact, and near the walls' mirror ghosts; the
gradients are extended to the ghosts with the mirror's parity).
Monotonicity, the i02 rule: a pair drops to first order where
min(c_i, c_j) < 3 (v_L - v_R) (a shock between them), and the velocity
slopes are zeroed where they disagree in sign. In addition (a departure from
i02; PySPH's i02 option lacks it) a reconstructed value outside
[min(f_i, f_j), max(f_i, f_j)] sends that quantity (rho, P or v) back to
first order for the pair: the slope may not exceed 2 |f_i - f_j| / r_ij, the
bound of the monotonised-central limiter, and rho (and the ideal gas's P) stay positive. On
PySPH's Sod set-up this rule lowers L1(rho) from 3.2e-3 to 2.5e-3.

Riemann solver (``gsph.riemann``): ``exact`` (:func:`psph_bench.exact.riemann.star_pu`,
Newton on P*, tolerance ``gsph.riemann_tol``, at most 20 iterations) or
``hllc`` (:func:`psph_bench.exact.riemann.hllc_pu`), both for the ideal gas.
Under a case's linear equation of state P = c0^2 (rho - rho0)
(:mod:`psph_bench.eos`) the pair's problem is an isothermal gas's
(P + c0^2 rho0 = c0^2 rho), solved exactly by
:func:`psph_bench.exact.riemann.star_isothermal` from the reconstructed
densities, P* = c0^2 (rho* - rho0); ``riemann: exact`` selects it there and
``hllc``, an ideal-gas solver, is infeasible. No artificial viscosity.
Optional ADKE-style conduction (``gsph.adke``, Puri & Ramachandran 2014, as
PySPH's GSPH): de_i/dt += sum_j m_j (D_i + D_j)(e_i - e_j) x_ij . grad W_ij /
(rho_bar r^2), D_i = g1 h_i c_i + g2 h_i^2 (|div v_i| - div v_i), h = H/2
(PySPH's h), grad W_ij the mean of the H_i and H_j kernel gradients, rho_bar
the mean density, div v from the gradient pass. No extra time-step limit:
the driver's signal-speed step applies.

Pair loops. Each unordered pair is solved once, in canonical order: the
pair pass solves it in the row of its lower index (that particle is "left",
the other "right", e from left to right; the Riemann problem of (j left, i
right, e_ij) is the mirror image of (i left, j right, e_ji), so the choice
changes nothing but rounding) and adds its terms to both particles at once.
The rows are cut into a fixed number of blocks (``N_BLOCKS``), each adding
into sums of its own, so the blocks run in parallel without write races and
a run's sums, summed block by block, do not depend on the thread count. A
pair with a mirror ghost is solved in the real particle's row (the ghost is
the higher index, and takes no terms); a periodic self-image pair in the
row's entry with the lexicographically negative dx. (Until December 2026 a
gather pass read each pair's stored flux from both rows: a second pass over
the list, and a partner search per list; one pass is cheaper, see
docs/architecture.md.)
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from psph_bench.dissipation import signal_term
from psph_bench.errors import Infeasible
from psph_bench.exact.riemann import hllc_pu, star_isothermal, star_pu
from psph_bench.kernels import KERNEL_GAMMA, dw_q

NAME = "gsph"
LABEL = "GSPH"
PAPER = (
    "Inutsuka (2002) Godunov SPH, pair Riemann solver, V^2 interpolation (Perea & Cordero eq. 11)"
)
KAPPA = math.sqrt(2.0)  # radius factor of the force pass with the sqrt(2) H kernel
MAX_ITER = 20  # iteration cap of the per-pair exact Riemann solver (docs/schemes.md)

RIEMANN_IDS = {"exact": 0, "hllc": 1}
#: The solver id of the linear EOS's exact (isothermal) Riemann problem: not
#: a ``gsph.riemann`` choice, the EOS selects it.
ISOTHERMAL = 2
V2_IDS = {"delta": 0, "linear": 1, "cubic": 2}
#: The ``gsph.`` keys this scheme owns: the values they accept (config.py checks them).
CHOICES = {"riemann": tuple(RIEMANN_IDS), "v2": ("linear", "delta", "cubic"),
           "v2_length": ("gaussian", "pysph"), "order": (1, 2)}
#: Ranges (config.py's notation).
RANGES = {"riemann_tol": "(0, 1)", "g1": ">= 0", "g2": ">= 0"}


class Params(NamedTuple):
    gamma: float
    rsolver: int  # RIEMANN_IDS
    tol: float
    max_iter: int
    v2: int  # V2_IDS
    hg_factor: float  # h_G = hg_factor * H
    kk: float  # force-kernel scale: grad W(kk H), kk = sqrt(2) or 1
    order: int
    adke: bool
    g1: float
    g2: float
    beta: float  # the time-step signal speed's beta (mpm.beta, shared by every scheme)
    c_iso: float  # ISOTHERMAL: the linear EOS's c0 (0 for the ideal gas)
    rho_ref: float  # ISOTHERMAL: its rho0, P* = c0^2 (rho* - rho0)
    state: dict  # mutable: run totals and the last pass's arrays (diagnostics, snapshots)


def setup(cfg: dict, sim) -> Params:
    """Unpack ``cfg["gsph"]`` (choices are checked by the config layer)."""
    c = cfg["gsph"]
    order = int(c["order"])
    if order not in (1, 2):
        raise ValueError(f"gsph.order must be 1 or 2, got {c['order']}")
    if c["v2_length"] == "gaussian":
        gamma_K = KERNEL_GAMMA[(sim.kid, sim.dim)]
        hg_factor = 1.0 / (math.sqrt(2.0) * gamma_K)  # sqrt(2) sigma_K / H, sigma_K = H/(2 gamma_K)
    else:
        hg_factor = 0.5
    tol = float(c["riemann_tol"])
    if not tol > 0.0:
        raise ValueError(f"gsph.riemann_tol must be > 0, got {tol}")
    rsolver, c_iso, rho_ref = RIEMANN_IDS[c["riemann"]], 0.0, 0.0
    if sim.eos.barotropic:
        if c["riemann"] != "exact":
            raise Infeasible(f"gsph.riemann: {c['riemann']} is an ideal-gas solver; under the "
                             f"case's {sim.eos.name} equation of state only 'exact' (its "
                             "isothermal Riemann problem) applies", t=0.0)
        rsolver, c_iso, rho_ref = ISOTHERMAL, float(sim.eos.c0), float(sim.eos.rho0)
    state = {
        "pairs": 0,
        "first_order": 0,
        "v_zeroed": 0,
        "limited": 0,
        "vacuum": 0,
        "evaluations": 0,
    }
    return Params(
        float(cfg["gamma"]),
        rsolver,
        tol,
        MAX_ITER,
        V2_IDS[c["v2"]],
        hg_factor,
        KAPPA if c["sqrt2_kernel"] else 1.0,
        order,
        bool(c["adke"]),
        float(c["g1"]),
        float(c["g2"]),
        float(cfg["mpm"]["beta"]),
        c_iso,
        rho_ref,
        state,
    )


def force_kappa(params: Params) -> float:
    return params.kk


# --------------------------------------------------------------------------------------
# Small compiled helpers
# --------------------------------------------------------------------------------------


@njit(cache=True, inline="always")
def _dot_e(g, i, e0, e1, e2, dim):
    """g[i] . e for an (N, d) array."""
    s = g[i, 0] * e0
    if dim > 1:
        s += g[i, 1] * e1
    if dim > 2:
        s += g[i, 2] * e2
    return s


@njit(cache=True, inline="always")
def _ete(G, i, e0, e1, e2, dim):
    """e . G[i] . e for an (N, d, d) velocity gradient G[i, a, b] = dv_b/dx_a."""
    if dim == 1:
        return G[i, 0, 0] * e0 * e0
    s = e0 * (G[i, 0, 0] * e0 + G[i, 0, 1] * e1) + e1 * (G[i, 1, 0] * e0 + G[i, 1, 1] * e1)
    if dim > 2:
        s += (
            e0 * G[i, 0, 2] * e2
            + e1 * G[i, 1, 2] * e2
            + e2 * (G[i, 2, 0] * e0 + G[i, 2, 1] * e1 + G[i, 2, 2] * e2)
        )
    return s


@njit(cache=True, inline="always")
def _in_range(f, a, b):
    lo = a if a < b else b
    hi = b if a < b else a
    return lo <= f <= hi


@njit(cache=True, inline="always")
def _v2(v2, hG, VL, VR, VpL, VpR, r):
    """V2_ij(h_G) of the linear (v2 = 1) or cubic (v2 = 2) interpolation of V = 1/rho.

    The left particle sits at s = -r/2, the right at +r/2; VpL, VpR are dV/ds
    there (cubic only). The kernel product is a Gaussian of variance h_G^2/4 in
    s, whose moments <s^2>, <s^4>, <s^6> are h_G^2/4, 3 h_G^4/16, 15 h_G^6/64.
    """
    hG2 = hG * hG
    if v2 == 1:
        C = (VR - VL) / r
        D = 0.5 * (VR + VL)
        return 0.25 * hG2 * C * C + D * D
    a = -2.0 * (VR - VL) / (r * r * r) + (VpR + VpL) / (r * r)
    b = 0.5 * (VpR - VpL) / r
    c = 1.5 * (VR - VL) / r - 0.25 * (VpR + VpL)
    d = 0.5 * (VR + VL) - 0.125 * (VpR - VpL) * r
    return (
        (15.0 / 64.0) * hG2 * hG2 * hG2 * a * a
        + (3.0 / 16.0) * hG2 * hG2 * (2.0 * a * c + b * b)
        + 0.25 * hG2 * (2.0 * b * d + c * c)
        + d * d
    )


@njit(cache=True, inline="always")
def _owner(i, j, k, dx, dim):
    """Does row i's entry k compute the pair (i lower index, or a self-image with dx < 0)?"""
    if j != i:
        return j > i
    # periodic self-image: the entry whose dx is lexicographically negative owns it
    for d in range(dim):
        if dx[k, d] != 0.0:
            return dx[k, d] < 0.0
    return False


# --------------------------------------------------------------------------------------
# Pass 1: gradients (renormalised SPH estimate)
# --------------------------------------------------------------------------------------


@njit(cache=True, inline="always")
def _gradient_row_1d(i, v, m, H, rho, P, start, nbr, dx, r, kid, g_rho, g_P, g_v, div_v):
    """The 1D case of :func:`_gradients` in scalars (M_i is a number)."""
    Hi = H[i]
    c = 1.0 / (Hi * Hi)
    M = 0.0
    sr = 0.0
    sp = 0.0
    sv = 0.0
    for k in range(start[i], start[i + 1]):
        rij = r[k]
        if rij <= 0.0 or rij >= Hi:
            continue
        j = nbr[k]
        w = m[j] * dw_q(rij / Hi, 1, kid) * c * dx[k, 0] / rij  # m_j grad_i W_ij
        M -= w * dx[k, 0]
        sr += w * (rho[j] - rho[i])
        sp += w * (P[j] - P[i])
        sv += w * (v[j, 0] - v[i, 0])
    if not M > 1e-12 * rho[i]:
        M = rho[i]
    g_rho[i, 0] = sr / M
    g_P[i, 0] = sp / M
    g_v[i, 0, 0] = sv / M
    div_v[i] = sv / M


@njit(cache=True, inline="always")
def _gradient_row_2d(i, v, m, H, rho, P, start, nbr, dx, r, kid, g_rho, g_P, g_v, div_v):
    """The 2D case of :func:`_gradients` in scalars: the same sums, products and
    inversion, element by element in the same order (so the same bits), without
    the per-particle scratch views (a quarter of GSPH's 2D gradient pass)."""
    Hi = H[i]
    Hd1 = Hi * Hi * Hi  # Hi ** 3 as numba's integer power forms it, x (x x)
    M00 = 0.0
    M01 = 0.0
    M10 = 0.0
    M11 = 0.0
    Sr0 = 0.0
    Sr1 = 0.0
    Sp0 = 0.0
    Sp1 = 0.0
    Sv00 = 0.0  # S[a, 2 + b]: a the gradient component, b the velocity component
    Sv01 = 0.0
    Sv10 = 0.0
    Sv11 = 0.0
    for k in range(start[i], start[i + 1]):
        rij = r[k]
        if rij <= 0.0 or rij >= Hi:
            continue
        j = nbr[k]
        w = m[j] * dw_q(rij / Hi, 2, kid) / (Hd1 * rij)  # m_j grad_i W_ij = w dx
        d0 = dx[k, 0]
        d1 = dx[k, 1]
        fr = rho[j] - rho[i]
        fp = P[j] - P[i]
        f0 = v[j, 0] - v[i, 0]
        f1 = v[j, 1] - v[i, 1]
        ga = w * d0
        M00 -= ga * d0  # x_j - x_i = -dx
        M01 -= ga * d1
        Sr0 += ga * fr
        Sp0 += ga * fp
        Sv00 += ga * f0
        Sv01 += ga * f1
        ga = w * d1
        M10 -= ga * d0
        M11 -= ga * d1
        Sr1 += ga * fr
        Sp1 += ga * fp
        Sv10 += ga * f0
        Sv11 += ga * f1
    # Invert M; fall back to M = rho_i I if singular.
    N00 = 0.0
    N01 = 0.0
    N10 = 0.0
    N11 = 0.0
    det = M00 * M11 - M01 * M10
    if det > 1e-12 * rho[i] * rho[i]:
        N00 = M11 / det
        N11 = M00 / det
        N01 = -M01 / det
        N10 = -M10 / det
    else:
        N00 = 1.0 / rho[i]
        N11 = 1.0 / rho[i]
    # grad f = M^-1 S, each sum from 0.0 as the general loop forms it
    g_rho[i, 0] = (0.0 + N00 * Sr0) + N01 * Sr1
    g_rho[i, 1] = (0.0 + N10 * Sr0) + N11 * Sr1
    g_P[i, 0] = (0.0 + N00 * Sp0) + N01 * Sp1
    g_P[i, 1] = (0.0 + N10 * Sp0) + N11 * Sp1
    g00 = (0.0 + N00 * Sv00) + N01 * Sv10
    g01 = (0.0 + N00 * Sv01) + N01 * Sv11
    g10 = (0.0 + N10 * Sv00) + N11 * Sv10
    g11 = (0.0 + N10 * Sv01) + N11 * Sv11
    g_v[i, 0, 0] = g00
    g_v[i, 0, 1] = g01
    g_v[i, 1, 0] = g10
    g_v[i, 1, 1] = g11
    div_v[i] = (0.0 + g00) + g11


@njit(cache=True, parallel=True)
def _gradients(v, m, H, rho, P, start, nbr, dx, r, n_real, dim, kid, g_rho, g_P, g_v, div_v, work):
    """Fill g_rho, g_P (n, d), g_v (n, d, d) with g_v[i, a, b] = dv_b/dx_a, and div_v (n,).

    work: (n, d, 3d + 2) scratch, per particle M (d x d), M^-1 (d x d) and the
    sums S (d x (d + 2): rho, P, v_0..v_{d-1}).
    """
    for i in prange(n_real):
        if dim == 1:
            _gradient_row_1d(i, v, m, H, rho, P, start, nbr, dx, r, kid, g_rho, g_P, g_v, div_v)
            continue
        if dim == 2:
            _gradient_row_2d(i, v, m, H, rho, P, start, nbr, dx, r, kid, g_rho, g_P, g_v, div_v)
            continue
        Hi = H[i]
        Hd1 = Hi ** (dim + 1)
        M = work[i, :, :dim]
        Minv = work[i, :, dim : 2 * dim]
        S = work[i, :, 2 * dim :]
        M[:, :] = 0.0
        Minv[:, :] = 0.0
        S[:, :] = 0.0
        for k in range(start[i], start[i + 1]):
            rij = r[k]
            if rij <= 0.0 or rij >= Hi:
                continue
            j = nbr[k]
            w = m[j] * dw_q(rij / Hi, dim, kid) / (Hd1 * rij)  # m_j grad_i W_ij = w dx
            for a in range(dim):
                ga = w * dx[k, a]
                for b in range(dim):
                    M[a, b] -= ga * dx[k, b]  # x_j - x_i = -dx
                S[a, 0] += ga * (rho[j] - rho[i])
                S[a, 1] += ga * (P[j] - P[i])
                for b in range(dim):
                    S[a, 2 + b] += ga * (v[j, b] - v[i, b])
        # Invert M (symmetric positive definite); fall back to M = rho_i I if singular.
        ok = False
        if dim == 2:
            det = M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
            if det > 1e-12 * rho[i] * rho[i]:
                Minv[0, 0] = M[1, 1] / det
                Minv[1, 1] = M[0, 0] / det
                Minv[0, 1] = -M[0, 1] / det
                Minv[1, 0] = -M[1, 0] / det
                ok = True
        else:
            c00 = M[1, 1] * M[2, 2] - M[1, 2] * M[2, 1]
            c01 = M[1, 2] * M[2, 0] - M[1, 0] * M[2, 2]
            c02 = M[1, 0] * M[2, 1] - M[1, 1] * M[2, 0]
            det = M[0, 0] * c00 + M[0, 1] * c01 + M[0, 2] * c02
            if det > 1e-12 * rho[i] ** 3:
                Minv[0, 0] = c00 / det
                Minv[1, 0] = c01 / det
                Minv[2, 0] = c02 / det
                Minv[0, 1] = (M[0, 2] * M[2, 1] - M[0, 1] * M[2, 2]) / det
                Minv[1, 1] = (M[0, 0] * M[2, 2] - M[0, 2] * M[2, 0]) / det
                Minv[2, 1] = (M[0, 1] * M[2, 0] - M[0, 0] * M[2, 1]) / det
                Minv[0, 2] = (M[0, 1] * M[1, 2] - M[0, 2] * M[1, 1]) / det
                Minv[1, 2] = (M[0, 2] * M[1, 0] - M[0, 0] * M[1, 2]) / det
                Minv[2, 2] = (M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]) / det
                ok = True
        if not ok:
            for a in range(dim):
                Minv[a, a] = 1.0 / rho[i]
        # S[a, f] = M[a, b] grad_b f  =>  grad f = M^-1 S
        dv = 0.0
        for a in range(dim):
            sr = 0.0
            sp = 0.0
            for b in range(dim):
                sr += Minv[a, b] * S[b, 0]
                sp += Minv[a, b] * S[b, 1]
            g_rho[i, a] = sr
            g_P[i, a] = sp
            for c in range(dim):
                sv = 0.0
                for b in range(dim):
                    sv += Minv[a, b] * S[b, 2 + c]
                g_v[i, a, c] = sv
            dv += g_v[i, a, a]
        div_v[i] = dv


# --------------------------------------------------------------------------------------
# Pass 2: one Riemann problem per unordered pair
# --------------------------------------------------------------------------------------


@njit(cache=True, parallel=True)
def _pair_pass(
    v,
    m,
    H,
    rho,
    P,
    c,
    g_rho,
    g_P,
    g_v,
    dcond,
    start,
    nbr,
    dx,
    r,
    n_real,
    dim,
    kid,
    gamma,
    rsolver,
    tol,
    max_iter,
    v2,
    hg_factor,
    kk,
    order,
    adke,
    c_iso,
    rho_ref,
    e,
    beta,
    energy,
    blocks,
    acc,
    sig,
    flux,
    states,
    counts,
):
    """Each unordered pair's Riemann problem, once, at its owner entry k, and
    its force on both particles.

    flux[k] = (pf, pfv, kc): pf = P* F, pfv = P* F v* with F = V2(H_R) W'_R + V2(H_L) W'_L (the
    bracket's magnitude along e, <= 0) for left = row particle i, right = j,
    e = (x_j - x_i)/r; kc the ADKE coefficient; states[k] the reconstructed
    (rho_L, u_L, P_L, rho_R, u_R, P_R); both only when they have rows (the
    diagnostics' replay), and at owner entries only; counts[i] the per-row
    tallies (pairs, first order, v slopes zeroed, limited, vacuum).

    The pair's terms go to both particles as they are made: row block b
    (rows blocks[b] to blocks[b + 1], a fixed number of blocks whatever the
    thread count, so the sums' order and the results do not depend on it)
    adds them into acc[b] (a_i's components, then de_i/dt) and takes the
    signal speed's maximum into sig[b]; ``_reduce`` sums the blocks in order.
    With i the pair's left particle and e = (x_j - x_i)/r:
    a_i += m_j P* F e, a_j -= m_i P* F e; de_i/dt += m_j (P* F v* - P* F v_i.e),
    de_j/dt -= m_i (P* F v* - P* F v_j.e) (+ ADKE's m_j kc (e_i - e_j) and its
    mirror). Only real particles (index < n_real) take terms.
    """
    store = states.shape[0] > 0
    wflux = flux.shape[0] > 0
    # Per-particle reciprocals, once per particle instead of per pair: the
    # force kernel's 1/(kk H) and 1/(kk H)^(d+1) and the specific volume 1/rho.
    ntot = H.shape[0]
    isk = np.empty(ntot)
    iskp = np.empty(ntot)
    vol = np.empty(ntot)
    for j in prange(ntot):
        isk[j] = 1.0 / (kk * H[j])
        iskp[j] = isk[j] ** (dim + 1)
        vol[j] = 1.0 / rho[j]
    for b in prange(blocks.shape[0] - 1):
        A = acc[b]
        S = sig[b]
        for q in range(n_real):
            for d in range(dim + 1):
                A[q, d] = 0.0
            S[q] = 0.0
        for i in range(blocks[b], blocks[b + 1]):
            n_pair = 0
            n_first = 0
            n_vzero = 0
            n_lim = 0
            n_vac = 0
            # Entries of neighbours below i never own their pair, and come first
            # (a row is sorted by neighbour index): start at the first j >= i.
            lo = start[i]
            hi = start[i + 1]
            while lo < hi:
                mid = (lo + hi) // 2
                if nbr[mid] < i:
                    lo = mid + 1
                else:
                    hi = mid
            # Row i's values, and its sums, in locals for the whole row: the
            # loop writes into A, which the compiler cannot tell apart from
            # the arrays it reads, so it would load them again (and load and
            # store A[i] and S[i]) at every pair. Only earlier rows add into
            # A[i] (a row owns pairs with j >= i), so A[i] is read once here
            # and written once after the row; a periodic self-image (j == i)
            # adds its j-side terms into the same locals. The additions are
            # those of every term through A, in the same order: the same bits.
            Hi = H[i]
            ci = c[i]
            mi = m[i]
            rhoi = rho[i]
            Pi = P[i]
            voli = vol[i]
            iski = isk[i]
            iskpi = iskp[i]
            vi0 = v[i, 0]
            vi1 = v[i, 1] if dim > 1 else 0.0
            vi2 = v[i, 2] if dim > 2 else 0.0
            ai0 = A[i, 0]
            ai1 = A[i, 1] if dim > 1 else 0.0
            ai2 = A[i, 2] if dim > 2 else 0.0
            aie = A[i, dim]
            si = S[i]
            for k in range(lo, start[i + 1]):
                j = nbr[k]
                if not _owner(i, j, k, dx, dim):
                    continue  # the pair's owner entry gives both particles its terms
                if wflux:
                    flux[k, 0] = 0.0
                    flux[k, 1] = 0.0
                    flux[k, 2] = 0.0
                rij = r[k]
                HL = Hi
                HR = H[j]
                if rij <= 0.0 or rij >= kk * max(HL, HR):
                    continue
                n_pair += 1
                inv = -1.0 / rij  # e from left (i) to right (j): -dx/r
                e0 = dx[k, 0] * inv
                e1 = dx[k, 1] * inv if dim > 1 else 0.0
                e2 = dx[k, 2] * inv if dim > 2 else 0.0
                rhoL = rhoi
                rhoR = rho[j]
                uL = vi0 * e0
                if dim > 1:
                    uL += vi1 * e1
                if dim > 2:
                    uL += vi2 * e2
                uR = _dot_e(v, j, e0, e1, e2, dim)
                PL = Pi
                PR = P[j]
                if order == 2:
                    if min(ci, c[j]) < 3.0 * (uL - uR):
                        n_first += 1  # a shock between them: first order
                    else:
                        half = 0.5 * rij
                        lim = False
                        sL = _ete(g_v, i, e0, e1, e2, dim)
                        sR = _ete(g_v, j, e0, e1, e2, dim)
                        if sL * sR < 0.0:
                            n_vzero += 1
                        else:
                            uLs = uL + sL * half
                            uRs = uR - sR * half
                            if _in_range(uLs, uL, uR) and _in_range(uRs, uL, uR):
                                uL = uLs
                                uR = uRs
                            else:
                                lim = True
                        rLs = rhoL + _dot_e(g_rho, i, e0, e1, e2, dim) * half
                        rRs = rhoR - _dot_e(g_rho, j, e0, e1, e2, dim) * half
                        pLs = PL + _dot_e(g_P, i, e0, e1, e2, dim) * half
                        pRs = PR - _dot_e(g_P, j, e0, e1, e2, dim) * half
                        if _in_range(rLs, rhoL, rhoR) and _in_range(rRs, rhoL, rhoR):
                            rhoL = rLs
                            rhoR = rRs
                        else:
                            lim = True
                        if _in_range(pLs, PL, PR) and _in_range(pRs, PL, PR):
                            PL = pLs
                            PR = pRs
                        else:
                            lim = True
                        if lim:
                            n_lim += 1
                if rsolver == 0:
                    ps, us = star_pu(rhoL, uL, PL, rhoR, uR, PR, gamma, tol, max_iter)
                elif rsolver == 1:
                    ps, us = hllc_pu(rhoL, uL, PL, rhoR, uR, PR, gamma)
                else:  # ISOTHERMAL: P may be negative; no vacuum forms
                    rs, us = star_isothermal(rhoL, uL, rhoR, uR, c_iso, tol, max_iter)
                    ps = c_iso * c_iso * (rs - rho_ref)
                if ps == 0.0 and rsolver != ISOTHERMAL:
                    n_vac += 1
                if store:
                    states[k, 0] = rhoL
                    states[k, 1] = uL
                    states[k, 2] = PL
                    states[k, 3] = rhoR
                    states[k, 4] = uR
                    states[k, 5] = PR
                # V2 interpolation of 1/rho (unreconstructed particle densities)
                VL = voli
                VR = vol[j]
                VpL = 0.0
                VpR = 0.0
                if v2 == 2:
                    VpL = -_dot_e(g_rho, i, e0, e1, e2, dim) * VL * VL
                    VpR = -_dot_e(g_rho, j, e0, e1, e2, dim) * VR * VR
                if v2 == 0:  # delta: each kernel carries its own particle's 1/rho^2
                    V2R = VR * VR
                    V2L = VL * VL
                else:
                    V2R = _v2(v2, hg_factor * HR, VL, VR, VpL, VpR, rij)
                    V2L = _v2(v2, hg_factor * HL, VL, VR, VpL, VpR, rij)
                F = (V2R * dw_q(rij * isk[j], dim, kid) * iskp[j]
                     + V2L * dw_q(rij * iski, dim, kid) * iskpi)
                pf = ps * F
                pfv = ps * F * us
                kc = 0.0
                if adke:
                    Fbar = 0.5 * (
                        dw_q(rij / HL, dim, kid) / HL ** (dim + 1)
                        + dw_q(rij / HR, dim, kid) / HR ** (dim + 1)
                    )
                    kc = (dcond[i] + dcond[j]) * Fbar / (0.5 * (rho[i] + rho[j]) * rij)
                if wflux:
                    flux[k, 0] = pf
                    flux[k, 1] = pfv
                    flux[k, 2] = kc
                # Both particles' terms (e0, e1, e2 point from i to j).
                vr = 0.0
                vr += (vi0 - v[j, 0]) * dx[k, 0]
                if dim > 1:
                    vr += (vi1 - v[j, 1]) * dx[k, 1]
                if dim > 2:
                    vr += (vi2 - v[j, 2]) * dx[k, 2]
                sg = signal_term(vr * -inv, ci, c[j], beta)
                si = max(si, sg)
                mi_pf = m[j] * pf
                ai0 += mi_pf * e0
                vie = vi0 * e0
                if dim > 1:
                    ai1 += mi_pf * e1
                    vie += vi1 * e1
                if dim > 2:
                    ai2 += mi_pf * e2
                    vie += vi2 * e2
                if energy:
                    aie += m[j] * (pfv - pf * vie)
                    if adke:
                        aie += m[j] * kc * (e[i] - e[j])
                if j == i:  # a periodic self-image: its j side is row i's too
                    si = max(si, sg)
                    mj_pf = mi * pf
                    ai0 -= mj_pf * e0
                    vje = vi0 * e0
                    if dim > 1:
                        ai1 -= mj_pf * e1
                        vje += vi1 * e1
                    if dim > 2:
                        ai2 -= mj_pf * e2
                        vje += vi2 * e2
                    if energy:
                        aie -= mi * (pfv - pf * vje)
                        if adke:
                            aie += mi * kc * (e[j] - e[i])
                elif j < n_real:
                    S[j] = max(S[j], sg)
                    mj_pf = mi * pf
                    A[j, 0] -= mj_pf * e0
                    vje = v[j, 0] * e0
                    if dim > 1:
                        A[j, 1] -= mj_pf * e1
                        vje += v[j, 1] * e1
                    if dim > 2:
                        A[j, 2] -= mj_pf * e2
                        vje += v[j, 2] * e2
                    if energy:
                        A[j, dim] -= mi * (pfv - pf * vje)
                        if adke:
                            A[j, dim] += mi * kc * (e[j] - e[i])
            A[i, 0] = ai0
            if dim > 1:
                A[i, 1] = ai1
            if dim > 2:
                A[i, 2] = ai2
            A[i, dim] = aie
            S[i] = si
            counts[i, 0] = n_pair
            counts[i, 1] = n_first
            counts[i, 2] = n_vzero
            counts[i, 3] = n_lim
            counts[i, 4] = n_vac


# --------------------------------------------------------------------------------------
# Pass 3: the row blocks' sums
# --------------------------------------------------------------------------------------


@njit(cache=True, parallel=True)
def _reduce(acc, sig, c, n_real, dim, a, dedt, vsig):
    """a, de/dt and the signal speed from the pair pass's row blocks, summed in block order."""
    nb = acc.shape[0]
    for i in prange(n_real):
        for d in range(dim):
            t = 0.0
            for b in range(nb):
                t += acc[b, i, d]
            a[i, d] = t
        t = 0.0
        best = c[i]
        for b in range(nb):
            t += acc[b, i, dim]
            best = max(best, sig[b, i])
        dedt[i] = t
        vsig[i] = best


# --------------------------------------------------------------------------------------
# Diagnostics: iterations of the exact solver, replayed on the last pass's states
# --------------------------------------------------------------------------------------


@njit(cache=True, parallel=True)
def _iterations(states, pf, gamma, tol, max_iter, out):
    """Newton iterations star_pu took per pair: the least cap that reproduces
    its answer (0 for two rarefactions, solved in closed form)."""
    for k in prange(states.shape[0]):
        out[k] = -1
        if pf[k] == 0.0 or not states[k, 0] > 0.0:
            continue
        s = states[k]
        p_ref, u_ref = star_pu(s[0], s[1], s[2], s[3], s[4], s[5], gamma, tol, max_iter)
        for n in range(max_iter + 1):
            p, u = star_pu(s[0], s[1], s[2], s[3], s[4], s[5], gamma, tol, n)
            if p == p_ref and u == u_ref:
                out[k] = n
                break


# --------------------------------------------------------------------------------------
# Scheme interface
# --------------------------------------------------------------------------------------


def _ghost_tensor(sim, G: np.ndarray) -> np.ndarray:
    """Extend dv_b/dx_a to mirror ghosts: a component flips when exactly one of a, b is 0."""
    Ge = sim.ghost(G)
    if Ge.shape[0] > G.shape[0] and G.shape[1] > 1:
        Ge = Ge.copy()
        Ge[sim.n :, 0, 1:] *= -1.0
        Ge[sim.n :, 1:, 0] *= -1.0
    return Ge


def forces(sim, nl, params: Params, a, dedt, vsig) -> float:
    n, dim = sim.n, sim.dim
    need_grad = params.order == 2 or params.v2 == 2 or params.adke
    if need_grad:
        g_rho = np.zeros((n, dim))
        g_P = np.zeros((n, dim))
        g_v = np.zeros((n, dim, dim))
        div_v = np.zeros(n)
        _gradients(
            sim.ve,
            sim.me,
            sim.He,
            sim.rhoe,
            sim.Pe,
            nl.start,
            nl.nbr,
            nl.dx,
            nl.r,
            n,
            dim,
            sim.kid,
            g_rho,
            g_P,
            g_v,
            div_v,
            np.empty((n if dim == 3 else 0, dim, 3 * dim + 2)),  # 1D, 2D: scalar rows
        )
        params.state["grad_rho"] = g_rho
        params.state["grad_P"] = g_P
        g_rho_e = sim.ghost_vector(g_rho)
        g_P_e = sim.ghost_vector(g_P)
        g_v_e = _ghost_tensor(sim, g_v)
    else:
        g_rho_e = g_P_e = np.zeros((1, dim))
        g_v_e = np.zeros((1, dim, dim))
        div_v = np.zeros(n)
    if params.adke:
        h = 0.5 * sim.H  # PySPH's / Puri & Ramachandran's h (support 2h)
        dcond = params.g1 * h * sim.c + params.g2 * h * h * (np.abs(div_v) - div_v)
        dcond_e = sim.ghost(dcond)
    else:
        dcond_e = np.zeros(1)
    st = params.state
    blocks, acc, sig = _block_buffers(st, n, dim)
    counts = np.zeros((n, 5), dtype=np.int64)
    # The pair pass's inputs: kept so that diagnostics can replay this pass
    # with its states stored (the run itself does not store them).
    inputs = (sim.ve, sim.me, sim.He, sim.rhoe, sim.Pe, sim.ce, g_rho_e, g_P_e, g_v_e, dcond_e,
              nl.start, nl.nbr, nl.dx, nl.r, n, dim, sim.kid, params.gamma, params.rsolver,
              params.tol, params.max_iter, params.v2, params.hg_factor, params.kk,
              params.order, params.adke, params.c_iso, params.rho_ref, sim.ee, params.beta,
              sim.energy, blocks, acc, sig)
    _pair_pass(*inputs, _NO_FLUX, _NO_STATES, counts)
    _reduce(acc, sig, sim.ce, n, dim, a, dedt, vsig)
    tot = counts.sum(axis=0)
    st["pairs"] += int(tot[0])
    st["first_order"] += int(tot[1])
    st["v_zeroed"] += int(tot[2])
    st["limited"] += int(tot[3])
    st["vacuum"] += int(tot[4])
    st["evaluations"] += 1
    st["last_inputs"] = inputs
    return np.inf


# The pair pass's flux and states arguments when they are not wanted (the run's own passes).
_NO_FLUX = np.empty((0, 3))
_NO_STATES = np.empty((0, 6))
#: Row blocks of the pair pass, each with its own sums: a fixed number, not
#: the thread count, so that a run's sums (and results) are the same on any
#: number of threads; 8 keeps 2 to 8 threads busy, at 8 x n x (dim + 2)
#: doubles of sums (10 MB on KH 200^2).
N_BLOCKS = 8


def _block_buffers(st: dict, n: int, dim: int):
    """(blocks, acc, sig): the row blocks' bounds and their sums' storage
    (kept while n is). The blocks are equal numbers of rows, not of list
    entries: a kept list (skin) and a fresh one hold the same pairs in the
    same order, and bounds from the entries would differ between them and
    change the sums' order."""
    got = st.get("sums")
    if got is None or got[1].shape[1:] != (n, dim + 1):
        blocks = np.linspace(0, n, N_BLOCKS + 1).round().astype(np.int64)
        got = (blocks, np.empty((N_BLOCKS, n, dim + 1)), np.empty((N_BLOCKS, n)))
        st["sums"] = got
    return got


def after_drift(sim, params, dt) -> None:
    return None


def extra_energy(sim, params) -> float:
    return 0.0


def diagnostics(sim, params: Params) -> dict:
    """Pair-loop numbers for the run's JSON.

    Fractions are of all interacting pairs over all force evaluations:
    ``first_order_fraction`` (the i02 shock criterion fired),
    ``v_slope_zeroed_fraction`` (velocity slopes of opposite sign),
    ``limited_fraction`` (some reconstructed value left the pair's range),
    ``vacuum_fraction`` (the solver returned P* = 0). ``riemann_iters_*_last``:
    iterations of the exact solver per pair in the last force evaluation,
    replayed from its states (star_pu does not return its count); the run's
    passes do not store them (48 bytes per entry per step), so the last
    pass is run again here, from its kept inputs, with its states stored:
    the same pass on the same arrays, so the same states.
    """
    st = params.state
    pairs = max(st["pairs"], 1)
    out = {
        "pairs_per_evaluation": st["pairs"] / max(st["evaluations"], 1),
        "first_order_fraction": st["first_order"] / pairs,
        "v_slope_zeroed_fraction": st["v_zeroed"] / pairs,
        "limited_fraction": st["limited"] / pairs,
        "vacuum_fraction": st["vacuum"] / pairs,
    }
    if params.rsolver == 0 and "last_inputs" in st:
        inputs = st["last_inputs"]
        npairs = inputs[11].shape[0]
        flux = np.zeros((npairs, 3))  # _iterations skips entries with pf == 0
        states = np.empty((npairs, 6))
        pf = flux[:, 0]
        blocks, acc, sig = inputs[-3:]
        _pair_pass(*inputs[:-2], acc.copy(), sig.copy(), flux, states,
                   np.zeros((inputs[14], 5), dtype=np.int64))
        it = np.empty(npairs, dtype=np.int64)
        _iterations(states, pf, params.gamma, params.tol, params.max_iter, it)
        it = it[it > 0]
        out["riemann_iters_mean_last"] = float(it.mean()) if it.size else 0.0
        out["riemann_iters_max_last"] = int(it.max()) if it.size else 0
    return out


def snapshot_fields(sim, params: Params) -> dict:
    st = params.state
    if "grad_rho" not in st:
        return {}
    return {
        "DensityGradients": (
            st["grad_rho"],
            "renormalised SPH gradient of rho (GSPH reconstruction)",
        ),
        "PressureGradients": (st["grad_P"], "renormalised SPH gradient of P (GSPH reconstruction)"),
    }
