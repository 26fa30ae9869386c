"""Noh's implosion in 2D (Noh 1987; issue #15 and its scene notes).

A cold gas, rho0 = 1 and P0 = 1e-6 (a tiny positive pressure: every scheme
needs c > 0), streams at unit speed towards the origin, v = -r_hat; ideal
gas (gamma 5/3 in the preset), energy integrated, no damping, t = 0.6.
Exact (:mod:`psph_bench.exact.noh`): a shock at r_s = (gamma - 1) t / 2
(0.2), rho = 16 and P = 16/3 behind it, rho = 1 + t/r ahead.

The particles fill the disc r < R = 1.5 on a lattice (``lattice``, equal
masses, the lattice of the square [-R, R]^2 cut to the disc: ``particles.n``
is the total in the disc, the spacing dx = R sqrt(pi / n)); a particle on
the origin (odd lattices) starts at rest. The anchor's resolution, PySPH's
100^2 on [-1, 1]^2 (dx = 0.02), is n = 17,671 here; 50^2 on [-1, 1]^2 is
4,418.

Boundary: none. The disc's edge is free and stays free: the gas there moves
inwards with the stream, away from the vacuum outside, so the edge drifts in
at the stream speed (it is at R - t by t) and no particle ever leaves.
Nothing drives a wave from it: the stream is cold and supersonic, so the
only news of the edge is the density deficit of its particles' kernels, a
support radius deep, spreading at the stream's sound speed (its viscous
heating takes P from 1e-6 to 2-4e-3 by t = 0.6, c ~ 0.05). Measured
with MPM at dx = 0.04, t = 0.6: discs of R = 1.5 and R = 1.98 (the same
lattice about the origin) give binned densities that agree to 1e-5 for
r < 0.65, 1e-3 at 0.73 and 5 % at 0.85 (the edge is at 0.9), and the same
plateau, centre and shock radius to 14 digits (GSPH: the stream's bins to
1e-5 as well; its shocked disc differs by up to 2e-4, which cannot come
from the edge across an undisturbed stream: the different numbering's
round-off). The edge disturbs about 0.25 = 1.75 H0 inside its own position
(H0 = eta(N_ngb) dx the initial support radius). The case takes 2 H0: a run whose clean radius
R - t_end - 2 H0 falls below the outer radius 3 r_s of the pre-shock window
is infeasible (0.61 against 0.6 for the preset at 40 neighbours). A periodic
box would do the same (its images move apart across each face: a free edge
with a gap, not a boundary shock) with 4/pi the particles.

Metrics (:func:`psph_bench.analysis.scenes.noh_metrics`): ``plateau_rho``
(mean rho over r_s/4 < r < 3 r_s/4), ``centre_min_rho`` and
``centre_mean_rho`` (r < r_s/4: wall heating), ``l1_rho_preshock`` (mean
|rho / (1 + t/r) - 1| over 1.5 r_s < r < 3 r_s), ``shock_radius`` (where the
density binned in r_s/10 falls below the half-jump level, 10 at t = 0.6)
and ``shock_radius_exact``; beside them ``plateau_rho_error`` =
plateau_rho / 16 - 1 and ``shock_radius_error`` = |r - r_s| / r_s.

Quality gate: a plateau (``plateau_rho`` within 15 % of 16; PySPH's MPM
anchor is 9 % low) and the shock in its place (``shock_radius_error`` <=
10 %, two bins). A plateau short of 16 pushes the shock out (the shocked
disc must hold the mass the stream brought), so the two fail together.

The time step at P ~ 0: c = 1.3e-3, but every scheme's signal speed holds
the approach speed (c_i + c_j - beta min(v_ij . e_ij, 0)) and pairs across
the centre close at up to 2, so the first step is 0.0053 at dx = 0.04.
"""

from __future__ import annotations

import math

import numpy as np

