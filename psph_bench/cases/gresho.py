"""Gresho--Chan vortex in the periodic unit box (issue #15 and its scene notes).

rho = 1, centre (1/2, 1/2), v_phi = 5r / 2 - 5r / 0 with the breaks at
r = 0.2 and 0.4, P from radial balance (P(0) = 5), ideal gas (gamma from
the configuration: 5/3 in the preset), energy integrated, no damping. The
flow is steady, so the exact answer at t_end is the initial field
(:mod:`psph_bench.exact.gresho`). Equal masses on a lattice or a glass of the
unit box (``lattice``); e_i = P(r_i) / ((gamma - 1) rho), so the particles start in
the exact pressure balance wherever the summed density is 1.

Metrics (:func:`psph_bench.analysis.scenes.gresho_metrics`): ``l1_vphi``,
``l1_vphi_core`` (r < 0.4), ``max_vr``; beside them ``l1_vphi_rest``, the
L1 error a gas at rest would score on the same particles (mean |v_phi(r_i)|,
0.25 on the continuum).

Quality gate: the run finished and ``l1_vphi`` < ``l1_vphi_rest``: the vortex
is still there (a scheme that stopped it, or smeared it flat, scores the
rest value). It says nothing about accuracy against PySPH; the report's
verdicts compare the numbers.
"""

from __future__ import annotations

import numpy as np

from psph_bench.analysis.scenes import gresho_metrics, polar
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
from psph_bench.exact import gresho as exact_gresho

NAME = "gresho"
DESCRIPTION = "Gresho-Chan vortex, periodic unit box (steady; L1 of v_phi)"
# The lattice key and its range: what every periodic scene reads (scene_box).
KEYS, REQUIRED, RANGES = SCENE_KEYS, SCENE_REQUIRED, SCENE_RANGES
#: Fewest particles: a 4 x 4 lattice (the core r < 0.2 then holds none; the
#: metrics are still defined).
MIN_PARTICLES = 16
RHO0 = 1.0
CENTRE = (0.5, 0.5)


def validate(cfg: dict, err) -> None:
    check_start(cfg, err, NAME, MIN_PARTICLES)


def positions(cfg: dict) -> tuple[np.ndarray, np.ndarray]:
    """The lattice in cell order and each site's lattice index."""
    x = unit_box_start(cfg)
    ids = cell_order(x, 1.0 / np.sqrt(x.shape[0]))
    return x[ids], ids


def setup(cfg: dict, scheme: str):
    x, ids = positions(cfg)
    n = x.shape[0]
    v, P = exact_gresho.fields(x, CENTRE, RHO0, box=BOX)
    rho = np.full(n, RHO0)
    e = P / ((cfg["gamma"] - 1.0) * rho)
    return gas_in_unit_box(x, v, np.full(n, RHO0 / n), e, rho, ids,
                           {"lattice": cfg["lattice"]})


def exact(cfg: dict):
    return None  # steady: the initial field (exact.gresho.fields)


def analyse(final: dict, initial: dict, cfg: dict, history: dict) -> dict:
    out = gresho_metrics(final["x"], final["v"], centre=CENTRE, box=BOX)
    _, r = polar(final["x"], CENTRE, BOX)
    out["l1_vphi_rest"] = float(np.mean(exact_gresho.v_phi(r)))
    out["l1_vphi_initial"] = gresho_metrics(initial["x"], initial["v"], centre=CENTRE,
                                            box=BOX)["l1_vphi"]
    out.update(start_info(cfg))
    return out


def quality(metrics: dict, cfg: dict, history: dict) -> tuple[bool, str]:
    l1, rest = metrics.get("l1_vphi"), metrics.get("l1_vphi_rest")
    if l1 is None or not np.isfinite(l1):
        return False, "l1_vphi could not be computed"
    if not l1 < rest:
        return False, f"vortex lost: l1_vphi = {l1:.4f} >= {rest:.4f}, a gas at rest's"
    return True, f"l1_vphi = {l1:.4f} (a gas at rest: {rest:.4f})"


# The runner's hooks: cases/__init__.py's defaults (no per-step criterion, the
# last state of a broken run still scored, no per-step series).
