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
energy are conserved as with a fixed alpha. alpha_i starts at alpha_max
(``mpm.switch_start: max``, the default): a shock tube starts from a
discontinuity, which needs full viscosity from the first step (starting at
alpha_min, the source would need a few h/c to build alpha up, and the
initial jump would ring meanwhile); where nothing is compressed alpha_i then
decays to alpha_min in a few tau. A smooth start (Gresho, Kelvin--Helmholtz)
has no jump to ring, and those few tau of alpha_max damp the very flow being
measured (Gresho 64^2: L1(v_phi) 0.064 with it, 0.056 without), so
``switch_start: min`` starts alpha_i at alpha_min instead. ``switch_start:
zero`` starts it at 0, below the floor, as PySPH 1.0b2's ``GasDScheme`` does:
alpha_i then rises to alpha_min over its first tau and never falls below
where it was while it is under the floor (a start for comparing with PySPH,
not a default: it closes the gap to PySPH's Kelvin--Helmholtz growth and
widens the gap on Gresho, docs/scenes.md). The update is in
:func:`after_drift`. One compiled force loop serves both, the switch being a
runtime flag like ``energy``: off, the divergence is not evaluated and the
pair alpha is the scalar ``mpm.alpha`` (the fixed-alpha numbers, bit for
bit). P-SPH keeps a fixed alpha = ``mpm.alpha`` whatever ``mpm.switch`` says.