from psph_bench.analysis.order import hexagonal_lattice
from psph_bench.analysis.scenes import noh_metrics
from psph_bench.cases.scene_box import (
    SCENE_RANGES,
    SCENE_REQUIRED,
    check_start,
    lattice_shape,
)
from psph_bench.density import eta_for_neighbours
from psph_bench.errors import Infeasible
from psph_bench.exact import noh as exact_noh
from psph_bench.lattice import square_lattice
from psph_bench.neighbours import spatial_order
from psph_bench.solver import Particles

NAME = "noh"
DESCRIPTION = "Noh implosion in 2D, free disc r < 1.5 (plateau, wall heating, shock radius)"
# The lattice key (scene_box's, its shared range tightened in validate); not
# the glass section: the unit-box glass does not fit a disc.
KEYS, REQUIRED, RANGES = ("lattice",), SCENE_REQUIRED, {"lattice": SCENE_RANGES["lattice"]}
#: The starts this case builds (``lattice``): the lattices cut to the disc.
STARTS = ("square", "hexagonal")
#: Fewest particles (dx = 0.19): below it a shock of r_s ~ 0.1 spans no spacing.
#: (At t = 0.6 so coarse a disc is infeasible anyway: its edge reaches the window.)
MIN_PARTICLES = 200
RHO0 = 1.0
U0 = 1.0
P_COLD = 1.0e-6
#: Radius of the disc of gas.
RADIUS = 1.5
#: How far inwards the free edge disturbs the stream beyond its own drift
#: u0 t, in initial support radii H0 = eta(N_ngb) dx: measured (module docstring).
EDGE_SUPPORTS = 2.0
#: The pre-shock window of l1_rho_preshock: (1 + PRESHOCK_MARGIN) r_s < r < PRESHOCK_OUTER r_s.
PRESHOCK_MARGIN = 0.5
PRESHOCK_OUTER = 3.0
GATE_PLATEAU = 0.15
GATE_RADIUS = 0.10


def validate(cfg: dict, err) -> None:
    check_start(cfg, err, NAME, MIN_PARTICLES)
    if cfg["lattice"] not in STARTS:
        raise err("lattice", f"the noh case starts on a lattice cut to its disc (lattice: "
                  f"{' | '.join(STARTS)}), got {cfg['lattice']!r}")


def positions(cfg: dict) -> tuple[np.ndarray, np.ndarray, float]:
    """Lattice sites in the disc r < R in cell order, their lattice indices, the spacing.

    The lattice of the square [-R, R]^2 with about 4 n / pi sites
    (:func:`psph_bench.cases.scene_box.lattice_shape`), cut to the disc;
    the spacing is sqrt(area per site).
    """
    kind = cfg["lattice"]
    nx, ny = lattice_shape(int(round(cfg["particles"]["n"] * 4.0 / math.pi)), kind)
    lo, hi = np.full(2, -RADIUS), np.full(2, RADIUS)
    if kind == "square":
        x = square_lattice(nx, ny, lo, hi)
    else:
        x = hexagonal_lattice(nx, ny, hi - lo) + lo
    x = x[np.hypot(x[:, 0], x[:, 1]) < RADIUS]
    dx = 2.0 * RADIUS / math.sqrt(nx * ny)
    ids = spatial_order(x, lo, hi, 2.0 * dx)
    return x[ids], ids, dx


def initial_support(cfg: dict, scheme: str, dx: float) -> float:
    """The support radius H0 = eta(N_ngb) dx of the particles at the start."""
    return eta_for_neighbours(float(cfg["neighbours"][scheme]), 2) * dx


def clean_radius(t: float, H0: float) -> float:
    """Radius inside which the free edge has disturbed nothing by time t, for
    particles that start with the support radius H0."""
    return RADIUS - U0 * t - EDGE_SUPPORTS * H0


