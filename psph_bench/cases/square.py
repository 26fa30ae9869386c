"""Pressure-equilibrium square (Saitoh & Makino 2013; issue #15 and its scene notes).

A rho = 4 square of side 1/2 centred in a rho = 1 periodic unit box, P = 2.5
everywhere, at rest, ideal gas (gamma 5/3 in the preset), energy integrated,
no damping. Exact: nothing moves (:mod:`psph_bench.exact.square`).
Equal-mass particles on two square lattices, spacings in the ratio 2
(:func:`psph_bench.lattice.two_density_square`): ``particles.n`` is the total,
n = (7/4) n_out^2 for an n_out x n_out outer lattice (n_out even, so both
lattices meet the square's faces); 1792 is 32^2 outside. Each particle
gets e = P0 / ((gamma - 1) rho) with rho its lattice's exact density (a
sharp jump: the blip SPH makes at the contact is what the scene measures).
``lattice: glass`` builds the same layout from one unit glass of
n_g = round(n / 1.75) particles (:mod:`psph_bench.cases.glass`): all of it
scaled by 1/2 into the square (number density 4 n_g) and the part of it
outside the square (n_g); the count used (about n) is in the JSON. The two
glasses are relaxed apart, so the contact is no more settled than the
lattices' is. ``lattice: hexagonal`` is refused (two stretched hexagonal
lattices do not meet the square's faces).

``masses: unequal`` is the other way to make the jump, PySPH's
hydrostatic box's (its ``hydrostatic_box`` example; the preset
``configs/hydrostatic_box.yaml``): one lattice (square or hexagonal) or one
glass fills the whole box, ``particles.n`` sites, and a particle inside the
square gets rho_in / n, one outside rho_out / n. A site on a face counts as
outside, as in PySPH's set-up (its 50^2 lattice has sites on the faces).
``pressure`` is P0 (2.5; PySPH's box has 1 and gamma 1.5).

Metrics (:func:`psph_bench.analysis.scenes.square_metrics`): ``v_rms``,
``l1_p`` (mean |P_i - P0|), ``escaped`` (dense particles more than one
dense spacing outside the square), ``escaped_strict`` (dense particles
outside the square itself: how issue #15's quoted anchors count them).

Quality gate: the square stays a square: ``escaped`` <= 5 % of the dense
particles and ``v_rms`` < 0.1 (5 % of the light gas's sound speed 2.04).
"""

from __future__ import annotations

import math

import numpy as np

from psph_bench.analysis.scenes import square_metrics
from psph_bench.cases.scene_box import (
    BOX,
    SCENE_KEYS,
    SCENE_RANGES,
    SCENE_REQUIRED,
    cell_order,
    check_start,
    gas_in_unit_box,
    start_info,
    unit_box_start,
)
from psph_bench.exact.square import SAITOH_MAKINO, inside
from psph_bench.lattice import two_density_square

NAME = "square"
DESCRIPTION = "pressure-equilibrium square, periodic unit box (static; v_rms, L1(P), escaped)"
# The lattice key and its range (what every periodic scene reads, scene_box),
# how the density jumps (masses) and the uniform pressure.
KEYS = (*SCENE_KEYS, "masses", "pressure")
REQUIRED = SCENE_REQUIRED
RANGES = {**SCENE_RANGES, "masses": ("equal", "unequal"), "pressure": "> 0; the uniform P0"}
#: Fewest particles: a 4 x 4 outer lattice (12 light + 16 dense).
MIN_PARTICLES = 28
RATIO = 2  # spacing ratio: density ratio 4
GATE_ESCAPED = 0.05
GATE_V_RMS = 0.1


def validate(cfg: dict, err) -> None:
    check_start(cfg, err, NAME, MIN_PARTICLES, _glass_n(cfg))
    if cfg["masses"] == "equal" and cfg["lattice"] not in STARTS:
        raise err("lattice", "with equal masses the square case starts on two square lattices "
                  f"or one glass (lattice: {' | '.join(STARTS)}), got {cfg['lattice']!r} "
                  "(masses: unequal takes any lattice)")


def _glass_n(cfg: dict) -> int:
    """The unit glass's particle count: one glass over the box with unequal
    masses, the layout's (module docstring) with equal ones."""
    n = cfg["particles"]["n"]
    return n if cfg["masses"] == "unequal" else glass_count(n)


def outer_side(n: int) -> int:
    """The even n_out whose layout, (7/4) n_out^2 particles, is nearest ``n``."""
    return max(4, 2 * int(round(math.sqrt(n / 1.75) / 2.0)))


def glass_count(n: int) -> int:
    """The unit glass's n_g, whose layout, about (7/4) n_g particles, is nearest ``n``."""
    return max(16, int(round(n / 1.75)))


def two_lattices(cfg: dict) -> tuple[np.ndarray, np.ndarray, float]:
    """The two square lattices: positions, dense flags, the light medium's number density."""
    n_out = outer_side(cfg["particles"]["n"])
    x, dense = two_density_square(n_out, RATIO, SAITOH_MAKINO["side"], SAITOH_MAKINO["centre"])
    return x, dense, float(n_out**2)


