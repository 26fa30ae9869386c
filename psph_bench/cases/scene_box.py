"""What the periodic 2D scenes share: the unit box, its lattices, an ideal gas.

Gresho, Kelvin--Helmholtz and the pressure-equilibrium square (issue #15)
all run in the periodic unit box with an integrated ideal-gas energy and no
damping; their particles start on a lattice (``lattice: square`` by default,
or ``hexagonal``: rows dx/2 apart, stretched to fit the box) or on a glass
(``lattice: glass``: n particles settled by the suite's settling case,
cached by its parameters; :mod:`psph_bench.cases.glass`). ``particles.n``
is the total: the nearest lattice that fits is used (a glass has exactly n)
and the run's JSON reports the count (``n_particles``).
"""

from __future__ import annotations

import math

import numpy as np

from psph_bench.analysis.order import hexagonal_lattice
from psph_bench.cases import glass
from psph_bench.lattice import square_lattice
from psph_bench.neighbours import spatial_order
from psph_bench.solver import Particles

__all__ = ["BOX", "LATTICES", "SCENE_KEYS", "SCENE_REQUIRED", "SCENE_RANGES", "lattice_shape",
           "unit_box_lattice", "unit_box_start", "start_info", "check_start", "check_glass",
           "cell_order", "gas_in_unit_box"]

BOX = (1.0, 1.0)
#: The starts a scene may take (``lattice`` key): two lattices and the glass.
LATTICES = ("square", "hexagonal", "glass")
#: The top-level keys every periodic scene reads, and their ranges (a case
#: module's KEYS / REQUIRED / RANGES; cases/__init__.py).
SCENE_KEYS = ("lattice", "glass")
SCENE_REQUIRED: dict[str, tuple[str, ...]] = {}
SCENE_RANGES = {"lattice": LATTICES, "glass.scheme": glass.GLASS_SCHEMES,
                "glass.neighbours": "> 1", "glass.seed": ">= 0",
                "glass.damping_time": "> 0", "glass.t_max": "> 0",
                "glass.settle_ke_ratio": "(0, 1]"}


def lattice_shape(n: int, kind: str) -> tuple[int, int]:
    """(nx, ny) of the ``kind`` lattice of the unit box nearest ``n`` sites in total.

    Square: nx = ny = round(sqrt(n)). Hexagonal: an even number of rows
    ny ~ sqrt(2 n / sqrt(3)) (so rows lie sqrt(3)/2 site spacings apart:
    ny = nx 2 / sqrt(3)) and nx = round(n / ny) sites per row.
    """
    if kind == "square":
        s = max(2, int(round(math.sqrt(n))))
        return s, s
    if kind != "hexagonal":  # a glass is no lattice: unit_box_start makes it
        raise ValueError(f"no lattice {kind!r} (square | hexagonal)")
    ny = max(2, 2 * int(round(math.sqrt(2.0 * n / math.sqrt(3.0)) / 2.0)))
    return max(1, int(round(n / ny))), ny


def unit_box_lattice(n: int, kind: str) -> np.ndarray:
    """Sites of the lattice of :func:`lattice_shape` in the unit box, shape (nx ny, 2)."""
    nx, ny = lattice_shape(n, kind)
    if kind == "square":
        return square_lattice(nx, ny)
    return hexagonal_lattice(nx, ny, BOX)


#: How each ``lattice`` value fills the unit box with about ``n`` sites.
STARTS = {"square": lambda cfg, n: unit_box_lattice(n, "square"),
          "hexagonal": lambda cfg, n: unit_box_lattice(n, "hexagonal"),
          "glass": lambda cfg, n: glass.unit_glass(cfg, n)[0]}


def unit_box_start(cfg: dict, n: int | None = None) -> np.ndarray:
    """The scene's start in the unit box, shape (n_used, 2): the lattice of
    ``cfg["lattice"]`` nearest ``n`` sites (default ``particles.n``), or the
    glass of exactly ``n`` particles (made once, then read from its cache)."""
    return STARTS[cfg["lattice"]](cfg, cfg["particles"]["n"] if n is None else n)


def start_info(cfg: dict, n: int | None = None) -> dict:
    """The start's part of a scene's metrics: ``lattice`` and, on a glass,
    ``glass`` (its cache key, file, density scatter, order parameter, cost)."""
    out: dict = {"lattice": cfg["lattice"]}
    if cfg["lattice"] == "glass":
        out["glass"] = glass.describe(cfg, cfg["particles"]["n"] if n is None else n)
    return out


def check_start(cfg: dict, err, name: str, min_particles: int, n_glass: int | None = None) -> None:
    """The start a scene asks for can be made: the scenes are 2D;
    ``particles.n`` must give at least ``min_particles``; a glass start
    (:func:`check_glass`) has ``n_glass`` particles (default particles.n)."""
    if cfg["dimension"] != 2:
        raise err("dimension", f"the {name} case is 2D (dimension: 2), got {cfg['dimension']}")
    if cfg["particles"]["n"] < min_particles:
        raise err("particles.n", f"the {name} case needs at least {min_particles} particles, "
                  f"got {cfg['particles']['n']}")
    check_glass(cfg, err, cfg["particles"]["n"] if n_glass is None else n_glass)


def check_glass(cfg: dict, err, n_glass: int) -> None:
    """On ``lattice: glass``, the settle's ``glass.neighbours`` below the
    glass's ``n_glass`` particles, as config.py holds each scheme's count
    below particles.n: a support holding the whole glass is no kernel
    estimate, and 1e9 asked a 2048^3 search grid (a MemoryError)."""
    if cfg["lattice"] != "glass":
        return
    ngb = cfg["glass"]["neighbours"]
    if ngb >= n_glass:
        raise err("glass.neighbours", f"must be below the glass's particle count, {n_glass} "
                  f"(from particles.n = {cfg['particles']['n']}), got {ngb!r}")


def cell_order(x: np.ndarray, spacing: float) -> np.ndarray:
    """A reproducible numbering in cells of two spacings (pair loops read nearby
    memory; every scheme numbers alike), as the settling case does."""
    return spatial_order(x, np.zeros(2), np.asarray(BOX), 2.0 * spacing)


def gas_in_unit_box(x, v, m, e, rho, ids, info: dict) -> Particles:
    """An ideal gas with integrated energy in the periodic unit box, undamped.

    ``rho`` (n,) is the set-up's density at each particle; it only sets the
    initial (m/rho)^(1/2) that bounds H; ``ids`` the lattice index of each.
    """
    return Particles(
        x=np.ascontiguousarray(x, dtype=float), v=np.ascontiguousarray(v, dtype=float),
        m=np.asarray(m, dtype=float), e=np.asarray(e, dtype=float),
        spacing=np.sqrt(np.asarray(m, dtype=float) / np.asarray(rho, dtype=float)), dim=2,
        box_lo=np.zeros(2), box_hi=np.asarray(BOX), periodic=(True, True), walls=False,
        energy=True, rho0=None, damping_time=0.0, ids=np.asarray(ids, dtype=np.int64), info=info)