def preshock_window(t: float, gamma: float) -> tuple[float, float]:
    """The radii (lo, hi) over which l1_rho_preshock is taken at time t."""
    rs = exact_noh.shock_radius(t, gamma, U0)
    return (1.0 + PRESHOCK_MARGIN) * rs, PRESHOCK_OUTER * rs


def setup(cfg: dict, scheme: str) -> Particles:
    t_end, gamma = float(cfg["t_end"]), float(cfg["gamma"])
    x, ids, dx = positions(cfg)
    _, hi = preshock_window(t_end, gamma)
    clean = clean_radius(t_end, initial_support(cfg, scheme, dx))
    if clean < hi:
        raise Infeasible(f"by t_end = {t_end:g} the free edge of the disc r < {RADIUS:g} "
                         f"disturbs r > {clean:.3g}, inside the pre-shock window's outer "
                         f"radius {hi:.3g} (fewer neighbours or more particles)", t=0.0)
    n = x.shape[0]
    r = np.hypot(x[:, 0], x[:, 1])
    safe = np.where(r > 0.0, r, 1.0)
    v = np.where((r > 0.0)[:, None], -U0 * x / safe[:, None], 0.0)
    m = np.full(n, RHO0 * dx * dx)
    e = np.full(n, P_COLD / ((gamma - 1.0) * RHO0))
    return Particles(
        x=x, v=v, m=m, e=e, spacing=np.full(n, dx), dim=2,
        box_lo=np.full(2, -RADIUS), box_hi=np.full(2, RADIUS), periodic=(False, False),
        walls=False, energy=True, rho0=None, damping_time=0.0, ids=ids.astype(np.int64),
        info={"lattice": cfg["lattice"], "spacing": dx, "clean_radius": clean})


def exact(cfg: dict):
    return None  # closed form: exact.noh.profile(r, t, gamma)


def analyse(final: dict, initial: dict, cfg: dict, history: dict) -> dict:
    t, gamma = float(final["t"]), float(cfg["gamma"])
    lo, hi = preshock_window(t, gamma)
    rs = exact_noh.shock_radius(t, gamma, U0)
    out = noh_metrics(final["x"], final["rho"], t, gamma=gamma, r_max=hi,
                      margin=lo / rs - 1.0, rho0=RHO0, u0=U0)
    out["plateau_rho_error"] = out["plateau_rho"] / out["plateau_rho_exact"] - 1.0
    out["shock_radius_error"] = abs(out["shock_radius"] - rs) / rs
    out["preshock_window"] = [lo, hi]
    dx = math.sqrt(float(initial["m"][0]) / RHO0)
    out["clean_radius"] = clean_radius(t, initial_support(cfg, cfg["schemes"][0], dx))
    out["lattice"] = cfg["lattice"]
    return out


def quality(metrics: dict, cfg: dict, history: dict) -> tuple[bool, str]:
    dp, dr = metrics.get("plateau_rho_error"), metrics.get("shock_radius_error")
    if dp is None or not np.isfinite(dp):
        return False, "no particles in the plateau"
    if dr is None or not np.isfinite(dr):
        return False, "no shock found in the binned density"
    rho, ex = metrics["plateau_rho"], metrics["plateau_rho_exact"]
    if abs(dp) > GATE_PLATEAU:
        return False, f"no plateau: mean rho {rho:.4g} there, {100 * dp:+.0f} % off {ex:.4g}"
    if dr > GATE_RADIUS:
        return False, (f"shock radius {metrics['shock_radius']:.4g} off the exact "
                       f"{metrics['shock_radius_exact']:.4g} by {100 * dr:.0f} % (> 10 %)")
    return True, (f"plateau rho {rho:.4g} (exact {ex:.4g}), shock at "
                  f"{metrics['shock_radius']:.4g} (exact {metrics['shock_radius_exact']:.4g})")


# The runner's hooks: cases/__init__.py's defaults (no per-step criterion, the
# last state of a broken run still scored, no per-step series).
