"""Riemann-problem shock tubes (Sod, blast wave, any left/right states), 1D.

Equal-mass particles: each side gets its share of the total count by mass
(Sod: 640 + 80), placed by inverting the cumulative mass so the two lattices
meet at x0; mirror-ghost walls close the tube. ``smooth`` > 0 blends the
states with a tanh over that many dense-side spacings (every scheme alike).
"""

from __future__ import annotations

import math
import sys

import numpy as np

from psph_bench.analysis.metrics import shock_tube_metrics
from psph_bench.errors import Infeasible
from psph_bench.exact.riemann import NoConvergence, VacuumError, solve
from psph_bench.solver import Particles

NAME = "riemann"
DESCRIPTION = "1D Riemann problem (Sod, blast wave, any states) against the exact solution"
#: The top-level keys only this case reads.
KEYS = ("domain", "x0", "left", "right", "smooth")
#: What a case file must state itself (defaults fill numerics, not physics).
REQUIRED = {"left": ("rho", "u", "p"), "right": ("rho", "u", "p")}
#: Ranges of this case's keys (config.py's notation); the states and the
#: geometry are checked in :func:`validate`.
RANGES = {"x0": "any", "smooth": ">= 0; in dense-side spacings",
          "left.rho": "> 0", "left.u": "any", "left.p": "> 0",
          "right.rho": "> 0", "right.u": "any", "right.p": "> 0"}


def validate(cfg: dict, err) -> None:
    """Geometry checks beyond the ranges; ``err(key, problem)`` makes the error."""
    if cfg["dimension"] != 1:
        raise err("dimension", "the riemann case is 1D (dimension: 1)")
    dom = cfg["domain"]
    if len(dom) != 2 or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                and np.isfinite(v) for v in dom):
        raise err("domain", f"must be [lo, hi], two finite numbers, got {dom!r}")
    lo, hi = dom
    if not hi > lo:
        raise err("domain", f"inverted or empty domain [{lo}, {hi}]")
    if not lo < cfg["x0"] < hi:
        raise err("x0", f"x0 = {cfg['x0']} lies outside the domain [{lo}, {hi}]")
    _check_tube_floats(cfg, err)


def _set_last(err, keys: tuple[str, ...], problem: str):
    """The error naming whichever of ``keys`` was set last (a sweep over
    ``--set`` over the file): the value that made the others wrong."""
    rank = {"sweep": 2, "--set": 1}
    return max((err(k, problem) for k in keys), key=lambda e: rank.get(e.source, 0))


def _check_tube_floats(cfg: dict, err) -> None:
    """The set-up's numbers must be floats: the tube's length, its mass and
    the particle spacing, and each state must get particles.

    domain [-1e308, 1e308] has a length of inf (the run went on to NaN
    positions, 'inaccurate' with RuntimeWarnings); left.rho = 1e300 puts all
    of Sod's mass on the left, so the right state had no particle and the
    width fits met infs (a scipy traceback after the run).
    """
    lo, hi = cfg["domain"]
    x0, n = cfg["x0"], cfg["particles"]["n"]
    if not math.isfinite(hi - lo):
        raise err("domain", f"its length hi - lo = {hi!r} - ({lo!r}) overflows a float")
    (rl, _, _), (rr, _, _) = states(cfg)
    shares = dict(zip(("left", "right"), _side_masses(cfg), strict=True))
    total = shares["left"] + shares["right"]
    if not math.isfinite(total):
        raise _set_last(err, ("left.rho", "right.rho", "domain"),
                        f"the tube's mass left.rho (x0 - lo) + right.rho (hi - x0) overflows a "
                        f"float (rho {rl!r} | {rr!r} on [{lo}, {x0}] | [{x0}, {hi}])")
    spacing = total / n / max(rl, rr)
    if spacing < sys.float_info.min:
        raise err("domain", f"its dense-side particle spacing, {spacing:.3g}, is below the "
                            f"smallest normal float ({sys.float_info.min:.3g})")
    for side, share in shares.items():
        if n * share / total < 0.5:  # particle k sits at mass (k + 1/2) m
            raise _set_last(err, ("left.rho", "right.rho"),
                            f"the {side} state gets no particle: its mass is {share / total:.3g} "
                            f"of the tube's, less than one of particles.n = {n} (left.rho "
                            f"{rl!r}, right.rho {rr!r}; bring the densities closer or raise "
                            f"particles.n)")


def states(cfg: dict):
    L, R = cfg["left"], cfg["right"]
    return (L["rho"], L["u"], L["p"]), (R["rho"], R["u"], R["p"])


def _side_masses(cfg: dict) -> tuple[float, float]:
    """The mass of each state's part of the tube, left.rho (x0 - lo) and
    right.rho (hi - x0), as a sharp jump places it: the particle mass and
    the particles' split between the states follow from these two."""
    (rl, _, _), (rr, _, _) = states(cfg)
    lo, hi = cfg["domain"]
    x0 = cfg["x0"]
    return rl * (x0 - lo), rr * (hi - x0)


def exact(cfg: dict):
    left, right = states(cfg)
    try:
        return solve(left, right, cfg["gamma"])
    except VacuumError as exc:
        raise Infeasible(f"the exact solution generates vacuum: {exc}", t=0.0) from None
    except NoConvergence as exc:
        # gamma = 1 + 1e-10 or |u| = 1e300: a crash (exit 1) before, with no
        # word of the states; there is nothing to score against.
        raise Infeasible(f"no exact solution for these states and gamma = {cfg['gamma']!r}: "
                         f"{exc}", t=0.0) from None


