"""Metrics of the 2D scene battery (issue #15): pure functions of particle arrays.

Each function takes the arrays of one snapshot (positions ``x`` shape (n, d),
velocities ``v`` (n, d), densities, pressures, masses (n,)) and the scene's
numbers, and returns a JSON-ready dict whose keys are the metric names of
the issue's table. None reads a file, a scheme or a configuration. The
definitions (the docstrings, collected in ``METRIC_NOTES``) are the
contract, to be copied into docs/metrics.md:

* Gresho: ``l1_vphi`` = mean_i |v_phi,i - v_phi(r_i)| over all particles;
  ``l1_vphi_core`` the same over r_i < 0.4; ``max_vr`` = max_i |v_r,i|.
* Noh: ``plateau_rho`` = mean rho_i over r_s/4 < r_i < 3 r_s/4;
  ``centre_min_rho`` (and ``centre_mean_rho``) over r_i < r_s/4;
  ``l1_rho_preshock`` = mean_i |rho_i / rho_exact(r_i) - 1| over
  (1 + margin) r_s < r_i < r_max; ``shock_radius`` = first radius beyond
  r_s/2 where the binned density falls below the half-jump level.
* Sedov: ``shock_radius`` = radius of the peak of the binned density
  (parabola through the peak bin and its neighbours); ``shock_radius_front``
  = where the binned density, outside its peak, falls half-way from the peak
  to rho0 (the front); ``shock_radius_exact``;
  ``peak_rho_ratio`` = peak binned rho / exact post-shock rho; ``l1_rho`` =
  mean over the non-empty bins with centre < 1.2 r_s of |<rho_i> - <rho_exact(r_i)>|.
* Kelvin--Helmholtz: ``mode_amplitude`` M (McNally et al. 2012 eq. 6--8);
  ``growth_rate`` = slope of ln M fitted over the linear phase;
  ``growth_rate_linear`` the eigenvalue of :mod:`psph_bench.exact.kelvin_helmholtz`.
* Square: ``v_rms`` = sqrt(mean_i |v_i|^2); ``l1_p`` = mean_i |P_i - P0|;
  ``escaped`` = particles that started in the square found outside the
  square grown by one mean dense spacing.
* Taylor--Green: ``decay_rate_error`` = |b_fit - b| / |b| with b_fit the
  fitted slope of ln A(t), A the projection of v on the vortex's mode (half
  the slope of ln E_kin(t) where no amplitude series is given), up to where
  A fell below 1 % of its start (``decay_fit_cut_t``); ``l1_u`` = mean_i |v_i - v_exact(x_i, t)| / (U e^{bt});
  ``max_density_error`` = max_i |rho_i / rho0 - 1|.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from psph_bench.exact import gresho as _gresho
from psph_bench.exact import noh as _noh
from psph_bench.exact import square as _square
from psph_bench.exact import taylor_green as _tg
from psph_bench.exact.sedov import SedovSolution

__all__ = [
    "METRIC_NOTES",
    "polar",
    "radial_bins",
    "gresho_metrics",
    "noh_metrics",
    "sedov_metrics",
    "mode_amplitude",
    "fit_growth_rate",
    "kelvin_helmholtz_metrics",
    "square_metrics",
    "fit_decay_rate",
    "taylor_green_amplitude",
    "fit_amplitude_rate",
    "taylor_green_metrics",
]


# ---------------------------------------------------------------------------
# Shared geometry
# ---------------------------------------------------------------------------


def polar(x, centre, box=None):
    """Offsets from ``centre`` (minimum image when ``box`` is given) and their lengths.

    Parameters
    ----------
    x : array_like, shape (n, d)
    centre : array_like, shape (d,)
    box : array_like, shape (d,), optional
        Periodic box lengths.

    Returns
    -------
    d : ndarray, shape (n, d)
    r : ndarray, shape (n,)
    """
    d = np.asarray(x, dtype=float) - np.asarray(centre, dtype=float)
    if box is not None:
        b = np.asarray(box, dtype=float)
        d = d - b * np.round(d / b)
    return d, np.sqrt(np.sum(d * d, axis=1))


def radial_bins(r, f, dr: float, r_max: float):
    """Mean of ``f`` in radial bins [k dr, (k+1) dr) up to ``r_max``.

    Returns
    -------
    centres, means, counts : ndarray, shape (nbins,)
        Empty bins have mean NaN.
    """
    if not dr > 0:
        raise ValueError(f"dr must be > 0, got {dr}")
    nb = max(1, int(math.ceil(r_max / dr)))
    r = np.asarray(r, dtype=float)
    k = np.floor(r / dr).astype(np.int64)
    keep = (k >= 0) & (k < nb)
    counts = np.bincount(k[keep], minlength=nb)
    sums = np.bincount(k[keep], weights=np.asarray(f, dtype=float)[keep], minlength=nb)
    with np.errstate(invalid="ignore", divide="ignore"):
        means = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
    return (np.arange(nb) + 0.5) * dr, means, counts


# ---------------------------------------------------------------------------
# Gresho--Chan vortex
# ---------------------------------------------------------------------------


def gresho_metrics(x, v, *, centre=(0.5, 0.5), box=(1.0, 1.0)) -> dict:
    """Gresho--Chan vortex errors against the (steady) exact v_phi.

    With r_i the minimum-image distance to ``centre`` and (v_r, v_phi) the
    polar components of v_i:

    * ``l1_vphi`` = mean over all particles of |v_phi,i - v_phi(r_i)|;
    * ``l1_vphi_core`` = the same mean over the particles with r_i < 0.4;
    * ``max_vr`` = max_i |v_r,i| (0 exactly; particles at r = 0 count 0).
    """
    d, r = polar(x, centre, box)
    v = np.asarray(v, dtype=float)
    safe = np.where(r > 0.0, r, 1.0)
    v_r = (v[:, 0] * d[:, 0] + v[:, 1] * d[:, 1]) / safe
    v_p = (-v[:, 0] * d[:, 1] + v[:, 1] * d[:, 0]) / safe
    err = np.abs(v_p - _gresho.v_phi(r))
    core = r < _gresho.R_OUTER
    return {"l1_vphi": float(err.mean()),
            "l1_vphi_core": float(err[core].mean()) if core.any() else float("nan"),
            "max_vr": float(np.max(np.abs(np.where(r > 0.0, v_r, 0.0))))}


# ---------------------------------------------------------------------------
# Noh
# ---------------------------------------------------------------------------


def _falling_crossing(centres, means, level, r_from):
    """First radius beyond ``r_from`` where the binned profile drops below ``level``.

    Linear interpolation between the last bin centre at or above the level
    and the first below it; NaN if it never drops (or never rises above).
    """
    ok = np.isfinite(means) & (centres > r_from)
    c, m = centres[ok], means[ok]
    above = m >= level
    if not above.any():
        return float("nan")
    start = int(np.argmax(above))
    below = np.nonzero(~above[start:])[0]
    if below.size == 0:
        return float("nan")
    j = start + int(below[0])
    c0, c1, m0, m1 = c[j - 1], c[j], m[j - 1], m[j]
    return float(c0 + (m0 - level) / (m0 - m1) * (c1 - c0))


def noh_metrics(x, rho, t: float, *, gamma: float, r_max: float, centre=(0.0, 0.0),
                dr: float | None = None, margin: float = 0.5, rho0: float = 1.0,
                u0: float = 1.0) -> dict:
    """Noh implosion metrics at time ``t`` (dimension from ``x``).

    With r_s = u0 (gamma - 1) t / 2 the exact shock radius:

    * ``plateau_rho`` = mean rho_i over r_s/4 < r_i < 3 r_s/4 (exact
      rho0 ((gamma+1)/(gamma-1))^d = 16 in 2D);
    * ``centre_min_rho``, ``centre_mean_rho`` = min and mean rho_i over
      r_i < r_s/4 (wall heating shows as a deficit);
    * ``l1_rho_preshock`` = mean_i |rho_i / rho_exact(r_i) - 1| over the
      unshocked stream (1 + margin) r_s < r_i < r_max; ``r_max`` must keep
      out what the outer boundary has disturbed by t;
    * ``shock_radius`` = the first radius beyond r_s/2 where the density,
      averaged in radial bins of width ``dr`` (default r_s/10), falls below
      the half-jump level (rho_post + rho_exact(r_s+)) / 2, interpolated
      linearly between bin centres; ``shock_radius_exact`` = r_s.
    """
    x = np.asarray(x, dtype=float)
    rho = np.asarray(rho, dtype=float)
    dim = x.shape[1]
    _, r = polar(x, centre)
    rs = _noh.shock_radius(t, gamma, u0)
    post = _noh.post_shock(gamma, dim, rho0, u0)["rho"]
    plateau = (r > 0.25 * rs) & (r < 0.75 * rs)
    core = r < 0.25 * rs
    pre = (r > (1.0 + margin) * rs) & (r < r_max)
    rho_ex = _noh.pre_shock_density(np.where(pre, r, 1.0), t, dim, rho0, u0)
    level = 0.5 * (post + float(_noh.pre_shock_density(rs, t, dim, rho0, u0)))
    step = dr if dr is not None else rs / 10.0
    c, m, _ = radial_bins(r, rho, step, min(r_max, 3.0 * rs))
    nan = float("nan")
    return {
        "plateau_rho": float(rho[plateau].mean()) if plateau.any() else nan,
        "plateau_rho_exact": float(post),
        "centre_min_rho": float(rho[core].min()) if core.any() else nan,
        "centre_mean_rho": float(rho[core].mean()) if core.any() else nan,
        "l1_rho_preshock": float(np.mean(np.abs(rho[pre] / rho_ex[pre] - 1.0))) if pre.any() else nan,
        "shock_radius": _falling_crossing(c, m, level, 0.5 * rs),
        "shock_radius_exact": float(rs),
    }


# ---------------------------------------------------------------------------
# Sedov--Taylor
# ---------------------------------------------------------------------------


def sedov_metrics(x, rho, t: float, solution: SedovSolution, *, dr: float,
                  centre=None) -> dict:
    """Sedov--Taylor blast metrics at time ``t`` against ``solution``.

    Densities are averaged in radial bins of width ``dr`` (the particle
    spacing is the natural choice) about ``centre`` (default the origin):

    * ``shock_radius`` = radius of the peak of the binned density, refined
      by the vertex of the parabola through the peak bin and its two
      neighbours (clamped to that bin);
    * ``shock_radius_front`` = the first radius outside the peak bin where
      the binned density falls below (peak + rho0) / 2, interpolated
      linearly between bin centres (PySPH's anchor calls it the half-jump).
      The kernel smooths the jump over about a support radius on both sides
      of r_s, so the smoothed peak sits inside r_s while the half-height of
      its outer flank stays near it: on the exact profile smoothed by the
      kernel (Wendland C4, 40 neighbours) and binned so, the peak lies 4.4 %
      inside r_s at 64^2 and 3.5 % at 104^2, the front 1.8 % and 0.75 %
      outside (tests/test_scene_metrics.py);
    * ``shock_radius_exact`` = xi0 (E t^2 / rho0)^(1/(d+2));
    * ``peak_rho_ratio`` = the peak binned density over the exact post-shock
      density rho0 (gamma + 1) / (gamma - 1);
    * ``l1_rho`` = mean over the non-empty bins whose centre lies below
      1.2 r_s of |<rho_i>_bin - <rho_exact(r_i)>_bin|: both averaged over
      the same particles, so the exact jump is binned as the data are.
    """
    x = np.asarray(x, dtype=float)
    rho = np.asarray(rho, dtype=float)
    _, r = polar(x, np.zeros(x.shape[1]) if centre is None else centre)
    rs = solution.shock_radius(t)
    r_out = 1.2 * rs
    c, m, n = radial_bins(r, rho, dr, r_out + dr)
    _, m_ex, _ = radial_bins(r, solution.profile(r, t)[0], dr, r_out + dr)
    valid = np.isfinite(m)
    k = int(np.nanargmax(np.where(valid, m, -np.inf)))
    r_peak = c[k]
    if 0 < k < len(m) - 1 and valid[k - 1] and valid[k + 1]:
        den = m[k - 1] - 2.0 * m[k] + m[k + 1]
        if den < 0.0:
            r_peak = c[k] + float(np.clip(0.5 * (m[k - 1] - m[k + 1]) / den, -0.5, 0.5)) * dr
    g = solution.gamma
    inside = valid & (c < r_out)
    front = _falling_crossing(c, m, 0.5 * (m[k] + solution.rho0), c[k] - 0.5 * dr)
    return {
        "shock_radius": float(r_peak),
        "shock_radius_front": front,
        "shock_radius_exact": float(rs),
        "peak_rho_ratio": float(m[k] / (solution.rho0 * (g + 1.0) / (g - 1.0))),
        "l1_rho": float(np.mean(np.abs(m[inside] - m_ex[inside]))),
    }


# ---------------------------------------------------------------------------
# Kelvin--Helmholtz
# ---------------------------------------------------------------------------


def mode_amplitude(x, v, m, rho, wavelength: float = 0.5) -> float:
    """McNally et al. (2012) eq. 6--8: the amplitude M of the seeded v_y mode.

    In the periodic unit box, with V_i = m_i / rho_i, k = 2 pi / wavelength and
    w_i = exp(-k |y_i - 1/4|) for y_i < 1/2, exp(-k |(1 - y_i) - 1/4|) else:

        s = sum_i v_y,i V_i w_i sin(k x_i),  c = sum_i v_y,i V_i w_i cos(k x_i),
        d = sum_i V_i w_i,                   M = 2 sqrt((s/d)^2 + (c/d)^2).

    M equals A for v_y = A sin(k x) on any lattice that samples x evenly.
    """
    k = 2.0 * math.pi / wavelength
    s, c, d = _mode_sums(np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(v, dtype=float),
                         np.ascontiguousarray(m, dtype=float),
                         np.ascontiguousarray(rho, dtype=float), k)
    return float(2.0 * math.hypot(s / d, c / d))


@njit(cache=True)
def _mode_sums(x, v, m, rho, k):
    """mode_amplitude's sums s, c, d in one pass. The KH runs record M every
    step, and numpy's version (two exps and a dozen temporaries) was 3 % of
    an MPM step at 200^2; this is a third of its time."""
    s = 0.0
    c = 0.0
    d = 0.0
    for i in range(x.shape[0]):
        y = x[i, 1] % 1.0
        w = m[i] / rho[i] * math.exp(-k * (abs(y - 0.25) if y < 0.5 else abs(0.75 - y)))
        th = k * x[i, 0]
        vw = v[i, 1] * w
        s += vw * math.sin(th)
        c += vw * math.cos(th)
        d += w
    return s, c, d


def fit_growth_rate(t, M, *, t_min: float = 0.2, growth: float = 10.0,
                    t_max: float | None = None) -> dict:
    """Exponential growth rate of an amplitude series over its linear phase.

    The linear phase is the samples with t >= ``t_min`` (past the start-up
    transient, when the seeded field projects onto the eigenmode) from the
    smallest M before M's peak on (where the start-up still lets M fall past
    t_min, as the McNally set-up does at 100^2 until t ~ 0.45, the fall is not
    growth: the window starts where the mode starts growing), up to the
    first sample where M exceeds ``growth`` times M at that start (a decade
    of growth by default: the mode is still small) or ``t_max``. The rate is
    the least-squares slope of ln M against t there.

    Returns
    -------
    dict
        ``rate``, the window ``t_start``, ``t_stop`` and the sample count ``n``
        (rate NaN with fewer than 3 samples).
    """
    t = np.asarray(t, dtype=float)
    M = np.asarray(M, dtype=float)
    sel = (t >= t_min) & np.isfinite(M) & (M > 0.0)
    if t_max is not None:
        sel &= t <= t_max
    idx = np.nonzero(sel)[0]
    if idx.size:
        peak = int(np.argmax(M[idx]))
        idx = idx[int(np.argmin(M[idx[: peak + 1]])):]
        stop = np.nonzero(M[idx] > growth * M[idx[0]])[0]
        if stop.size:
            idx = idx[: stop[0] + 1]
    if idx.size < 3:
        return {"rate": float("nan"), "t_start": float("nan"), "t_stop": float("nan"), "n": int(idx.size)}
    slope = _slope(t[idx], np.log(M[idx]))
    return {"rate": slope, "t_start": float(t[idx[0]]), "t_stop": float(t[idx[-1]]),
            "n": int(idx.size)}


def kelvin_helmholtz_metrics(t, M, growth_rate_linear: float, **fit) -> dict:
    """``growth_rate`` (:func:`fit_growth_rate` of the series M(t); ``fit`` passes
    its window options), ``growth_rate_linear`` and their ratio."""
    f = fit_growth_rate(t, M, **fit)
    return {"growth_rate": f["rate"], "growth_rate_linear": float(growth_rate_linear),
            "growth_rate_ratio": f["rate"] / growth_rate_linear,
            "fit_window": [f["t_start"], f["t_stop"]]}


# ---------------------------------------------------------------------------
# Pressure-equilibrium square
# ---------------------------------------------------------------------------


def square_metrics(x, v, P, dense, *, P0: float = 2.5, side: float = 0.5,
                   centre=(0.5, 0.5), box=(1.0, 1.0), margin: float | None = None) -> dict:
    """Pressure-equilibrium square metrics (the exact state is v = 0, P = P0).

    ``dense`` marks the particles that started inside the square.

    * ``v_rms`` = sqrt(mean_i |v_i|^2) over all particles;
    * ``l1_p`` = mean_i |P_i - P0| (absolute; divide by P0 for relative);
    * ``escaped`` = number of dense particles whose minimum-image position
      lies outside the square grown on every face by ``margin`` (default the
      mean dense spacing, side / sqrt(n_dense)): a particle must move a full
      spacing out of the square to count;
    * ``escaped_strict`` = number of dense particles outside the square
      itself (no margin): how issue #15's quoted PySPH anchors count them
      (its hydrostatic box at t = 3: 48 strictly outside, 8 a spacing out).
    """
    v = np.asarray(v, dtype=float)
    dense = np.asarray(dense, dtype=bool)
    n_dense = int(dense.sum())
    if margin is None:
        margin = side / math.sqrt(n_dense) if n_dense else 0.0
    out = dense & ~_square.inside(x, side, centre, box, margin)
    return {"v_rms": float(np.sqrt(np.mean(np.sum(v * v, axis=1)))),
            "l1_p": float(np.mean(np.abs(np.asarray(P, dtype=float) - P0))),
            "escaped": int(out.sum()), "escape_margin": float(margin),
            "escaped_strict": int((dense & ~_square.inside(x, side, centre, box)).sum())}


# ---------------------------------------------------------------------------
# Taylor--Green
# ---------------------------------------------------------------------------


#: The decay fits stop at the first sample where the amplitude has fallen
#: below this fraction of its first fitted value. Below it the projection
#: measures the particles' velocity noise, not the vortex: P-SPH's vortex at
#: 50^2 fell under 1 % by t = 0.02, and a fit over the noisy rest (its
#: positive samples) gave a "decay rate" of -1.68 that meant nothing. The
#: exact vortex keeps 21 % of its amplitude at t = 2.
AMPLITUDE_FLOOR = 0.01


def _slope(x, y) -> float:
    """Least-squares slope of y against x; NaN where the x do not spread.

    np.polyfit scales its columns by their norms: times that are all equal,
    or so small that their squares underflow (a run whose steps were 1e-304
    long), gave NaN with a RuntimeWarning and LAPACK's "DLASCL parameter
    had an illegal value" on the terminal.
    """
    x = np.asarray(x, dtype=float)
    if not (np.ptp(x) > 0.0 and np.sum(x * x) > 0.0):  # the norm > 0 iff its square is
        return float("nan")
    return float(np.polyfit(x, y, 1)[0])


def _log_slope(t, y, t_min: float, floor: float) -> tuple[float, float]:
    """Least-squares slope of ln y against t over the decay window, and the
    time the window was cut (NaN when it runs to the last sample).

    The window: samples with t >= t_min and a finite y, from the first one
    (y0 > 0) up to, not including, the first with y < floor y0 (or y <= 0).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    sel = (t >= t_min) & np.isfinite(y)
    t, y = t[sel], y[sel]
    if t.size < 2 or not y[0] > 0.0:
        return float("nan"), float("nan")
    low = np.flatnonzero(~(y >= floor * y[0]))
    cut = int(low[0]) if low.size else t.size
    if cut < 2:
        return float("nan"), float(t[cut]) if cut < t.size else float("nan")
    slope = _slope(t[:cut], np.log(y[:cut]))
    return slope, float(t[cut]) if cut < t.size else float("nan")