``cullen_dehnen`` (Cullen & Dehnen 2010, with Phantom's c_i as the signal
speed): alpha_i jumps to
alpha_loc,i = alpha_max h^2 A_i / (c_i^2 + h^2 A_i) where that is larger, else
relaxes toward max(alpha_loc,i, alpha_min) in tau_i = H_i/(C c_i) (h = H,
their support radius; C = 0.1 is their 2 l). A_i = xi_i
max(-d(div v_i)/dt, 0) grows with the rate of compression, so alpha rises as a
shock approaches and falls in steady compression (where Morris-Monaghan keeps
it high); xi_i, Balsara's ratio (div v)^2/((div v)^2 + |curl v|^2), keeps shear
from triggering it. d(div v)/dt is the time difference of div v between
successive force evaluations (as SPHENIX does), so alpha_loc lags one step.
"""

from __future__ import annotations

import math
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
SWITCHES = ("none", "morris_monaghan", "cullen_dehnen")
DISSIPATION_KERNELS = ("mean", "hbar")
#: Where the switch's alpha_i starts: alpha_max (``mpm.alpha``), alpha_min, or
#: 0 (PySPH's start, below the floor).
SWITCH_STARTS = ("max", "min", "zero")
#: The ``mpm.`` keys this scheme owns: the values they accept (config.py
#: checks them, and names them in its messages and in ``psph list --keys``).
CHOICES = {"switch": SWITCHES, "dissipation_kernel": DISSIPATION_KERNELS,
           "switch_start": SWITCH_STARTS}
#: Ranges (config.py's notation): negative coefficients would turn
#: dissipation into anti-diffusion.
RANGES = {"alpha": ">= 0", "beta": ">= 0", "alpha_u": ">= 0", "alpha_min": ">= 0",
          "switch_decay": "> 0"}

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
    compress: np.ndarray = _UNUSED   # max(-div v_i, 0) at the last force evaluation (M-M)
    inv_tau: np.ndarray = _UNUSED    # 1/tau_i = C c_i / h_i at the last force evaluation
    # Cullen-Dehnen only:
    curl: np.ndarray = _UNUSED       # |curl v_i| at the last force evaluation (dim >= 2)
    div_prev: np.ndarray = _UNUSED   # div v_i at the force evaluation before
    clock: np.ndarray = _UNUSED      # [t of div_prev] (NaN before the first evaluation)
    alpha_loc: np.ndarray = _UNUSED  # the shock indicator's alpha_loc,i

    @property
    def switch_on(self) -> bool:
        return self.switch != "none"

    @property
    def cd(self) -> bool:
        return self.switch == "cullen_dehnen"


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
    cd = switch == "cullen_dehnen"
    start = {"max": alpha, "min": alpha_min, "zero": 0.0}[c["switch_start"]]
    return Params(alpha, beta, alpha_u, switch, alpha_min, decay, hbar,
                  alpha_i=np.full(n, start), div=np.zeros(n),
                  compress=_UNUSED if cd else np.zeros(n), inv_tau=np.zeros(n),
                  curl=np.zeros(n) if cd and sim.dim > 1 else _UNUSED,
                  div_prev=np.zeros(n) if cd else _UNUSED,
                  clock=np.full(1, np.nan) if cd else _UNUSED,
                  alpha_loc=np.zeros(n) if cd else _UNUSED)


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
    gradients at H_i and H_j (docs/schemes.md).

    ``dim`` is the kernel's dimension; vectors carry dx.shape[1] components
    (more than dim only in scene_cost's all-dimensions comparison, where the
    extra components are zero and the results are bit-identical)."""
    nv = dx.shape[1]
    # Per-particle factors, formed once per particle rather than per pair:
    # 1/H, 1/H^(d+1), 1/Omega and P/(Omega rho^2). The pair loop then
    # multiplies where it divided (two divisions per pair are left, 1/r and
    # 1/rho_bar, against twelve before: on Gresho 64^2 the divisions were
    # about half of this loop's time).
    ntot = H.shape[0]
    # ... and every j-side value the pair loop reads, side by side in one row
    # per particle (an array of structs, as SWIFT keeps its particles): the
    # loop's loads of j then touch one or two cache lines, not one in each
    # of twelve arrays.
    PH, PIH, PIHP, PIOM, PA, PC, PRHO, PM, PE, PP, PAL, PV = range(12)
    pk = np.empty((ntot, PV + nv))
    for j in prange(ntot):
        pk[j, PH] = H[j]
        pk[j, PIH] = 1.0 / H[j]
        pk[j, PIHP] = 1.0 / H[j] ** (dim + 1)
        pk[j, PIOM] = 1.0 / omega[j]
        pk[j, PA] = P[j] / (omega[j] * rho[j] * rho[j])
        pk[j, PC] = c[j]
        pk[j, PRHO] = rho[j]
        pk[j, PM] = m[j]
        pk[j, PE] = e[j]
        pk[j, PP] = P[j]
        pk[j, PAL] = alpha_e[j] if switch else 0.0
        for d in range(nv):
            pk[j, PV + d] = v[j, d]
    for i in prange(n_real):
        Ai = pk[i, PA]
        Hi = H[i]
        iHi = pk[i, PIH]
        iHi1 = pk[i, PIHP]
        iomi = pk[i, PIOM]
        ci = c[i]
        rhoi = rho[i]
        ei = e[i]
        Pi = P[i]
        ali = pk[i, PAL]
        vi0 = v[i, 0]
        vi1 = v[i, 1] if nv > 1 else 0.0
        vi2 = v[i, 2] if nv > 2 else 0.0
        dx1 = 0.0
        dx2 = 0.0
        du = 0.0
        dv = 0.0
        best = ci
        # The row's sums in registers, not in a[i] (stored once at the end).
        a0 = a[i, 0]
        a1 = a[i, 1] if nv > 1 else 0.0
        a2 = a[i, 2] if nv > 2 else 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            rij = r[k]
            Hj = pk[j, PH]
            if rij <= 0.0 or rij >= max(Hi, Hj):
                continue
            ir = 1.0 / rij
            Fi = dw_q(rij * iHi, dim, kid) * iHi1
            Fj = dw_q(rij * pk[j, PIH], dim, kid) * pk[j, PIHP]
            dx0 = dx[k, 0]
            vr = (vi0 - pk[j, PV]) * dx0
            if nv > 1:
                dx1 = dx[k, 1]
                vr += (vi1 - pk[j, PV + 1]) * dx1
            if nv > 2:
                dx2 = dx[k, 2]
                vr += (vi2 - pk[j, PV + 2]) * dx2
            vr *= ir
            cj = pk[j, PC]
            best = max(best, signal_term(vr, ci, cj, beta))
            if hbar:
                Hb = 0.5 * (Hi + Hj)
                Fbar = dw_q(rij / Hb, dim, kid) / Hb ** (dim + 1) if rij < Hb else 0.0
            else:
                Fbar = 0.5 * (Fi * iomi + Fj * pk[j, PIOM])
            irho_bar = 2.0 / (rhoi + pk[j, PRHO])
            if switch:
                aij = 0.5 * (ali + pk[j, PAL])
                dv += pk[j, PM] * vr * Fi
            else:
                aij = alpha
            acc, heat = viscosity(vr, ci, cj, irho_bar, aij, beta, Fbar)
            mj = pk[j, PM]
            s = (mj * (acc - (Ai * Fi + pk[j, PA] * Fj))) * ir
            a0 += s * dx0
            if nv > 1:
                a1 += s * dx1
            if nv > 2:
                a2 += s * dx2
            if energy:
                du += mj * (Ai * vr * Fi + heat
                            + conduction(ei, pk[j, PE], Pi, pk[j, PP], irho_bar, alpha_u, Fbar))
        a[i, 0] = a0
        if nv > 1:
            a[i, 1] = a1
        if nv > 2:
            a[i, 2] = a2
        dedt[i] = du
        vsig[i] = best
        if switch:
            div[i] = -dv * iomi / rhoi


