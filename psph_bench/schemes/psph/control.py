"""P-SPH's position corrections: the hard-core pre-pass of the start
(``prepass``) and the incompressibility control of eqs. 14-16 after each
drift (``incompressibility_control``), with the density solve and geometry
they share (the package docstring says what each does and where it departs
from the paper)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from psph_bench import neighbours
from psph_bench.boundaries import mirror_extend
from psph_bench.density import solve_density
from psph_bench.errors import Infeasible
from psph_bench.schemes.psph.loops import close_counts, pair_push
from psph_bench.schemes.psph.potential import core_constants
from psph_bench.solver import SEARCH_SLACK

#: A pair closer than xi (1 - XI_TOL) is corrected (rounding leaves r = xi (1 - 1e-16)).
XI_TOL = 1e-9
#: Under-relaxation of the pre-pass's Jacobi pushes: full steps oscillate in a
#: crowded random start (18 neighbours in 2D: no convergence in 500 iterations;
#: with 1/2: 335).
PREPASS_RELAX = 0.5


# ----------------------------------------------------------------------------
# Geometry helpers shared by the pre-pass (setup or shared start) and the control.


@dataclass
class Scene:
    """What the density solve and the pair corrections need, without a Simulation."""

    m: np.ndarray
    H0: np.ndarray
    H_lo: np.ndarray
    H_hi: np.ndarray
    spacing: np.ndarray
    dim: int
    box_lo: np.ndarray
    box_hi: np.ndarray
    periodic: tuple
    walls: bool
    eta: float
    kid: int
    tol: float
    max_iter: int


def scene_from_sim(sim) -> Scene:
    c = sim.cfg["density"]
    return Scene(sim.m, sim.H.copy(), sim.H_lo, sim.H_hi, np.asarray(sim.p.spacing, float),
                  sim.dim, sim.box_lo, sim.box_hi, sim.periodic, bool(sim.p.walls), sim.eta,
                  sim.kid, float(c["tol"]), int(c["max_iter"]))


def _extend(scene: Scene, x: np.ndarray, depth: float):
    """Positions plus mirror ghosts (as Simulation._extend); returns (x_ext, src)."""
    if not scene.walls:
        return x, np.empty(0, dtype=np.int64)
    return mirror_extend(x, scene.box_lo[0], scene.box_hi[0], depth)


def _wrap(scene_or_sim, x: np.ndarray) -> None:
    for ax, per in enumerate(scene_or_sim.periodic):
        if per:
            lo, hi = scene_or_sim.box_lo[ax], scene_or_sim.box_hi[ax]
            x[:, ax] = lo + np.mod(x[:, ax] - lo, hi - lo)


def density_at(scene: Scene, x: np.ndarray, H_guess: np.ndarray):
    """The density-H solve at positions x, by bisection (robust from any start).

    ``solve_density`` with no Newton iterations bisects f(H) = rho_sum(H) -
    m (eta/H)^d on [H_lo, H_search]; f has one root (rho_sum H^d grows with H).
    Bisection is used because the Newton step of ``solve_density`` moves H up
    whenever df/dH <= 0, even where f > 0 (H too large): from a Poisson start a
    clustered particle's H then runs away to the H bound (see the report).
    A particle whose root lies beyond its search radius is searched again wider.

    Returns (H, rho, src, nl): solved H of the real particles, the ghost sources
    and the search list (radius 1.25 H, a superset of the pairs r < H_ij).
    """
    n = x.shape[0]
    H = H_guess.copy()
    for _attempt in range(12):
        H_search = np.minimum(H * SEARCH_SLACK, scene.H_hi)
        x_ext, src = _extend(scene, x, float(H_search.max()) * 1.0001)
        H_ext = np.concatenate([H_search, H_search[src]])
        nl = neighbours.build(x_ext, H_ext, 1.0, scene.box_lo, scene.box_hi, scene.periodic,
                              n_query=n)
        m_ext = np.concatenate([scene.m, scene.m[src]])
        rho, omega = np.empty(n), np.empty(n)
        iters, flags = np.empty(n, np.int64), np.empty(n, np.int64)
        Hs = H.copy()
        solve_density(m_ext, Hs, H_search, H_search, scene.H_lo, scene.H_hi, nl.start, nl.nbr,
                      nl.r, n, scene.dim, scene.kid, scene.eta, scene.tol, 0, rho, omega, iters,
                      flags, np.empty(n, np.int64))
        f = rho - scene.m * (scene.eta / Hs) ** scene.dim
        wider = (f < 0.0) & (Hs >= H_search * (1.0 - 2.0 * scene.tol)) & (H_search < scene.H_hi)
        if not np.any(wider):
            return Hs, rho, src, nl
        H = np.where(wider, H_search * SEARCH_SLACK, Hs)
    raise Infeasible("smoothing lengths kept growing past the neighbour search in the "
                     "P-SPH start", t=0.0)


def pair_q(nl, H_ext: np.ndarray, n: int):
    """(q_ij, i, j) of every listed entry, q_ij = r_ij / ((H_i + H_j)/2)."""
    rows = np.repeat(np.arange(n), np.diff(nl.start[: n + 1]))
    q = nl.r / (0.5 * (H_ext[rows] + H_ext[nl.nbr]))
    return q, rows, nl.nbr


def min_pair(q, rows, nbr):
    if q.size == 0:
        return np.inf, -1, -1
    k = int(np.argmin(q))
    return float(q[k]), int(rows[k]), int(nbr[k])


def prepass(scene: Scene, x: np.ndarray, eps_q: float, margin: float, max_iter: int):
    """Hard-core pre-pass: push apart pairs closer than q = 0.9 eps + margin.

    Each iteration solves density and H at the current positions (the run's own
    H, not the nominal one: a Sod contact particle's H grows toward the sparse
    side), then moves every pair with q_ij < 0.9 eps + margin apart along e_ij
    toward that q, half each, Jacobi style (all corrections from the same
    positions, summed) and under-relaxed by PREPASS_RELAX. It has converged
    when no pair is closer than q = 0.9 eps + margin/2.

    Returns
    -------
    x : (N, d) the pre-passed positions
    H, rho : the solved H and density there
    info : dict of plain numbers (iterations, pairs, displacement in spacings)
    """
    n = x.shape[0]
    x = x.copy()
    x_raw = x.copy()
    a = 0.9 * eps_q
    q_t, q_ok = a + margin, a + 0.5 * margin
    H = scene.H0.copy()
    dxo = np.zeros_like(x)
    dvo = np.zeros_like(x)
    cnt, bey, deg = (np.zeros(n, np.int64) for _ in range(3))
    v0 = np.zeros_like(x)
    info = {}
    for it in range(max_iter + 1):
        H, rho, src, nl = density_at(scene, x, H)
        H_ext = np.concatenate([H, H[src]])
        q, rows, nbr = pair_q(nl, H_ext, n)
        qm, im, jm = min_pair(q, rows, nbr)
        if it == 0:
            info["pairs_inside_core_raw"] = int(np.count_nonzero(q <= a)) // 2
            info["pairs_below_target_raw"] = int(np.count_nonzero(q < q_t)) // 2
            info["q_min_raw"] = qm
        if qm >= q_ok:
            break
        if it == max_iter:
            raise Infeasible(f"P-SPH hard-core pre-pass did not converge in {max_iter} "
                             f"iterations: closest pair q = {qm:.4f} (particles {im}, {jm}), "
                             f"target {q_t:.4f}, hard core {a:.4f}", t=0.0, q=qm, core=a,
                             iterations=max_iter,
                             pairs_below=int(np.count_nonzero(q < q_ok)) // 2)
        m_ext = np.concatenate([scene.m, scene.m[src]])
        pair_push(nl.start, nl.nbr, nl.dx, nl.r, m_ext, v0, H_ext, n, q_t, 0.0, False, False,
                   a, 0.85 * eps_q, 1.0, 0.0, dxo, dvo, cnt, bey, deg,
                   np.zeros(1, np.int64), False)
        dxo *= PREPASS_RELAX
        if np.any(deg):
            raise Infeasible("P-SPH pre-pass: coincident particles (r = 0) in the start",
                             t=0.0, pairs=int(deg.sum()))
        x += dxo
        _wrap(scene, x)
    disp = x - x_raw
    for ax, per in enumerate(scene.periodic):
        if per:
            L = scene.box_hi[ax] - scene.box_lo[ax]
            disp[:, ax] -= L * np.round(disp[:, ax] / L)
    dn = np.sqrt(np.sum(disp**2, axis=1)) / scene.spacing
    info.update(iterations=int(it), q_min=float(qm), q_target=float(q_t),
                displacement_max=float(dn.max()), displacement_rms=float(np.sqrt(np.mean(dn**2))),
                particles_moved=int(np.count_nonzero(dn > 0.0)))
    return x, H, rho, info


def _count_close(x, xi, box_lo, box_hi, periodic) -> tuple[int, float]:
    """Pairs closer than xi (1 - XI_TOL) and the smallest pair distance below xi (inf if none)."""
    nl = neighbours.build(x, np.full(x.shape[0], xi), 1.0, box_lo, box_hi, periodic)
    close = nl.r < xi * (1.0 - XI_TOL)
    return int(np.count_nonzero(close)) // 2, float(nl.r.min()) if nl.r.size else np.inf


def safe_fraction(x, dxo, H, core, box_lo, box_hi, periodic, halvings: int = 6) -> float:
    """Largest lambda in {1, 1/2, ..., 2^-halvings} whose step x + lambda dxo puts no
    pair inside the hard core (q_ij <= core); 0 if none does.

    Scaling every correction by one factor keeps the step momentum-conserving
    and order-independent; it stops the control from pushing a particle out
    of one close pair into a third particle's core (measured: a first-step
    breach at q = 0.38 with the unguarded step, 15 neighbours).
    """
    # A pair with q_ij <= core has r_ij <= core (H_i + H_j)/2 <= core max(H_i, H_j),
    # so a list at that radius (nudged up: the list's test is strict) holds
    # every pair the test can find: the same answer as a list at the full
    # support, with about core^dim of its pairs (profiled: five full builds a
    # step were 70 % of a 2D P-SPH step).
    kappa = core * (1.0 + 1e-9)
    lam = 1.0
    for _ in range(halvings + 1):
        xt = x + lam * dxo
        for ax, per in enumerate(periodic):
            if per:
                L = box_hi[ax] - box_lo[ax]
                xt[:, ax] = box_lo[ax] + np.mod(xt[:, ax] - box_lo[ax], L)
        nl = neighbours.build(xt, H, kappa, box_lo, box_hi, periodic)
        q, _, _ = pair_q(nl, H, x.shape[0])
        if q.size == 0 or float(q.min()) > core:
            return lam
        lam *= 0.5
    return 0.0


def incompressibility_control(x, v, m, H, xi, box_lo, box_hi, periodic, eps_q, zeta,
                              sweeps: int = 1, count_left: bool = True,
                              averaged: bool = False):
    """Eqs. 14-16 as the suite runs them, in place on x and v (no ghosts).

    Every pair closer than xi is moved apart along e_ij to xi, the deficit
    shared by m_j/(m_i+m_j), and its approaching normal velocity removed in the
    same shares (momentum and centre of mass kept). All corrections come from
    the positions before any is applied and are summed (Jacobi), so the result
    does not depend on pair order. One sweep is one application (the run's);
    a particle in several close pairs gets the sum of their pushes, so in a
    crowded set one sweep leaves some pairs (new or old) closer than xi:
    ``count_left`` counts them.

    Parameters
    ----------
    x, v : (N, d) positions and velocities, changed in place
    m, H : (N,) masses and support radii (H for the 5 % force-excess rule)
    xi : closest approach; box_lo, box_hi, periodic: the box (periodic images)
    eps_q, zeta : the potential's parameters (eps in units of H)

    Returns
    -------
    dict : pairs (corrections made), beyond (of those, pairs whose force
    f(r/H_ij) exceeds f(xi/H_ij) by more than 5 %: applied anyway), left
    (pairs closer than xi afterwards, -1 if not counted), r_min_left,
    ke_removed, degenerate (coincident pairs, not corrected).
    """
    n, dim = x.shape
    a, b, B = core_constants(eps_q, zeta)
    ke0 = 0.5 * float(np.sum(m[:, None] * v**2))
    dxo = np.zeros_like(x)
    dvo = np.zeros_like(x)
    cnt, bey, deg = (np.zeros(n, np.int64) for _ in range(3))
    out = {"pairs": 0, "beyond": 0, "degenerate": 0, "left": -1, "r_min_left": np.inf}
    Hxi = np.full(n, xi)
    for _sweep in range(sweeps):
        nl = neighbours.build(x, Hxi, 1.0, box_lo, box_hi, periodic)
        ncl = np.zeros(n, np.int64)
        if averaged:
            close_counts(nl.start, nl.nbr, nl.r, H, n, 0.0, xi, XI_TOL, ncl)
        pair_push(nl.start, nl.nbr, nl.dx, nl.r, m, v, H, n, 0.0, xi, True, True,
                   a, b, B, XI_TOL, dxo, dvo, cnt, bey, deg, ncl, averaged)
        pairs = int(cnt.sum()) // 2
        out["pairs"] += pairs
        out["beyond"] += int(bey.sum()) // 2
        out["degenerate"] += int(deg.sum()) // 2
        if pairs == 0:
            break
        # Guard with a margin: H changes in the next density solve.
        lam = (safe_fraction(x, dxo, H, a * 1.02, box_lo, box_hi, periodic)
               if averaged else 1.0)
        out["lambda_min"] = min(out.get("lambda_min", 1.0), lam)
        if lam == 0.0:
            out["skipped"] = out.get("skipped", 0) + 1
            break
        x += lam * dxo
        v += lam * dvo
        for ax, per in enumerate(periodic):
            if per:
                x[:, ax] = box_lo[ax] + np.mod(x[:, ax] - box_lo[ax], box_hi[ax] - box_lo[ax])
    if count_left:
        if out["pairs"] == 0 and out["degenerate"] == 0:
            out["left"] = 0
        else:
            out["left"], out["r_min_left"] = _count_close(x, xi, box_lo, box_hi, periodic)
    out["ke_removed"] = ke0 - 0.5 * float(np.sum(m[:, None] * v**2))
    return out
