"""Density and smoothing length solved together (Price 2012, section 2.4).

H_i = eta_H (m_i / rho_i)^(1/d) and rho_i = sum_j m_j W(r_ij, H_i) are solved by
Newton iteration per particle (clamped steps, bisection fallback), which also
gives the grad-h term Omega_i = 1 - (dH_i/drho_i) sum_j m_j dW_ij/dH_i.
The self term is included; periodic self-images arrive from the neighbour list.
"""

from __future__ import annotations

from numba import njit, prange

from psph_bench.kernels import V_D, dw_q, hpow, w_q


def eta_for_neighbours(n_ngb: float, dim: int) -> float:
    """eta_H such that N_ngb = n V_d H^d for H = eta_H (m/rho)^(1/d)."""
    return (n_ngb / V_D[dim]) ** (1.0 / dim)


@njit(cache=True, inline="always")
def _sums(i, H, m, start, nbr, r, dim, kid):
    """rho_sum and d rho_sum / dH at particle i for support H (self included),
    and the count of list entries inside it (q < 1: the neighbour count).

    W = w_q(q)/H^d and dW/dH = -(d w_q + q dw_q)/H^(d+1) (kernels.dWdH): the
    sums are taken over m_j w_q and m_j (d w_q + q dw_q) and scaled once,
    with q = r/H as r times 1/H, so the loop holds no division.
    """
    iH = 1.0 / H
    w0 = w_q(0.0, dim, kid)
    sw = m[i] * w0
    sd = m[i] * (dim * w0)  # q dw_q vanishes at q = 0
    inside = 0
    for k in range(start[i], start[i + 1]):
        q = r[k] * iH
        if q < 1.0:
            inside += 1
            mj = m[nbr[k]]
            w = w_q(q, dim, kid)
            sw += mj * w
            sd += mj * (dim * w + q * dw_q(q, dim, kid))
    iHd = 1.0 / hpow(H, dim)
    return sw * iHd, -sd * iHd * iH, inside


@njit(cache=True, parallel=True)
def solve_density(m, H, H_search, H_cover, H_lo, H_hi, start, nbr, r, n_real, dim, kid, eta,
                  tol, max_iter, rho_out, omega_out, iters_out, flag_out, count_out):
    """Newton solve of (rho_i, H_i) for the first n_real particles, in place on H.

    H_search bounds the iterates (the step's search radius); the list need
    only hold the pairs within H_cover <= H_search (inf: no check, the list
    reaches H_search): an iterate beyond
    H_cover_i stops particle i with flag 4, and the caller solves again on a
    list that covers H_search. Iterates and sums do not depend on how far
    the list reaches beyond them (pairs outside the support are skipped, the
    rest summed in the row's order), so that second solve, and any solve
    without flag 4, is bit for bit the solve on a list built at H_search.

    flag_out[i]: 0 converged, 1 at an H bound, 2 needs a wider neighbour
    search (H_i reached H_search_i), 3 bisection used, 4 an iterate beyond
    H_cover_i (H[i] and the outputs of i are then left unset). count_out[i]:
    the entries inside the final H_i (the run's neighbour count, taken here
    because this pass reads every entry anyway; a pass of its own was 2 % of
    an MPM step).
    """
    for i in prange(n_real):
        h = H[i]
        hmax = min(H_hi[i], H_search[i])
        hmin = H_lo[i]
        hcov = H_cover[i]
        flag = 0
        it = 0
        converged = False
        rho = 0.0
        drho = 0.0
        inside = 0
        hn = h
        short = False
        while it < max_iter:
            it += 1
            if h > hcov:
                short = True
                break
            rho, drho, inside = _sums(i, h, m, start, nbr, r, dim, kid)
            rho_h = m[i] * (eta / h) ** dim
            f = rho - rho_h
            df = drho + dim * rho_h / h
            # A non-positive slope (clustered start): step toward the root's side.
            hn = h - f / df if df > 0.0 else (0.8 * h if f > 0.0 else 1.2 * h)
            hn = min(max(hn, 0.8 * h), 1.2 * h)
            hn = min(max(hn, hmin), hmax)
            if abs(hn - h) < tol * h:
                # Converged: keep this h, whose sums are in hand (its Newton
                # step is below tol h), rather than pay for them again at hn.
                converged = True
                break
            h = hn
        if not converged and not short and hmax > hcov:
            short = True  # bisection may sample anywhere up to hmax
        if short:
            iters_out[i] = it
            flag_out[i] = 4
            continue
        if not converged:
            # f(H) = rho_sum(H) - m (eta/H)^d increases with H: bisect.
            lo, hi = hmin, hmax
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                rho, drho, inside = _sums(i, mid, m, start, nbr, r, dim, kid)
                if rho - m[i] * (eta / mid) ** dim > 0.0:
                    hi = mid
                else:
                    lo = mid
                it += 1
                if hi - lo < tol * mid:
                    break
            h = 0.5 * (lo + hi)
            hn = h
            flag = 3
            rho, drho, inside = _sums(i, h, m, start, nbr, r, dim, kid)
        # Bounds are judged on the step Newton proposed (hn): an h within tol
        # of a bound whose step is clamped there has not found the root.
        if hn >= H_search[i] * (1.0 - 1e-12) and H_search[i] < H_hi[i]:
            flag = 2
        elif hn <= hmin * (1.0 + 1e-9) or hn >= H_hi[i] * (1.0 - 1e-9):
            flag = 1
        H[i] = h
        rho_out[i] = rho
        omega_out[i] = 1.0 + h / (dim * rho) * drho
        iters_out[i] = it
        flag_out[i] = flag
        count_out[i] = inside
