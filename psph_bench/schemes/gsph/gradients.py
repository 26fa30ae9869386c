"""GSPH's first pass: renormalised SPH gradients of rho, P and v (and div v),
which the second-order reconstruction, the cubic V^2 and ADKE read."""

from __future__ import annotations

from numba import njit, prange

from psph_bench.kernels import dw_q

# --------------------------------------------------------------------------------------
# Pass 1: gradients (renormalised SPH estimate)
# --------------------------------------------------------------------------------------


@njit(cache=True, inline="always")
def _gradient_row_1d(i, v, m, H, rho, P, start, nbr, dx, r, kid, g_rho, g_P, g_v, div_v):
    """The 1D case of :func:`gradients` in scalars (M_i is a number)."""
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
    """The 2D case of :func:`gradients` in scalars: the same sums, products and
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
def gradients(v, m, H, rho, P, start, nbr, dx, r, n_real, dim, kid, g_rho, g_P, g_v, div_v, work):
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