@njit(cache=True, parallel=True)
def _curl(v, m, H, rho, omega, start, nbr, dx, r, n_real, dim, kid, curl):
    """|curl v_i| = |sum_j m_j v_ij x grad_i W_ij(H_i)| / (Omega_i rho_i), the
    estimator of the force loop's div v, for the Cullen-Dehnen switch's shear
    limiter in 2D/3D. A pass of its own, so the force loop every other run
    takes carries none of it (inside that loop it cost MPM's Sod 2-3 %)."""
    nv = dx.shape[1]
    for i in prange(n_real):
        Hi1 = H[i] ** (dim + 1)
        w0 = 0.0
        w1 = 0.0
        w2 = 0.0
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            rij = r[k]
            if rij <= 0.0 or rij >= H[i]:
                continue
            g = m[j] * dw_q(rij / H[i], dim, kid) / (Hi1 * rij)  # dx = x_i - x_j
            v0 = v[i, 0] - v[j, 0]
            v1 = v[i, 1] - v[j, 1]
            w2 += g * (v0 * dx[k, 1] - v1 * dx[k, 0])
            if nv > 2:
                v2 = v[i, 2] - v[j, 2]
                w0 += g * (v1 * dx[k, 2] - v2 * dx[k, 1])
                w1 += g * (v2 * dx[k, 0] - v0 * dx[k, 2])
        curl[i] = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2) / (omega[i] * rho[i])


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
    if params.curl.size:  # Cullen-Dehnen in 2D/3D
        _curl(sim.ve, sim.me, sim.He, sim.rhoe, sim.omegae, nl.start, nl.nbr, nl.dx, nl.r,
              sim.n, sim.dim, sim.kid, params.curl)
    if on:
        # Frozen coefficients of the alpha ODE for the next after_drift:
        # Morris-Monaghan's tau = h/(C c) with h = H/2 and its source
        # max(-div v, 0); Cullen-Dehnen's tau = H/(2 l c) with their support
        # radius and C = 2 l (l = 0.05), and its alpha_loc.
        params.inv_tau[:] = params.switch_decay * sim.c / (sim.H if params.cd else 0.5 * sim.H)
        if params.cd:
            _cd_indicator(sim, params)
        else:
            np.maximum(-params.div, 0.0, out=params.compress)
    return np.inf


def cd_alpha_loc(div, div_prev, dt, curl, H, c, alpha_max):
    """Cullen & Dehnen's (2010) alpha_loc,i = alpha_max h^2 A / (c^2 + h^2 A).

    A_i = xi_i max(-d(div v_i)/dt, 0): the rate at which compression grows,
    which rises ahead of a shock and vanishes in steady compression or
    expansion. d(div v)/dt is the time difference of div v between two force
    evaluations, dt apart (as SPHENIX; Cullen & Dehnen build it from the
    accelerations instead). xi_i = (div v)^2 / ((div v)^2 + |curl v|^2) keeps
    shear from triggering (Balsara's form; 1 in 1D, where ``curl`` is empty,
    and where both vanish). h = H, the support radius, which is what Cullen &
    Dehnen's h is; the signal speed is c_i (as Phantom).
    """
    ddiv = (div - div_prev) / dt
    xi = np.ones_like(div)
    if curl.size:
        d2 = div * div
        den = d2 + curl * curl
        np.divide(d2, den, out=xi, where=den > 0.0)
    h2A = H * H * xi * np.maximum(-ddiv, 0.0)
    return alpha_max * h2A / (c * c + h2A)


