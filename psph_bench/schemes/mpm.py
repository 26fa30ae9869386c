"""MPM: Price (2012) variational SPH with grad-h terms (paper eq. 10).

Momentum: dv_i/dt = -sum_j m_j [P_i/(Omega_i rho_i^2) grad_i W_ij(H_i)
+ P_j/(Omega_j rho_j^2) grad_i W_ij(H_j)] + artificial viscosity; energy:
de_i/dt = P_i/(Omega_i rho_i^2) sum_j m_j v_ij . grad_i W_ij(H_i) + viscous
heating + artificial conductivity (Price 2008). Parameters: ``mpm.alpha``,
``mpm.beta`` (2, as Price's code), ``mpm.alpha_u`` (0.1 as PySPH: Price 2008's
1 over-conducts in shock tubes, see the report's dissipation study).

Viscosity switch (``mpm.switch``). ``none`` (the default): one fixed
alpha = ``mpm.alpha`` for every pair. ``morris_monaghan``: a per-particle
alpha_i (Morris & Monaghan 1997) between ``mpm.alpha_min`` and
alpha_max = ``mpm.alpha``, evolved by

    d alpha_i/dt = -(alpha_i - alpha_min)/tau_i + S_i,
    S_i = max(-div v_i, 0) (alpha_max - alpha_i),
    tau_i = h_i / (C c_i),  h_i = H_i / 2 (the time step's h),  C = ``mpm.switch_decay``,

with the SPH divergence div v_i = -1/(Omega_i rho_i) sum_j m_j v_ij . grad_i W_ij(H_i)
taken in the force loop. The pair term uses alpha_ij = (alpha_i + alpha_j)/2
(ghosts carry their source's alpha), so it stays symmetric and momentum and
energy are conserved as with a fixed alpha. alpha_i starts at alpha_max: a
shock tube starts from a discontinuity, which needs full viscosity from the
first step (starting at alpha_min, the source would need a few h/c to build
alpha up, and the initial jump would ring meanwhile); where nothing is
compressed alpha_i then decays to alpha_min in a few tau. The update is in
:func:`after_drift`. One compiled force loop serves both, the switch being a
runtime flag like ``energy``: off, the divergence is not evaluated and the
pair alpha is the scalar ``mpm.alpha`` (the fixed-alpha numbers, bit for
bit). P-SPH keeps a fixed alpha = ``mpm.alpha`` whatever ``mpm.switch`` says.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, prange

from psph_bench.dissipation import conduction, signal_term, viscosity
from psph_bench.errors import Infeasible
from psph_bench.kernels import dw_q

NAME = "mpm"
LABEL = "MPM"
PAPER = "Price (2012) variational SPH, grad-h, AV + AC (Perea & Cordero eq. 10)"
KAPPA = 1.0
SWITCHES = ("none", "morris_monaghan")
DISSIPATION_KERNELS = ("mean", "hbar")

# Placeholder for the per-particle arrays the switch-off path never reads.
_UNUSED = np.zeros(0)


class Params(NamedTuple):
    alpha: float          # fixed alpha (switch off) or alpha_max (switch on)
    beta: float
    alpha_u: float
    switch: str = "none"
    alpha_min: float = 0.1
    switch_decay: float = 0.1
    hbar_kernel: bool = False  # mpm.dissipation_kernel == "hbar"
    # Switch state, real particles only (length 0 with the switch off);
    # the arrays are mutated in place, the tuple is never rebuilt.
    alpha_i: np.ndarray = _UNUSED    # per-particle alpha_i
    div: np.ndarray = _UNUSED        # div v_i at the last force evaluation
    compress: np.ndarray = _UNUSED   # max(-div v_i, 0) at the last force evaluation
    inv_tau: np.ndarray = _UNUSED    # 1/tau_i = C c_i / h_i at the last force evaluation

    @property
    def switch_on(self) -> bool:
        return self.switch != "none"


def setup(cfg: dict, sim) -> Params:
    c = cfg["mpm"]
    alpha, beta, alpha_u = float(c["alpha"]), float(c["beta"]), float(c["alpha_u"])
    switch = str(c["switch"])
    alpha_min, decay = float(c["alpha_min"]), float(c["switch_decay"])
    kernel = str(c["dissipation_kernel"])
    if kernel not in DISSIPATION_KERNELS:
        raise Infeasible(f"mpm.dissipation_kernel = {kernel!r} is not one of "
                         f"{', '.join(DISSIPATION_KERNELS)}")
    hbar = kernel == "hbar"
    if switch == "none":
        return Params(alpha, beta, alpha_u, switch, alpha_min, decay, hbar)
    if switch not in SWITCHES:
        raise Infeasible(f"mpm.switch = {switch!r} is not one of {', '.join(SWITCHES)}")
    if not 0.0 <= alpha_min <= alpha:
        raise Infeasible(f"mpm.alpha_min = {alpha_min:g} must lie in [0, mpm.alpha = "
                         f"{alpha:g}] (mpm.alpha is the switch's maximum)")
    if not decay > 0.0:
        raise Infeasible(f"mpm.switch_decay = {decay:g} must be > 0")
    n = sim.n
    return Params(alpha, beta, alpha_u, switch, alpha_min, decay, hbar,
                  alpha_i=np.full(n, alpha), div=np.zeros(n), compress=np.zeros(n),
                  inv_tau=np.zeros(n))


def force_kappa(params: Params) -> float:
    return KAPPA


@njit(cache=True, parallel=True)
def _gather(x, v, m, e, H, rho, omega, P, c, start, nbr, dx, r, n_real, dim, kid,
            alpha, beta, alpha_u, energy, switch, hbar, alpha_e, a, dedt, div, vsig):
    """The pair loop. ``switch``: pair alpha (alpha_e[i] + alpha_e[j])/2 from
    the extended per-particle ``alpha_e`` and div v_i written to ``div``;
    otherwise the scalar ``alpha`` and neither array is touched. ``hbar``:
    the dissipation terms' kernel gradient is taken at Hbar = (H_i + H_j)/2
    without Omega (PySPH's form) instead of the mean of the grad-h corrected
    gradients at H_i and H_j (schemes.md).

    ``dim`` is the kernel's dimension; vectors carry dx.shape[1] components
    (more than dim only in scene_cost's all-dimensions comparison, where the
    extra components are zero and the results are bit-identical)."""
    nv = dx.shape[1]
    for i in prange(n_real):
        Ai = P[i] / (omega[i] * rho[i] * rho[i])
        Hi1 = H[i] ** (dim + 1)
        du = 0.0
        dv = 0.0
        best = c[i]
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            rij = r[k]
            if rij <= 0.0 or rij >= max(H[i], H[j]):
                continue
            Fi = dw_q(rij / H[i], dim, kid) / Hi1
            Fj = dw_q(rij / H[j], dim, kid) / H[j] ** (dim + 1)
            Aj = P[j] / (omega[j] * rho[j] * rho[j])
            vr = 0.0
            for d in range(nv):
                vr += (v[i, d] - v[j, d]) * dx[k, d]
            vr /= rij
            best = max(best, signal_term(vr, c[i], c[j], beta))
            if hbar:
                Hb = 0.5 * (H[i] + H[j])
                Fbar = dw_q(rij / Hb, dim, kid) / Hb ** (dim + 1) if rij < Hb else 0.0
            else:
                Fbar = 0.5 * (Fi / omega[i] + Fj / omega[j])
            rho_bar = 0.5 * (rho[i] + rho[j])
            if switch:
                aij = 0.5 * (alpha_e[i] + alpha_e[j])
                dv += m[j] * vr * Fi
            else:
                aij = alpha
            acc, heat = viscosity(vr, c[i], c[j], rho_bar, aij, beta, Fbar)
            s = -m[j] * (Ai * Fi + Aj * Fj) + m[j] * acc
            for d in range(nv):
                a[i, d] += s * dx[k, d] / rij
            if energy:
                du += m[j] * (Ai * vr * Fi + heat
                              + conduction(e[i], e[j], P[i], P[j], rho_bar, alpha_u, Fbar))
        dedt[i] = du
        vsig[i] = best
        if switch:
            div[i] = -dv / (omega[i] * rho[i])


def _forces(x, v, m, e, H, rho, omega, P, c, start, nbr, dx, r, n_real, dim, kid,
            alpha, beta, alpha_u, energy, a, dedt):
    """The fixed-alpha force loop (the signature scene_cost.py times)."""
    _gather(x, v, m, e, H, rho, omega, P, c, start, nbr, dx, r, n_real, dim, kid,
            alpha, beta, alpha_u, energy, False, False, _UNUSED, a, dedt, _UNUSED,
            np.empty(n_real))


def forces(sim, nl, params: Params, a, dedt, vsig) -> float:
    on = params.switch_on
    alpha_e = sim.ghost(params.alpha_i) if on else _UNUSED
    _gather(sim.xe, sim.ve, sim.me, sim.ee, sim.He, sim.rhoe, sim.omegae, sim.Pe, sim.ce,
            nl.start, nl.nbr, nl.dx, nl.r, sim.n, sim.dim, sim.kid,
            params.alpha, params.beta, params.alpha_u, sim.energy, on, params.hbar_kernel,
            alpha_e, a, dedt,
            params.div if on else _UNUSED, vsig)
    if on:
        # Frozen coefficients of the alpha ODE for the next after_drift.
        np.maximum(-params.div, 0.0, out=params.compress)
        params.inv_tau[:] = params.switch_decay * sim.c / (0.5 * sim.H)
    return np.inf


def advance_alpha(alpha, compress, inv_tau, alpha_min, alpha_max, dt):
    """alpha after dt of d alpha/dt = -(alpha - alpha_min)/tau + D (alpha_max - alpha).

    D = max(-div v, 0) and 1/tau frozen over the step: a linear ODE with the
    exact solution alpha_eq + (alpha - alpha_eq) exp(-dt (1/tau + D)),
    alpha_eq = (alpha_min/tau + D alpha_max)/(1/tau + D), a convex combination
    of alpha_min and alpha_max. Unconditionally stable (any dt relaxes alpha
    monotonically toward alpha_eq, never past it); clipped to [alpha_min,
    alpha_max] against round-off. Where 1/tau + D = 0 (c = 0 and no
    compression) alpha is left as it is.
    """
    rate = inv_tau + compress
    safe = np.where(rate > 0.0, rate, 1.0)
    alpha_eq = np.where(rate > 0.0, (alpha_min * inv_tau + compress * alpha_max) / safe, alpha)
    out = alpha_eq + (alpha - alpha_eq) * np.exp(-dt * rate)
    return np.clip(out, alpha_min, alpha_max)


def after_drift(sim, params, dt) -> None:
    """Morris-Monaghan switch: advance alpha_i over the step (:func:`advance_alpha`)
    with D_i and tau_i from the force evaluation at the step's start; the
    force evaluation that follows uses the new alpha_i. Nothing with the
    switch off."""
    if not params.switch_on:
        return None
    params.alpha_i[:] = advance_alpha(params.alpha_i, params.compress, params.inv_tau,
                                      params.alpha_min, params.alpha, dt)
    return None


def extra_energy(sim, params) -> float:
    return 0.0


def diagnostics(sim, params) -> dict:
    if not params.switch_on:
        return {}
    al = params.alpha_i
    return {"alpha_i_min": float(al.min()), "alpha_i_mean": float(al.mean()),
            "alpha_i_max": float(al.max())}


def snapshot_fields(sim, params) -> dict:
    out = {"GradHTerms": (sim.omega, "grad-h correction Omega_i (Price 2012)")}
    if params.switch_on:
        out["ViscosityParameters"] = (
            params.alpha_i.copy(),
            "artificial viscosity alpha_i of the Morris-Monaghan switch")
    return out
