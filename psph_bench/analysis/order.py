"""Order of a 2D particle set: the order parameter, its lattice floor and g(r).

The order parameter is the paper's eq. 17, made well defined as in
docs/metrics.md ("Order parameter"):

    varsigma = 100 / (s d_l) * sum_k |d_l - d_k|       (percent)

* d_l = sqrt(2 A / (sqrt(3) N)) is the spacing of the ideal hexagonal lattice
  with the same number density (N particles in area A);
* the pairs k are the distinct nearest-neighbour pairs, each particle
  contributing its 6 nearest neighbours (minimum-image distances in the
  periodic box), duplicates (i, j) = (j, i) removed; s is their count and d_k
  the pair distance.

A periodic box only admits lattices commensurate with it, so the most regular
arrangement of N sites need not reach 0: :func:`lattice_floor` searches the
lattices that fit.  Pure numpy/scipy; nothing here reads files or imports a
scheme.
"""

from __future__ import annotations

import functools
from typing import Literal

import numpy as np
from scipy.spatial import cKDTree

__all__ = [
    "hex_spacing",
    "hexagonal_lattice",
    "lattice_floor",
    "order_parameter",
    "rdf",
]

_N_NEIGHBOURS = 6
_SQRT3 = np.sqrt(3.0)


def _box2(box) -> np.ndarray:
    b = np.asarray(box, dtype=np.float64).reshape(-1)
    if b.shape != (2,) or not np.all(b > 0) or not np.all(np.isfinite(b)):
        raise ValueError(f"box must be two positive lengths (Lx, Ly), got {box!r}")
    return b