def fit_amplitude_rate(t, A, *, t_min: float = 0.0, floor: float = AMPLITUDE_FLOOR) -> float:
    """Decay rate of an amplitude, d ln A / dt, least squares over t >= t_min
    until A first falls below ``floor`` times its first value there
    (``AMPLITUDE_FLOOR``; NaN with fewer than 2 samples in that window)."""
    return _log_slope(t, A, t_min, floor)[0]


def fit_decay_rate(t, E_kin, *, t_min: float = 0.0, floor: float = AMPLITUDE_FLOOR) -> float:
    """Velocity decay rate b_fit = (1/2) d ln E_kin / dt: :func:`fit_amplitude_rate`
    of E_kin ~ A^2 (its floor squared), halved."""
    return 0.5 * _log_slope(t, E_kin, t_min, floor * floor)[0]


def taylor_green_amplitude(x, v, m) -> float:
    """The vortex's velocity amplitude A: the mass-weighted projection of v on its mode.

    A = sum_i m_i v_i . phi(x_i) / sum_i m_i |phi(x_i)|^2 with the mode
    phi = (-cos 2 pi x sin 2 pi y, sin 2 pi x cos 2 pi y), so the exact field
    gives A = U e^{bt}; velocity noise in other modes (which E_kin counts)
    does not enter.
    """
    x = np.asarray(x, dtype=float)
    v = np.asarray(v, dtype=float)
    m = np.asarray(m, dtype=float)
    phi = _tg.velocity(x, 0.0, 1.0, 1.0)
    return float(np.sum(m * np.sum(v * phi, axis=1)) / np.sum(m * np.sum(phi * phi, axis=1)))