def glass_layout(cfg: dict) -> tuple[np.ndarray, np.ndarray, float]:
    """One unit glass scaled into the square and its part outside (module docstring)."""
    n_g = glass_count(cfg["particles"]["n"])
    g = unit_box_start(cfg, n_g)
    c, side = np.asarray(SAITOH_MAKINO["centre"]), SAITOH_MAKINO["side"]
    outer = g[np.any(np.abs(g - c) > 0.5 * side, axis=1)]
    inner = c - 0.5 * side + side * g  # a periodic glass tiles the square seamlessly
    x = np.vstack([outer, inner])
    dense = np.concatenate([np.zeros(len(outer), bool), np.ones(len(inner), bool)])
    return x, dense, float(n_g)


#: A site this many spacings inside a face is dense; one on a face is not
#: (PySPH's 50^2 hydrostatic box puts sites on the faces and counts them out).
FACE_TOL = 1e-6


def one_lattice(cfg: dict) -> tuple[np.ndarray, np.ndarray, float]:
    """One lattice or glass over the whole box, the sites inside the square
    dense (``masses: unequal``, PySPH's hydrostatic box)."""
    x = unit_box_start(cfg)
    sm = SAITOH_MAKINO
    margin = -FACE_TOL / math.sqrt(len(x))
    return x, inside(x, sm["side"], sm["centre"], BOX, margin), float(len(x))


#: The equal-mass layouts by ``lattice`` value: positions, dense flags, light
#: number density.
STARTS = {"square": two_lattices, "glass": glass_layout}


def layout(cfg: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Positions in cell order, their dense flags, layout indices and the light
    medium's number density."""
    make = one_lattice if cfg["masses"] == "unequal" else STARTS[cfg["lattice"]]
    x, dense, n_light = make(cfg)
    ids = cell_order(x, 1.0 / np.sqrt(n_light))
    return x[ids], dense[ids], ids, n_light


def positions(cfg: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions in cell order, their dense flags and layout indices."""
    return layout(cfg)[:3]


def unequal_masses(dense: np.ndarray) -> np.ndarray:
    """``masses: unequal``: one number density N over the box, so a particle's
    mass is its density over N, rho_in / N inside the square, rho_out / N out."""
    sm = SAITOH_MAKINO
    return np.where(dense, sm["rho_in"], sm["rho_out"]) / dense.size


def dense_by_mass(m: np.ndarray) -> np.ndarray:
    """The dense particles of an unequal-mass state, in any order, by mass
    alone (``psph score`` on another code's own box): :func:`unequal_masses`
    read backwards, split at the geometric mean of its two masses."""
    sm = SAITOH_MAKINO
    return m > math.sqrt(sm["rho_in"] * sm["rho_out"]) / m.size


def setup(cfg: dict, scheme: str):
    x, dense, ids, n_light = layout(cfg)
    n = x.shape[0]
    sm = SAITOH_MAKINO
    rho = np.where(dense, sm["rho_in"], sm["rho_out"])
    # Equal masses: the light medium's density over its number density.
    m = unequal_masses(dense) if cfg["masses"] == "unequal" else np.full(n, sm["rho_out"] / n_light)
    e = cfg["pressure"] / ((cfg["gamma"] - 1.0) * rho)
    return gas_in_unit_box(x, np.zeros((n, 2)), m, e, rho, ids,
                           {"lattice": cfg["lattice"], "n_dense": int(dense.sum())})


def exact(cfg: dict):
    return None  # static: v = 0, P = P0, the square keeps its shape


def analyse(final: dict, initial: dict, cfg: dict, history: dict) -> dict:
    """The metrics of ``final``; its dense particles are the set-up's (the
    solver keeps the set-up's order) unless ``final["dense"]`` names them
    (``psph score`` on a peer's own start, by mass)."""
    dense = final.get("dense")
    if dense is None:
        _, dense, _ = positions(cfg)
    sm = SAITOH_MAKINO
    out = square_metrics(final["x"], final["v"], final["P"], dense, P0=cfg["pressure"],
                         side=sm["side"], centre=sm["centre"], box=BOX)
    out["n_dense"] = int(np.sum(dense))
    out.update(start_info(cfg, _glass_n(cfg)))
    return out


def quality(metrics: dict, cfg: dict, history: dict) -> tuple[bool, str]:
    v, esc, nd = metrics.get("v_rms"), metrics.get("escaped"), metrics.get("n_dense")
    if v is None or not np.isfinite(v):
        return False, "v_rms could not be computed"
    if esc > GATE_ESCAPED * nd:
        return False, f"the square broke up: {esc} of {nd} dense particles escaped"
    if not v < GATE_V_RMS:
        return False, f"v_rms = {v:.3g} >= {GATE_V_RMS} (the square does not stay at rest)"
    return True, f"v_rms = {v:.3g}, L1(P) = {metrics['l1_p']:.3g}, {esc} escaped"


# The runner's hooks: cases/__init__.py's defaults (no per-step criterion, the
# last state of a broken run still scored, no per-step series).
