"""P-SPH's compiled pair terms and loops: the force pass (both couplings), the
literal coupling's potential energy, and the pair pushes of the hard-core
pre-pass and the incompressibility control (``control.py`` drives them)."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from psph_bench.dissipation import conduction, signal_term, viscosity
from psph_bench.kernels import dw_q

#: Relative force excess of eq. 16 beyond which the paper refuses a correction.
FORCE_EXCESS = 0.05


# ----------------------------------------------------------------------------
# Compiled pair terms and loops.


@njit(cache=True, inline="always")
def _f(q, a, b, B):
    s = q - a
    t = q - b
    return (4.0 / (s * s * s) - B / (t * t)) * (1.0 - q)


@njit(cache=True, inline="always")
def _df(q, a, b, B):
    s = q - a
    t = q - b
    g = 4.0 / (s * s * s) - B / (t * t)
    dg = -12.0 / (s * s * s * s) + 2.0 * B / (t * t * t)
    return dg * (1.0 - q) - g


@njit(cache=True, inline="always")
def _Phi(q, a, b, B):
    phi0 = 2.0 / ((q - a) * (q - a)) - B / (q - b)
    return (1.0 - q) * phi0 - 2.0 / (q - a) + 2.0 / (1.0 - a) + B * np.log((1.0 - b) / (q - b))


@njit(cache=True, inline="always")
def _dissipation(i, j, k, rij, vr, e, H, rho, omega, P, c, dim, kid, alpha, beta, alpha_u):
    """MPM's AV acceleration (per unit m_j, along e_ij) and heating + conduction of i."""
    Fi = dw_q(rij / H[i], dim, kid) / H[i] ** (dim + 1)
    Fj = dw_q(rij / H[j], dim, kid) / H[j] ** (dim + 1)
    Fbar = 0.5 * (Fi / omega[i] + Fj / omega[j])
    irho_bar = 2.0 / (rho[i] + rho[j])
    acc, heat = viscosity(vr, c[i], c[j], irho_bar, alpha, beta, Fbar)
    return acc, heat + conduction(e[i], e[j], P[i], P[j], irho_bar, alpha_u, Fbar)


@njit(cache=True, parallel=True)
def pair_forces(x, v, m, e, H, rho, omega, P, c, start, nbr, dx, r, n_real, dim, kid,
            literal, amp, a_core, b_core, B, alpha, beta, alpha_u, dissipation, energy,
            acc, dedt, stiff, qmin, jmin, vsig):
    """The P-SPH pair loop: the potential's force, MPM's dissipation, the
    stiffness sum and the closest pair of each row.

    Pressure coupling (``literal`` False, ``amp`` = A): every pair term is
    symmetric in (i, j), so i and j get opposite terms. Literal eq. 13
    (``literal`` True, ``amp`` = K): a_i = (1/m_i) sum_j K 5.25/(6 pi H_ij)
    f(q_ij) e_ij, and no work on e. One loop for both, so that the parts the
    couplings share (the closest pair, the signal speed, the dissipation) are
    written once; the branch is uniform over a run.
    """
    Kc = amp * 5.25 / (6.0 * np.pi)
    for i in prange(n_real):
        Ai = P[i] / (rho[i] * rho[i])
        du = 0.0
        kk = 0.0
        qm = np.inf
        jm = -1
        best = c[i]
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            rij = r[k]
            Hij = 0.5 * (H[i] + H[j])
            q = rij / Hij
            if q < qm:
                qm = q
                jm = j
            if rij <= 0.0 or rij >= max(H[i], H[j]):
                continue
            vr = 0.0
            for d in range(dim):
                vr += (v[i, d] - v[j, d]) * dx[k, d]
            vr /= rij
            best = max(best, signal_term(vr, c[i], c[j], beta))
            s = 0.0
            if q < 1.0 and q > a_core:
                if literal:
                    s = Kc * _f(q, a_core, b_core, B) / (Hij * m[i])
                    kk += abs(Kc * _df(q, a_core, b_core, B) / (Hij * Hij * m[i]))
                else:
                    Hd1 = Hij ** (dim + 1)
                    pij = Ai + P[j] / (rho[j] * rho[j])
                    G = amp * _f(q, a_core, b_core, B) / Hd1
                    s = m[j] * pij * G
                    kk += abs(m[j] * pij * amp * _df(q, a_core, b_core, B) / (Hd1 * Hij))
                    if energy:
                        du -= m[j] * Ai * G * vr
            if dissipation:
                av, heat = _dissipation(i, j, k, rij, vr, e, H, rho, omega, P, c, dim, kid,
                                        alpha, beta, alpha_u)
                s += m[j] * av
                if energy:
                    du += m[j] * heat
            for d in range(dim):
                acc[i, d] += s * dx[k, d] / rij
        dedt[i] = du
        vsig[i] = best
        stiff[i] = kk
        qmin[i] = qm
        jmin[i] = jm


