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

Layout: this module is the Scheme interface (``setup``, ``forces``, ...);
``gradients.py`` holds the first pass (the renormalised gradients),
``pairs.py`` the pair pass, the blocks' reduction and the iteration replay.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from psph_bench.errors import Infeasible
from psph_bench.kernels import KERNEL_GAMMA
from psph_bench.schemes.gsph.gradients import gradients
from psph_bench.schemes.gsph.pairs import (  # noqa: F401  (owner, v2_integral: the tests' names)
    ISOTHERMAL,
    owner,
    pair_pass,
    reduce_blocks,
    riemann_iterations,
    v2_integral,
)

NAME = "gsph"
LABEL = "GSPH"
PAPER = (
    "Inutsuka (2002) Godunov SPH, pair Riemann solver, V^2 interpolation (Perea & Cordero eq. 11)"
)
KAPPA = math.sqrt(2.0)  # radius factor of the force pass with the sqrt(2) H kernel
MAX_ITER = 20  # iteration cap of the per-pair exact Riemann solver (docs/schemes.md)

RIEMANN_IDS = {"exact": 0, "hllc": 1}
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
        gradients(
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
    pair_pass(*inputs, _NO_FLUX, _NO_STATES, counts)
    reduce_blocks(acc, sig, sim.ce, n, dim, a, dedt, vsig)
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
        flux = np.zeros((npairs, 3))  # riemann_iterations skips entries with pf == 0
        states = np.empty((npairs, 6))
        pf = flux[:, 0]
        blocks, acc, sig = inputs[-3:]
        pair_pass(*inputs[:-2], acc.copy(), sig.copy(), flux, states,
                   np.zeros((inputs[14], 5), dtype=np.int64))
        it = np.empty(npairs, dtype=np.int64)
        riemann_iterations(states, pf, params.gamma, params.tol, params.max_iter, it)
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
