"""GSPH's pair pass (one Riemann problem per unordered pair, added to both
particles in row blocks), the blocks' reduction, and the replay of the exact
solver's iterations for the diagnostics. The package docstring
(``psph_bench.schemes.gsph``) gives the equations and the loop's order."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from psph_bench.dissipation import signal_term
from psph_bench.exact.riemann import hllc_pu, star_isothermal, star_pu
from psph_bench.kernels import dw_q

#: The solver id of the linear EOS's exact (isothermal) Riemann problem: not
#: a ``gsph.riemann`` choice, the EOS selects it (``gsph.RIEMANN_IDS`` holds
#: the choices, 0 exact and 1 HLLC).
ISOTHERMAL = 2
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
def v2_integral(v2, hG, VL, VR, VpL, VpR, r):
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
def owner(i, j, k, dx, dim):
    """Does row i's entry k compute the pair (i lower index, or a self-image with dx < 0)?"""
    if j != i:
        return j > i
    # periodic self-image: the entry whose dx is lexicographically negative owns it
    for d in range(dim):
        if dx[k, d] != 0.0:
            return dx[k, d] < 0.0
    return False


# --------------------------------------------------------------------------------------
# Pass 2: one Riemann problem per unordered pair
# --------------------------------------------------------------------------------------


@njit(cache=True, parallel=True)
def pair_pass(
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
    signal speed's maximum into sig[b]; ``reduce_blocks`` sums the blocks in order.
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
                if not owner(i, j, k, dx, dim):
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
                    V2R = v2_integral(v2, hg_factor * HR, VL, VR, VpL, VpR, rij)
                    V2L = v2_integral(v2, hg_factor * HL, VL, VR, VpL, VpR, rij)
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
def reduce_blocks(acc, sig, c, n_real, dim, a, dedt, vsig):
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
def riemann_iterations(states, pf, gamma, tol, max_iter, out):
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