def _wrap(x, box: np.ndarray) -> np.ndarray:
    """Positions as an (N, 2) float array folded into [0, L) (cKDTree's requirement)."""
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != 2:
        raise ValueError(f"x must have shape (N, 2), got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("x contains non-finite positions")
    x = np.mod(x, box)
    # np.mod can round a tiny negative coordinate up to exactly L.
    return np.where(x >= box, x - box, x)


def hex_spacing(n: int, area: float) -> float:
    """Spacing of the ideal hexagonal lattice of ``n`` sites in ``area``.

    Parameters
    ----------
    n : int
        Number of sites.
    area : float
        Area they fill.

    Returns
    -------
    float
        d_l = sqrt(2 A / (sqrt(3) N)) (each site of a hexagonal lattice of
        spacing d owns an area sqrt(3) d^2 / 2).
    """
    if n <= 0 or area <= 0:
        raise ValueError(f"need n > 0 and area > 0, got n={n}, area={area}")
    return float(np.sqrt(2.0 * area / (_SQRT3 * n)))


def _neighbour_pairs(x: np.ndarray, box: np.ndarray) -> np.ndarray:
    """Distances of the distinct 6-nearest-neighbour pairs, shape (s,)."""
    n = x.shape[0]
    if n <= _N_NEIGHBOURS:
        raise ValueError(f"need more than {_N_NEIGHBOURS} particles, got {n}")
    tree = cKDTree(x, boxsize=box)
    dist, idx = tree.query(x, k=_N_NEIGHBOURS + 1)
    me = np.arange(n)[:, None]
    keep = idx != me
    # Normally the particle itself comes first (distance 0); with 7 or more
    # coincident particles it may be absent, and then the 7th is dropped.
    no_self = keep.all(axis=1)
    keep[no_self, _N_NEIGHBOURS] = False
    i = np.broadcast_to(me, idx.shape)[keep]
    j = idx[keep]
    d = dist[keep]
    key = np.minimum(i, j).astype(np.int64) * n + np.maximum(i, j)
    _, first = np.unique(key, return_index=True)
    return d[first]


def order_parameter(x, box) -> float:
    """Order parameter varsigma of a periodic 2D particle set, in percent.

    Parameters
    ----------
    x : array_like, shape (N, 2)
        Positions; folded into the periodic box [0, Lx) x [0, Ly), so any
        lower corner works.
    box : array_like, shape (2,)
        Box lengths (Lx, Ly).

    Returns
    -------
    float
        varsigma = 100 / (s d_l) sum_k |d_l - d_k| over the s distinct pairs
        formed by each particle and its 6 nearest neighbours (minimum-image
        distances), d_l = :func:`hex_spacing` (N, Lx Ly).  0 for a perfect
        hexagonal lattice.

    Notes
    -----
    Lattices with ties in the 6-neighbour shell (a square lattice: 4 at a,
    4 at a sqrt 2) give a value that depends on how the ties are broken.
    """
    b = _box2(box)
    xw = _wrap(x, b)
    d_l = hex_spacing(xw.shape[0], float(b.prod()))
    d = _neighbour_pairs(xw, b)
    return float(100.0 * np.abs(d_l - d).sum() / (d.size * d_l))


def hexagonal_lattice(nx: int, ny: int, box) -> np.ndarray:
    """Row-aligned hexagonal lattice of ``nx * ny`` sites filling a periodic box.

    ``ny`` rows parallel to x, each of ``nx`` sites spaced dx = Lx/nx, rows
    dy = Ly/ny apart, odd rows shifted by dx/2.  It is regular (all
    neighbour distances equal) when dy/dx = sqrt(3)/2, i.e. for
    box = (nx a, ny a sqrt(3)/2); otherwise it is the same lattice stretched
    to fit.  ``ny`` must be even for the lattice to be periodic in y.

    Parameters
    ----------
    nx, ny : int
        Sites per row and number of rows (even).
    box : array_like, shape (2,)
        Box lengths (Lx, Ly); the sites lie in (0, Lx) x (0, Ly).

    Returns
    -------
    ndarray, shape (nx * ny, 2)
        Positions, row by row.
    """
    b = _box2(box)
    if nx < 1 or ny < 2 or ny % 2:
        raise ValueError(f"need nx >= 1 and an even ny >= 2, got nx={nx}, ny={ny}")
    dx, dy = b[0] / nx, b[1] / ny
    j, i = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
    x = (i + 0.25 + 0.5 * (j % 2)) * dx
    y = (j + 0.5) * dy
    return np.column_stack([x.ravel(), y.ravel()])


# ---------------------------------------------------------------------------
# Lattice floor
# ---------------------------------------------------------------------------


def _sheared_lattice(a: int, d: int, m: int, box: np.ndarray) -> np.ndarray:
    """The Bravais lattice with ``d`` rows of ``a`` sites, row j shifted by j m/d site spacings.

    Every lattice of n = a d sites commensurate with the periodic box is one
    of these for exactly one (a, d, m), 0 <= m < d (Hermite normal form).
    """
    j, i = np.meshgrid(np.arange(d), np.arange(a), indexing="ij")
    u = np.mod((i + 0.5 + j * m / d) / a, 1.0)
    v = (j + 0.5) / d
    return np.column_stack([u.ravel() * box[0], v.ravel() * box[1]])


def _reduced_shell(a: int, d: int, m: int, box: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Lengths of +-b1, +-b2, +-b3 (the 6-neighbour shell of the infinite lattice).

    Returns the three lengths (sorted), the angle between b1 and b2 in
    degrees (in [60, 90] after reduction) and the angle of b1 to the x axis.
    """
    b1 = np.array([box[0] / a, 0.0])
    b2 = np.array([box[0] * m / (a * d), box[1] / d])
    while True:  # Lagrange-Gauss reduction
        if b1 @ b1 > b2 @ b2:
            b1, b2 = b2, b1
        mu = np.round((b1 @ b2) / (b1 @ b1))
        if mu == 0:
            break
        b2 = b2 - mu * b1
    if b1 @ b2 < 0:
        b2 = -b2
    b3 = b2 - b1
    lengths = np.sort(np.sqrt([b1 @ b1, b2 @ b2, b3 @ b3]))
    angle = np.degrees(np.arccos(np.clip((b1 @ b2) / np.sqrt((b1 @ b1) * (b2 @ b2)), -1, 1)))
    tilt = np.degrees(np.arctan2(b1[1], b1[0])) % 180.0
    return lengths, float(angle), float(tilt)


def _shell_estimate(lengths: np.ndarray, d_l: float) -> float:
    # Bravais lattice, no ties: each site's 6 neighbours are +-b1, +-b2, +-b3
    # and every pair is mutual, so s = 3 N and each length occurs N times.
    return float(100.0 * np.abs(d_l - lengths).sum() / (3.0 * d_l))


def _hexagonal_candidates(n: int, box: np.ndarray):
    """Row-aligned stretched hexagonal lattices: rows along x (even ny) or along y."""
    for ny in range(2, n + 1, 2):
        if n % ny:
            continue
        nx = n // ny
        x = hexagonal_lattice(nx, ny, box)
        yield x, (nx, ny, "x")
        xt = hexagonal_lattice(nx, ny, box[::-1])[:, ::-1]
        yield xt, (nx, ny, "y")


@functools.lru_cache(maxsize=64)
def _floor_cached(n: int, lx: float, ly: float, family: str, n_verify: int) -> tuple[float, str]:
    box = np.array([lx, ly])
    d_l = hex_spacing(n, lx * ly)

    if family == "hexagonal":
        best = (np.inf, "")
        for x, (nx, ny, axis) in _hexagonal_candidates(n, box):
            value = order_parameter(x, box)
            if value < best[0]:
                along, across = (lx, ly) if axis == "x" else (ly, lx)
                sx = (along / nx) / d_l  # site spacing along the rows, ideal 1
                sy = (across / ny) / (d_l * _SQRT3 / 2)  # row spacing, ideal 1
                best = (
                    value,
                    f"hexagonal {nx} x {ny} ({nx} sites per row, {ny} rows along {axis}), "
                    f"stretched by {sx:.4f} along the rows and {sy:.4f} across them "
                    f"relative to the ideal hexagonal lattice of spacing d_l = {d_l:.6g}",
                )
        if not np.isfinite(best[0]):
            raise ValueError(
                f"no row-aligned hexagonal lattice of {n} sites (n has no even factor)"
            )
        return best

    # family == "any": every Bravais lattice of n sites that fits the torus,
    # screened with the exact shell formula, the best few verified by
    # order_parameter on the actual points (which also settles ties and the
    # minimum-image subtleties of very small n).
    screened = []
    for a in range(1, n + 1):
        if n % a:
            continue
        d = n // a
        for m in range(d):
            lengths, angle, tilt = _reduced_shell(a, d, m, box)
            screened.append((_shell_estimate(lengths, d_l), a, d, m, lengths, angle, tilt))
    screened.sort(key=lambda t: t[0])
    best = (np.inf, "")
    for _, a, d, m, lengths, angle, tilt in screened[:n_verify]:
        value = order_parameter(_sheared_lattice(a, d, m, box), box)
        if value < best[0]:
            rel = ", ".join(f"{v:.4f}" for v in lengths / d_l)
            best = (
                value,
                f"Bravais lattice of {n} sites, {d} rows of {a} with row shift {m}/{d} of "
                f"the site spacing; neighbour distances {rel} d_l (d_l = {d_l:.6g}), "
                f"angle between basis vectors {angle:.2f} deg, shortest one at "
                f"{tilt:.2f} deg to x",
            )
    return best


def lattice_floor(
    n: int,
    box,
    family: Literal["any", "hexagonal"] = "any",
    n_verify: int = 32,
) -> tuple[float, str]:
    """Lowest order parameter a lattice of ``n`` sites reaches in the periodic box.

    Parameters
    ----------
    n : int
        Number of sites (exactly; no vacancies).
    box : array_like, shape (2,)
        Box lengths (Lx, Ly).
    family : {"any", "hexagonal"}
        ``"any"``: every Bravais lattice of ``n`` sites commensurate with the
        box (sigma(n) of them, the sum of the divisors of n: ``d`` rows of
        ``a`` sites, row j shifted by j m / d site spacings, tilted lattices
        included).  ``"hexagonal"``: the row-aligned hexagonal lattices
        (:func:`hexagonal_lattice`, an even number of rows along x, or the
        same along y) stretched to fit the box; this is the "stretched
        hexagonal" floor of docs/metrics.md.
    n_verify : int
        For ``"any"``: how many of the best candidates by the exact
        6-neighbour-shell formula are checked with :func:`order_parameter`
        on the actual points.

    Returns
    -------
    value : float
        The minimum varsigma in percent.
    description : str
        The lattice that reaches it.

    Notes
    -----
    Results are cached per (n, box, family, n_verify).
    """
    b = _box2(box)
    if n <= _N_NEIGHBOURS:
        raise ValueError(f"need n > {_N_NEIGHBOURS}, got {n}")
    if family not in ("any", "hexagonal"):
        raise ValueError(f"family must be 'any' or 'hexagonal', got {family!r}")
    return _floor_cached(int(n), float(b[0]), float(b[1]), family, int(n_verify))


# ---------------------------------------------------------------------------
# Radial distribution function
# ---------------------------------------------------------------------------


def rdf(x, box, r_max: float | None = None, nbins: int = 100) -> tuple[np.ndarray, np.ndarray]:
    """Radial distribution function g(r) of a periodic 2D particle set.

    Parameters
    ----------
    x : array_like, shape (N, 2)
        Positions (folded into the box).
    box : array_like, shape (2,)
        Box lengths (Lx, Ly).
    r_max : float, optional
        Outer radius, at most min(Lx, Ly) / 2 (the minimum-image limit);
        that is the default.
    nbins : int
        Number of equal-width bins on [0, r_max].

    Returns
    -------
    r : ndarray, shape (nbins,)
        Bin centres.
    g : ndarray, shape (nbins,)
        Pair counts per bin over those of an ideal gas of the same density,
        N (N - 1) / A * pi (r_{k+1}^2 - r_k^2) ordered pairs, so that the
        expectation is 1 for uncorrelated (Poisson) positions.
    """
    b = _box2(box)
    xw = _wrap(x, b)
    n = xw.shape[0]
    if n < 2:
        raise ValueError("need at least 2 particles")
    limit = 0.5 * float(b.min())
    if r_max is None:
        r_max = limit
    if not 0 < r_max <= limit * (1 + 1e-12):
        raise ValueError(f"r_max must be in (0, min(box)/2 = {limit}], got {r_max}")
    if nbins < 1:
        raise ValueError(f"nbins must be positive, got {nbins}")
    edges = np.linspace(0.0, r_max, nbins + 1)
    tree = cKDTree(xw, boxsize=b)
    cumulative = tree.count_neighbors(tree, edges).astype(np.float64)  # ordered, incl. self
    counts = np.diff(cumulative)
    ideal = n * (n - 1) / float(b.prod()) * np.pi * np.diff(edges**2)
    return 0.5 * (edges[1:] + edges[:-1]), counts / ideal
