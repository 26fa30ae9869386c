"""Settling of a random 2D particle distribution (paper section 5.1).

N particles placed uniformly at random (seeded) in a periodic box, at rest,
ideal gas with uniform e (sound speed c0) and no energy equation; velocities
are damped with time scale ``damping_time`` (the paper does not say how its
particles settle: a listed departure). The order parameter of the initial
and final states measures how far each scheme orders the particles.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from psph_bench.analysis.order import lattice_floor, order_parameter, rdf
from psph_bench.eos import energy_for_sound_speed
from psph_bench.errors import Unstable
from psph_bench.neighbours import spatial_order
from psph_bench.schemes.psph import shared_start_positions
from psph_bench.solver import Particles

NAME = "settling"
DESCRIPTION = "settling of a random 2D distribution in a periodic box (order parameter)"
#: The top-level keys only this case reads.
KEYS = ("box", "rho0", "c0", "damping_time", "shared_start", "seed")
#: What a case file must state itself (the defaults are the paper's settling test).
REQUIRED: dict[str, tuple[str, ...]] = {}
#: Fewest particles: the order parameter needs each particle's 6 nearest
#: neighbours (analysis.order).
MIN_PARTICLES = 7
#: The mean particle spacing a box may give: the order parameter's lattice
#: angle multiplies two squared lengths, so spacing^4 must be a normal float
#: (boxes of 1e-300 and 1e300 crashed the neighbour grid, and one of 1e150
#: ran with every angle 90 degrees, its squares' product inf).
SPACING_RANGE = (sys.float_info.min ** 0.25, sys.float_info.max ** 0.25)
#: Ranges of this case's keys (config.py's notation); the box in :func:`validate`.
RANGES = {"rho0": "> 0", "c0": "> 0", "damping_time": ">= 0; 0 = no damping",
          "seed": ">= 0; numpy's generators take no negative seed"}


def validate(cfg: dict, err) -> None:
    """Checks beyond the ranges; ``err(key, problem)`` makes the error."""
    d = cfg["dimension"]
    box = cfg["box"]
    if len(box) != d or not all(isinstance(b, (int, float)) and not isinstance(b, bool)
                                and np.isfinite(b) for b in box):
        raise err("box", f"must list {d} side lengths (dimension {d}), got {box!r}")
    if not all(b > 0 for b in box):
        raise err("box", f"side lengths must be > 0, got {box}")
    # In logs: the volume of a box of 1e300 sides overflows, of 1e-300 underflows.
    spacing = math.exp((sum(math.log(b) for b in box) - math.log(cfg["particles"]["n"])) / d)
    lo, hi = SPACING_RANGE
    if not lo <= spacing <= hi:
        raise err("box", f"its mean particle spacing (V / particles.n)^(1/{d}) = {spacing:.3g} "
                         f"is outside [{lo:.3g}, {hi:.3g}]: the order parameter multiplies "
                         "squared lengths, a spacing^4 that must be a normal float")
    if cfg["particles"]["n"] < MIN_PARTICLES:
        raise err("particles.n", f"the settling case needs at least {MIN_PARTICLES} particles "
                  f"(the order parameter reads 6 neighbours each), got {cfg['particles']['n']}")


def raw_positions(cfg: dict) -> np.ndarray:
    rng = np.random.default_rng(cfg["seed"])
    box = np.asarray(cfg["box"], dtype=float)
    return rng.random((cfg["particles"]["n"], len(box))) * box


def setup(cfg: dict, scheme: str) -> Particles:
    n, d = cfg["particles"]["n"], cfg["dimension"]
    box = np.asarray(cfg["box"], dtype=float)
    x = raw_positions(cfg)
    if cfg["shared_start"]:
        x = shared_start_positions(cfg, x)
    vol = float(np.prod(box))
    # Number the random draw in cell order (ParticleIDs keep the draw index):
    # the pair loops then read neighbours from nearby memory. Cells of two
    # mean spacings, whatever the scheme, so every scheme numbers alike.
    ids = spatial_order(x, np.zeros(d), box, 2.0 * (vol / n) ** (1.0 / d))
    x = x[ids]
    m = cfg["rho0"] * vol / n
    e = energy_for_sound_speed(cfg["c0"], cfg["gamma"])
    return Particles(
        x=x, v=np.zeros((n, d)), m=np.full(n, m), e=np.full(n, e),
        spacing=np.full(n, (vol / n) ** (1.0 / d)), dim=d, box_lo=np.zeros(d), box_hi=box,
        periodic=(True,) * d, walls=False, energy=False, rho0=float(cfg["rho0"]),
        damping_time=float(cfg["damping_time"]), ids=ids.astype(np.int64),
        info={"shared_start": bool(cfg["shared_start"])})


def exact(cfg: dict):
    return None


def analyse(final: dict, initial: dict, cfg: dict, history: dict) -> dict:
    box = np.asarray(cfg["box"], dtype=float)
    n = final["x"].shape[0]
    floor, floor_desc = lattice_floor(n, box)
    floor_rows, floor_rows_desc = lattice_floor(n, box, family="hexagonal")
    r, g = rdf(final["x"], box, nbins=cfg["analysis"]["gr_bins"])
    ek = np.asarray(history["E_kin"])
    return {
        "order_parameter": {
            "raw": float(order_parameter(raw_positions(cfg), box)),
            "initial": float(order_parameter(initial["x"], box)),
            "final": float(order_parameter(final["x"], box)),
            "floor": float(floor), "floor_lattice": floor_desc,
            "floor_row_aligned": float(floor_rows), "floor_row_aligned_lattice": floor_rows_desc},
        "ke_final": float(ek[-1]), "ke_peak": float(ek.max()),
        "gr": {"r": [float(v) for v in r], "g": [float(v) for v in g]},
    }


def settled(history: dict, cfg: dict) -> bool:
    """Settled: kinetic energy down to ``stability.settle_ke_ratio`` of its peak.

    The run stops there (t_end is the longest it may take); the peak must lie
    behind us by at least one damping time so a start at rest is not "settled".
    """
    ek = history["E_kin"]
    if len(ek) < 3:
        return False
    peak = max(ek)
    k = ek.index(peak)
    t = history["t"]
    if t[-1] - t[k] < max(cfg["damping_time"], 1e-12):
        return False
    return ek[-1] <= cfg["stability"]["settle_ke_ratio"] * peak


def quality(metrics: dict, cfg: dict, history: dict) -> tuple[bool, str]:
    op = metrics["order_parameter"]
    ratio = metrics["ke_final"] / metrics["ke_peak"] if metrics["ke_peak"] > 0 else 0.0
    gate = cfg["stability"]["settle_ke_ratio"]
    if ratio > gate:
        return False, f"not settled: final KE {ratio:.2e} of its peak (gate {gate:g})"
    if not op["final"] < op["initial"]:
        return False, (f"did not order: order parameter {op['final']:.2f} % "
                       f">= initial {op['initial']:.2f} %")
    return True, (f"settled (KE {ratio:.1e} of peak), order parameter "
                  f"{op['initial']:.1f} -> {op['final']:.1f} %")


# --- the runner's hooks (settled, above, stops a run once settled)

#: (An unstable or timed-out settling run still reports its order parameter:
#: ANALYSE_PARTIAL's default.)


def check_step(sim, energies: dict, cfg: dict) -> None:
    """A runaway: kinetic energy above ``stability.ke_max`` M c0^2 is unstable."""
    M = float(np.sum(sim.m))
    lim = cfg["stability"]["ke_max"] * M * cfg["c0"] ** 2
    if energies["E_kin"] > lim:
        raise Unstable(f"kinetic energy {energies['E_kin']:.3g} above stability.ke_max "
                       f"M c0^2 = {lim:.3g}", t=sim.t)


def summary_fields(metrics: dict) -> dict:
    """The case's part of the run's JSON: the order parameter and the rest apart."""
    return {"order_parameter": metrics.get("order_parameter"),
            "settling": {k: v for k, v in metrics.items() if k != "order_parameter"}}