def taylor_green_metrics(x, v, rho, t: float, history_t, history_E_kin, *, U: float = 1.0,
                         Re: float = 100.0, rho0: float = 1.0, t_min: float = 0.0,
                         history_amplitude=None) -> dict:
    """Taylor--Green vortex metrics at time ``t``; b = -8 pi^2 / Re.

    * ``decay_rate`` = :func:`fit_amplitude_rate` of the amplitude history
      (:func:`taylor_green_amplitude`, A ~ e^{bt}) when it is given, else
      :func:`fit_decay_rate` of the kinetic-energy history (E_kin ~ e^{2bt}),
      each up to where the amplitude fell below ``AMPLITUDE_FLOOR`` of its
      start (``decay_fit_cut_t``, that time, NaN if it never did);
      ``decay_rate_error`` = |b_fit - b| / |b|; ``decay_rate_ke`` and
      ``decay_rate_ke_error`` the kinetic-energy fit always;
    * ``l1_u`` = mean_i |v_i - v_exact(x_i, t)| / (U e^{bt}) (the vector
      error, relative to the exact amplitude at t);
    * ``l1_speed`` = mean_i ||v_i| - |v_exact(x_i, t)|| / (U e^{bt}) (the
      speed-only error some codes, PySPH among them, report);
    * ``max_density_error`` = max_i |rho_i / rho0 - 1|.
    """
    b = _tg.decay_rate(Re)
    b_ke = fit_decay_rate(history_t, history_E_kin, t_min=t_min)
    if history_amplitude is None:
        b_fit = b_ke
        cut = _log_slope(history_t, history_E_kin, t_min, AMPLITUDE_FLOOR**2)[1]
    else:
        b_fit, cut = _log_slope(history_t, history_amplitude, t_min, AMPLITUDE_FLOOR)
    v = np.asarray(v, dtype=float)
    ve = _tg.velocity(x, t, U, Re)
    amp = U * math.exp(b * t)
    speed = np.hypot(v[:, 0], v[:, 1])
    return {"decay_rate": b_fit, "decay_rate_exact": b,
            "decay_rate_error": abs(b_fit - b) / abs(b),
            "decay_rate_ke": b_ke, "decay_rate_ke_error": abs(b_ke - b) / abs(b),
            "decay_fit_cut_t": cut,
            "l1_u": float(np.mean(np.hypot(*(v - ve).T)) / amp),
            "l1_speed": float(np.mean(np.abs(speed - np.hypot(*ve.T))) / amp),
            "max_density_error": float(np.max(np.abs(np.asarray(rho, dtype=float) / rho0 - 1.0)))}


METRIC_NOTES = {
    "gresho": gresho_metrics.__doc__,
    "noh": noh_metrics.__doc__,
    "sedov": sedov_metrics.__doc__,
    "kelvin_helmholtz": mode_amplitude.__doc__ + fit_growth_rate.__doc__,
    "square": square_metrics.__doc__,
    "taylor_green": taylor_green_amplitude.__doc__ + taylor_green_metrics.__doc__,
}
"""Each scene's metric definitions, for ``psph report``'s notes and docs/metrics.md."""