def _cd_indicator(sim, params) -> None:
    """alpha_loc from this evaluation's div v and the previous one's; kept as
    it is when no time has passed since (a repeated evaluation at one time)."""
    t, t_prev = sim.t, params.clock[0]
    if np.isfinite(t_prev) and t > t_prev:
        params.alpha_loc[:] = cd_alpha_loc(params.div, params.div_prev, t - t_prev,
                                           params.curl, sim.H, sim.c, params.alpha)
    if not t <= t_prev:  # NaN (first evaluation) or later
        params.div_prev[:] = params.div
        params.clock[0] = t


def advance_alpha(alpha, compress, inv_tau, alpha_min, alpha_max, dt):
    """alpha after dt of d alpha/dt = -(alpha - alpha_min)/tau + D (alpha_max - alpha).

    D = max(-div v, 0) and 1/tau frozen over the step: a linear ODE with the
    exact solution alpha_eq + (alpha - alpha_eq) exp(-dt (1/tau + D)),
    alpha_eq = (alpha_min/tau + D alpha_max)/(1/tau + D), a convex combination
    of alpha_min and alpha_max. Unconditionally stable (any dt relaxes alpha
    monotonically toward alpha_eq, never past it); clipped to [alpha_min,
    alpha_max] against round-off (:func:`_clip`). Where 1/tau + D = 0 (c = 0
    and no compression) alpha is left as it is.
    """
    rate = inv_tau + compress
    safe = np.where(rate > 0.0, rate, 1.0)
    alpha_eq = np.where(rate > 0.0, (alpha_min * inv_tau + compress * alpha_max) / safe, alpha)
    out = alpha_eq + (alpha - alpha_eq) * np.exp(-dt * rate)
    return _clip(out, alpha, alpha_min, alpha_max)


def _clip(out, alpha, alpha_min, alpha_max):
    """alpha_i after a step, clipped against round-off to [alpha_min, alpha_max],
    or, where alpha_i was below the floor (``switch_start: zero``), to
    [alpha_i before the step, alpha_max]: both updates move it up toward the
    floor there, never down. Above the floor this is np.clip(out, alpha_min,
    alpha_max) exactly."""
    return np.clip(out, np.minimum(alpha, alpha_min), alpha_max)


def after_drift(sim, params, dt) -> None:
    """Morris-Monaghan switch: advance alpha_i over the step (:func:`advance_alpha`)
    with D_i and tau_i from the force evaluation at the step's start; the
    force evaluation that follows uses the new alpha_i. Nothing with the
    switch off."""
    if not params.switch_on:
        return None
    if params.cd:
        params.alpha_i[:] = advance_alpha_cd(params.alpha_i, params.alpha_loc, params.inv_tau,
                                             params.alpha_min, params.alpha, dt)
        return None
    params.alpha_i[:] = advance_alpha(params.alpha_i, params.compress, params.inv_tau,
                                      params.alpha_min, params.alpha, dt)
    return None


def advance_alpha_cd(alpha, alpha_loc, inv_tau, alpha_min, alpha_max, dt):
    """Cullen-Dehnen update: alpha_i jumps up to alpha_loc,i where that is
    larger, else relaxes toward max(alpha_loc,i, alpha_min) with the exact
    exponential of d alpha/dt = -(alpha - target)/tau (tau frozen over the step)."""
    target = np.maximum(alpha_loc, alpha_min)
    out = np.where(alpha_loc > alpha, alpha_loc,
                   target + (alpha - target) * np.exp(-dt * inv_tau))
    return _clip(out, alpha, alpha_min, alpha_max)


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
            f"artificial viscosity alpha_i of the {params.switch} switch")
    return out