@njit(cache=True, parallel=True)
def literal_potential(start, nbr, r, H, n_real, Kc, a_core, b_core, B, out):
    """Per-particle half of sum_j Kc Phi(q_ij) (each pair is seen from both sides)."""
    for i in prange(n_real):
        s = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            q = r[k] / (0.5 * (H[i] + H[j]))
            if q < 1.0 and q > a_core:
                s += _Phi(q, a_core, b_core, B)
        out[i] = 0.5 * Kc * s


@njit(cache=True, parallel=True)
def close_counts(start, nbr, r, H, n_real, q_target, xi, tol, out):
    """Close pairs per particle (the Jacobi averaging of the control)."""
    for i in prange(n_real):
        c = 0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            target = max(q_target * 0.5 * (H[i] + H[j]), xi)
            if 0.0 < r[k] < target * (1.0 - tol):
                c += 1
        out[i] = c


@njit(cache=True, parallel=True)
def pair_push(start, nbr, dx, r, m, v, H, n_real, q_target, xi, mass_weighted, fix_v,
               a_core, b_core, B, tol, dxo, dvo, count, beyond, degenerate, ncl, averaged):
    """Jacobi pair corrections: every listed pair closer than its target is set to it.

    Target distance: max(q_target (H_i+H_j)/2, xi) (pre-pass: xi = 0; control:
    q_target = 0). The separation
    deficit is shared by m_j/(m_i+m_j) (mass_weighted) or 1/2; with fix_v the
    approaching normal velocity is removed in the same shares (momentum kept).
    beyond counts pairs whose force f(r/H_ij) exceeds f(xi/H_ij) by more than 5 %.
    """
    dim = dx.shape[1]
    for i in prange(n_real):
        for d in range(dim):
            dxo[i, d] = 0.0
            dvo[i, d] = 0.0
        nc = 0
        nb = 0
        ndg = 0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            rij = r[k]
            Hij = 0.5 * (H[i] + H[j])
            target = max(q_target * Hij, xi)
            if rij >= target * (1.0 - tol):
                continue
            if rij <= 0.0:
                ndg += 1
                continue
            w = m[j] / (m[i] + m[j]) if mass_weighted else 0.5
            if averaged:
                # Position-based-dynamics averaging: a pair's correction is
                # divided by the larger close-pair count of its two particles
                # (the same factor on both sides keeps momentum), so a
                # crowded particle is not pushed by the sum of all its pairs.
                nj = ncl[j] if j < n_real else ncl[i]
                w = w / max(1, max(ncl[i], nj))
            g = w * (target - rij) / rij
            for d in range(dim):
                dxo[i, d] += g * dx[k, d]
            if fix_v:
                vr = 0.0
                for d in range(dim):
                    vr += (v[i, d] - v[j, d]) * dx[k, d]
                vr /= rij
                if vr < 0.0:
                    for d in range(dim):
                        dvo[i, d] -= w * vr * dx[k, d] / rij
                qx = xi / Hij
                qr = rij / Hij
                if qr <= a_core or qx <= a_core:
                    nb += 1
                else:
                    fx = _f(qx, a_core, b_core, B)
                    if _f(qr, a_core, b_core, B) > fx + FORCE_EXCESS * abs(fx):
                        nb += 1
            nc += 1
        count[i] = nc
        beyond[i] = nb
        degenerate[i] = ndg