def profile(cfg: dict, x: np.ndarray):
    """Initial rho, u, p at x (tanh blend of width smooth x dense spacing)."""
    (rl, ul, pl), (rr, ur, pr) = states(cfg)
    n = cfg["particles"]["n"]
    x0 = cfg["x0"]
    m_left, m_right = _side_masses(cfg)
    m = (m_left + m_right) / n
    w = cfg["smooth"] * m / max(rl, rr)
    if w > 0:
        s = 0.5 * (1.0 - np.tanh((x - x0) / w))
    else:
        s = (x < x0).astype(float)
    return rr + (rl - rr) * s, ur + (ul - ur) * s, pr + (pl - pr) * s, m


def _positions(cfg: dict) -> tuple[np.ndarray, float]:
    """Equal-mass positions: particle k at cumulative mass (k + 1/2) m, m = M / n.

    A sharp jump is inverted in closed form, so each side is an exact lattice
    of spacing m / rho_side, half a spacing from x0 and from its wall. (A
    trapezoid rule across the jump's grid cell used to lose (rho_L - rho_R)
    dx_grid / 2 of mass: Sod's left lattice came out 4e-5 too tight and the
    two lattices 5 % of a spacing too far apart, which rang at the start.) A
    tanh blend is integrated on a fine grid (Simpson's rule per cell, with
    the blend resolved by thousands of points per width).
    """
    (rl, _, _), (rr, _, _) = states(cfg)
    lo, hi = cfg["domain"]
    x0, n = cfg["x0"], cfg["particles"]["n"]
    targets = np.arange(n) + 0.5
    if cfg["smooth"] <= 0:
        m_left, m_right = _side_masses(cfg)
        m = (m_left + m_right) / n
        t = targets * m
        # Clamp: round-off must not put a particle across x0 or a wall.
        x = np.where(t < m_left, lo + t / rl, x0 + (t - m_left) / rr)
        return np.clip(x, lo, hi), m
    grid = np.linspace(lo, hi, 200001)
    mid = 0.5 * (grid[1:] + grid[:-1])
    rho_e, rho_m = profile(cfg, grid)[0], profile(cfg, mid)[0]
    cell = (rho_e[:-1] + 4.0 * rho_m + rho_e[1:]) * np.diff(grid) / 6.0
    M = np.concatenate([[0.0], np.cumsum(cell)])
    m = M[-1] / n
    return np.interp(targets * m, M, grid), m


def setup(cfg: dict, scheme: str) -> Particles:
    sol = exact(cfg)  # infeasible on vacuum
    lo, hi = cfg["domain"]
    x0, n, t_end = cfg["x0"], cfg["particles"]["n"], cfg["t_end"]
    x, m = _positions(cfg)
    rho, u, p, _ = profile(cfg, x)
    gamma = cfg["gamma"]
    # The waves must not reach a wall before t_end (walls are not scored).
    waves = sol.wave_positions(t_end, x0)
    x_min = min(w["x_head"] for w in waves + [{"x_head": x0}])
    x_max = max(max(w["x_head"], w["x_tail"]) for w in waves)
    x_min = min(x_min, min(w["x_tail"] for w in waves))
    if x_min <= lo or x_max >= hi:
        raise Infeasible(f"the exact waves reach a wall before t_end = {t_end:g} "
                         f"(they span [{x_min:.4g}, {x_max:.4g}] in [{lo}, {hi}])", t=0.0)
    return Particles(
        x=x[:, None].copy(), v=u[:, None].copy(), m=np.full(n, m),
        e=p / ((gamma - 1.0) * rho), spacing=m / rho, dim=1,
        box_lo=np.array([lo]), box_hi=np.array([hi]), periodic=(False,), walls=True,
        energy=True, rho0=None, ids=np.arange(n, dtype=np.int64),
        info={"n_left": int(np.count_nonzero(x < x0)), "n_right": int(np.count_nonzero(x >= x0)),
              "dense_spacing": float(m / max(states(cfg)[0][0], states(cfg)[1][0]))},
    )


def window(cfg: dict) -> tuple[float, float]:
    lo, hi = cfg["domain"]
    f = cfg["analysis"]["window_fraction"]
    return lo + f * (hi - lo), hi - f * (hi - lo)


def analyse(final: dict, initial: dict, cfg: dict, history: dict) -> dict:
    sol = exact(cfg)
    x = final["x"][:, 0]
    lo, hi = cfg["domain"]
    rl, rr = cfg["left"]["rho"], cfg["right"]["rho"]
    spacing = float(final["m"][0] / max(rl, rr))
    return shock_tube_metrics(
        x, final["rho"], final["v"][:, 0], final["P"], final["e"], sol, cfg["t_end"],
        cfg["x0"], window(cfg), cfg["gamma"], float(final["H"].max()), (lo, hi),
        spacing=spacing, grid_points=cfg["analysis"]["grid_points"])


def quality(metrics: dict, cfg: dict, history: dict) -> tuple[bool, str]:
    r2 = metrics.get("r2_rho")
    gate = cfg["stability"]["r2_min"]
    if r2 is None or not np.isfinite(r2):
        scale = max(cfg["left"]["rho"], cfg["right"]["rho"])
        if not math.isfinite(scale * scale * cfg["particles"]["n"]):
            # rho = 1e200 on both sides: legal, but r2's and the fits' sums
            # of squares overflow float64; the run's status says so.
            return False, (f"r2(rho) could not be computed: densities of {scale:.3g} overflow "
                           "float64 in its sums of squares (and in the width fits)")
        return False, "r2(rho) could not be computed"
    if r2 < gate:
        return False, f"r2(rho) = {r2:.4f} below the quality gate {gate}"
    return True, f"r2(rho) = {r2:.4f} >= {gate}"


# --- the runner's hooks

#: A broken tube's last state is not scored (the metrics need the whole run).
ANALYSE_PARTIAL = False
