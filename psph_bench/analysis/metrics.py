"""Shock-tube metrics of docs/metrics.md: pure functions of particle arrays and an exact solution.

Every function takes plain arrays (positions and fields of the particles of
one snapshot, shape (n,), any order) and, where needed, the
:class:`~psph_bench.exact.riemann.RiemannSolution` of the case; none touches a
file, a scheme or a configuration.

* :func:`r2`, :func:`l1` -- the r^2 of Tables 3-6 and the L1 errors;
* :func:`feature_widths` -- W_rt, W_cd, W_sw by fitting the exact profile
  convolved with a Gaussian and shifted, (G_sigma * f_exact)(x - delta),
  W = 2.563 sigma; the blip amplitude and FWHM where the exact field is flat;
* :func:`precursor` -- distance of the farthest spurious signal ahead of a shock;
* :func:`entropy_error` -- L1 of P/rho^gamma over the plateaus and the fan;
* :func:`shock_tube_metrics` -- all of the above in one JSON-ready dict.

Readings of docs/metrics.md where it leaves a choice (also in ``METRIC_NOTES``):

* feature intervals are delimited by every wave point inside the window:
  a rarefaction's head and tail are both delimiters, so the tail's interval
  runs from the head-tail midpoint to the tail-contact midpoint (the head kink
  never enters the tail's fit); only the tail is reported;
* the fit bounds are 0 <= sigma <= L/4 and |delta| <= L/4 for an interval of
  length L; the exact profile is sampled on ``grid_points`` points over the
  interval padded by L/4 + 5 sigma_max each side, and convolved with the
  cell-integrated Gaussian (exact for sigma -> 0);
* "flat" means the exact field varies by less than 1e-9 of its window scale
  across the interval; the blip is the particle deviation f - f_exact, its
  FWHM found by walking out from the largest |deviation| to half of it;
* the precursor threshold is 1 % of the velocity jump across the shock,
  |u* - u_K| with u_K the undisturbed velocity ahead of it (= |u*| for Sod and
  the blast wave, and still meaningful for colliding flows where u* = 0); with
  two shocks the larger of the two distances is returned;
* entropy error: the plateaus and the fan are the window minus a band of
  half-width ``band`` around each contact and shock (P/rho^gamma is continuous
  across the rarefaction's head and tail); ``shock_tube_metrics`` uses
  band = 2 H_max.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import fftconvolve
from scipy.special import ndtr

from psph_bench.exact.riemann import RiemannSolution

__all__ = [
    "WIDTH_FACTOR",
    "METRIC_NOTES",
    "r2",
    "l1",
    "in_window",
    "feature_widths",
    "precursor",
    "entropy_error",
    "shock_tube_metrics",
]

#: 10-90 % width of a Gaussian-smoothed step in units of sigma (2 * 1.2816).
WIDTH_FACTOR = 2.563

#: One line per metric, for ``psph report``'s notes.
METRIC_NOTES = {
    "r2": "r2 = 1 - sum (f - f_exact)^2 / sum (f_exact - mean f_exact)^2 over window particles",
    "l1": "L1(f) = mean |f - f_exact| over window particles (rho, u, p, e)",
    "widths": (
        "W = 2.563 sigma from a least-squares fit of (G_sigma * f_exact)(x - delta) on each "
        "wave's interval (midpoints to neighbouring wave points, window edges); rarefactions "
        "report their tail; where f_exact is flat (u at the contact) W is the FWHM of the blip"
    ),
    "precursor": (
        "distance from the exact shock to the farthest unshocked particle with "
        "|u - u_exact| > 1 % of the velocity jump across the shock, walls minus H_max excluded"
    ),
    "entropy_error": (
        "L1 of P/rho^gamma over the window minus bands of 2 H_max around the contact and shocks"
    ),
}

_FIELDS = {"rho": 0, "u": 1, "p": 2, "e": 3}
_FLAT_RTOL = 1e-9


def _as1d(a) -> np.ndarray:
    return np.asarray(a, dtype=float).reshape(-1)


def r2(f, f_exact) -> float:
    """Coefficient of determination of f against f_exact.

    Parameters
    ----------
    f, f_exact : array_like, shape (n,)

    Returns
    -------
    float
        1 - SS_res / SS_tot; 1.0 when both vanish, NaN when only SS_tot does
        (or n = 0).
    """
    f = _as1d(f)
    g = _as1d(f_exact)
    if f.size == 0:
        return float("nan")
    # A blown-up run's f (rho ~ 1e300) overflows its squares: SS_res is then
    # inf and r2 -inf, which is the answer; numpy's warning is only noise.
    with np.errstate(over="ignore", invalid="ignore"):
        ss_res = float(np.sum((f - g) ** 2))
        ss_tot = float(np.sum((g - g.mean()) ** 2))
    if ss_tot == 0.0:
        return 1.0 if ss_res == 0.0 else float("nan")
    return 1.0 - ss_res / ss_tot


def l1(f, f_exact) -> float:
    """Mean absolute error, mean_i |f_i - f_exact,i| (NaN for n = 0)."""
    f = _as1d(f)
    g = _as1d(f_exact)
    if f.size == 0:
        return float("nan")
    return float(np.mean(np.abs(f - g)))


def in_window(x, window) -> np.ndarray:
    """Boolean mask of positions inside the closed evaluation window [lo, hi]."""
    x = _as1d(x)
    lo, hi = float(window[0]), float(window[1])
    return (x >= lo) & (x <= hi)


# --------------------------------------------------------------------------------------
# Feature widths
# --------------------------------------------------------------------------------------


def _features(sol: RiemannSolution, t: float, x0: float) -> tuple[list[dict], list[float]]:
    """Reported features (rarefaction tail, contact, shock) and all delimiting wave points."""
    feats = []
    points = []
    for w in sol.wave_positions(t, x0):
        if w["kind"] == "rarefaction":
            feats.append({"wave": "rarefaction_tail", "side": w["side"], "x": w["x_tail"]})
            points.append(w["x_head"])
            points.append(w["x_tail"])
        else:
            feats.append({"wave": w["kind"], "side": w["side"], "x": w["x_head"]})
            points.append(w["x_head"])
    return feats, points


def _interval(xf: float, points: list[float], window) -> tuple[float, float]:
    lo, hi = float(window[0]), float(window[1])
    scale = max(hi - lo, 1e-300)
    a, b = lo, hi
    for q in points:
        if not (lo < q < hi) or abs(q - xf) <= 1e-12 * scale:
            continue
        if q < xf:
            a = max(a, 0.5 * (q + xf))
        else:
            b = min(b, 0.5 * (q + xf))
    return a, b


class _ConvolvedExact:
    """(G_sigma * f_exact)(x - delta) on a fixed grid over a padded interval."""

    def __init__(self, sol, t, x0, k, a, b, grid_points):
        L = b - a
        self.sigma_max = 0.25 * L
        self.delta_max = 0.25 * L
        pad = self.delta_max + 5.0 * self.sigma_max
        self.y = np.linspace(a - pad, b + pad, int(grid_points))
        self.dy = self.y[1] - self.y[0]
        # cell averages (16 sub-samples), so a jump inside a cell sits at its true position
        sub = (np.arange(16) + 0.5) / 16.0 - 0.5
        ys = (self.y[:, None] + sub[None, :] * self.dy).ravel()
        self.F = sol.sample(ys, t, x0)[k].reshape(self.y.size, sub.size).mean(axis=1)

    def profile(self, sigma: float) -> np.ndarray:
        if sigma <= 1e-3 * self.dy:
            return self.F
        K = min(int(math.ceil(5.0 * sigma / self.dy)) + 1, self.F.size - 1)
        j = np.arange(-K, K + 1, dtype=float)
        w = ndtr((j + 0.5) * self.dy / sigma) - ndtr((j - 0.5) * self.dy / sigma)
        w /= w.sum()
        Fp = np.concatenate((np.full(K, self.F[0]), self.F, np.full(K, self.F[-1])))
        return fftconvolve(Fp, w, mode="valid")

    def __call__(self, xs: np.ndarray, sigma: float, delta: float) -> np.ndarray:
        return np.interp(xs - delta, self.y, self.profile(sigma))


def _fit(model: _ConvolvedExact, xs, fs, L, spacing):
    def resid(theta):
        return model(xs, theta[0], theta[1]) - fs

    lb = [0.0, -model.delta_max]
    ub = [model.sigma_max, model.delta_max]
    starts = [L / 200.0, L / 40.0, L / 8.0]
    if spacing:
        starts.append(min(2.0 * spacing, 0.5 * model.sigma_max))
    best = None
    for s0 in starts:
        # errstate: an overflowing fit is told apart below, without numpy's
        # warnings from inside scipy on the terminal (the values are unchanged).
        try:
            with np.errstate(over="ignore", invalid="ignore"):
                res = least_squares(resid, x0=[min(s0, 0.99 * model.sigma_max), 0.0],
                                    bounds=(lb, ub), x_scale=[L / 100.0, L / 100.0],
                                    xtol=1e-10, ftol=1e-12, gtol=1e-12, max_nfev=400)
        except ValueError:
            # The fit's squares overflow (a field of ~1e200: its Jacobian
            # products are inf and scipy refuses them, a traceback after the
            # run). No width is measurable from this start.
            continue
        if best is None or res.cost < best.cost:
            best = res
    if best is None:
        return math.nan, math.nan
    return float(best.x[0]), float(best.x[1])


def _blip(xs, fs, fex, x_feature, ref):
    d = fs - fex
    j = int(np.argmax(np.abs(d)))
    peak = abs(float(d[j]))
    # A deviation at round-off level is no blip (its half-maximum "width"
    # would be that of the rounding noise).
    if ref == 0.0 or peak <= 1e-9 * abs(ref):
        return 0.0, 0.0, 0.0
    sgn = 1.0 if d[j] > 0 else -1.0
    s = sgn * d
    half = 0.5 * peak
    k = j
    while k > 0 and s[k - 1] > half:
        k -= 1
    if k > 0:
        xl = xs[k - 1] + (half - s[k - 1]) / (s[k] - s[k - 1]) * (xs[k] - xs[k - 1])
    else:
        xl = xs[0]
    k = j
    n = xs.size
    while k < n - 1 and s[k + 1] > half:
        k += 1
    if k < n - 1:
        xr = xs[k] + (s[k] - half) / (s[k] - s[k + 1]) * (xs[k + 1] - xs[k])
    else:
        xr = xs[-1]
    return peak / ref, float(xr - xl), float(0.5 * (xl + xr) - x_feature)


def feature_widths(
    x,
    f,
    sol: RiemannSolution,
    t: float,
    x0: float,
    field: str,
    window,
    grid_points: int = 4000,
    spacing: float | None = None,
) -> list[dict]:
    """Fitted widths of the waves of the exact solution in one field.

    Parameters
    ----------
    x, f : array_like, shape (n,)
        Particle positions and values of ``field`` (any order).
    sol : RiemannSolution
        Exact solution; ``t`` and ``x0`` place it.
    field : {"rho", "u", "p", "e"}
    window : (float, float)
        Evaluation window; only particles inside it are used.
    grid_points : int
        Points of the convolution grid per interval (``analysis.grid_points``).
    spacing : float, optional
        Dense-side particle spacing; adds ``delta_spacings`` = delta / spacing.

    Returns
    -------
    list of dict
        One per wave, ordered by x (rarefactions give their tail), with keys
        ``wave`` ("rarefaction_tail" | "contact" | "shock"), ``side``, ``x``
        (exact position), ``interval`` ([a, b]), ``width`` (W = 2.563 sigma, or
        the blip FWHM), ``sigma`` (None for a blip), ``delta`` (fitted shift;
        for a blip the offset of the half-maximum centre), ``delta_spacings``
        (None without ``spacing``), ``method`` ("fit" | "blip" | "none": the
        feature lies outside the window or its interval holds < 3 particles |
        "overflow": the fit's squares overflow float64, so no width),
        ``blip_amplitude`` (max |f - f_exact| / |f_exact|, None for a fit),
        ``n_points``. Values are Python floats or None.
    """
    if field not in _FIELDS:
        raise ValueError(f"field must be one of {sorted(_FIELDS)}, got {field!r}")
    k = _FIELDS[field]
    x = _as1d(x)
    f = _as1d(f)
    if x.shape != f.shape:
        raise ValueError(f"x and f differ in shape: {x.shape} vs {f.shape}")
    m = in_window(x, window) & np.isfinite(f)  # a broken run's NaNs must not stop the fit
    order = np.argsort(x[m], kind="stable")
    xw, fw = x[m][order], f[m][order]
    fex_w = sol.sample(xw, t, x0)[k]
    lo, hi = float(window[0]), float(window[1])
    probe = np.linspace(lo, hi, 2001)
    window_scale = float(np.max(np.abs(sol.sample(probe, t, x0)[k]))) if xw.size else 0.0
    if xw.size:
        window_scale = max(window_scale, float(np.max(np.abs(fex_w))))

    feats, points = _features(sol, t, x0)
    out = []
    for feat in feats:
        xf = feat["x"]
        rec = {
            "wave": feat["wave"],
            "side": feat["side"],
            "x": float(xf),
            "interval": None,
            "width": None,
            "sigma": None,
            "delta": None,
            "delta_spacings": None,
            "method": "none",
            "blip_amplitude": None,
            "n_points": 0,
        }
        out.append(rec)
        if not (lo <= xf <= hi):
            continue
        a, b = _interval(xf, points, window)
        rec["interval"] = [float(a), float(b)]
        sel = (xw >= a) & (xw <= b)
        n = int(sel.sum())
        rec["n_points"] = n
        if n < 3 or b <= a:
            continue
        xs, fs, fex = xw[sel], fw[sel], fex_w[sel]
        model = _ConvolvedExact(sol, t, x0, k, a, b, grid_points)
        inside = (model.y >= a) & (model.y <= b)
        span = float(np.ptp(model.F[inside])) if inside.any() else 0.0
        if span <= _FLAT_RTOL * max(window_scale, 1e-300):
            # sigma is not identifiable: report the blip
            c = float(sol.sample(np.array([xf]), t, x0)[k][0])
            ref = abs(c) if abs(c) > 1e-12 * window_scale else window_scale
            amp, fwhm, delta = _blip(xs, fs, fex, xf, ref)
            rec.update(method="blip", width=fwhm, delta=delta, blip_amplitude=float(amp))
        else:
            sigma, delta = _fit(model, xs, fs, b - a, spacing)
            if math.isnan(sigma):  # every start overflowed: no width, and it says so
                rec.update(method="overflow")
                continue
            rec.update(method="fit", sigma=sigma, width=WIDTH_FACTOR * sigma, delta=delta)
        if spacing:
            rec["delta_spacings"] = float(rec["delta"] / spacing)
    return out


# --------------------------------------------------------------------------------------
# Precursor and entropy
# --------------------------------------------------------------------------------------


def precursor(
    x, u, sol: RiemannSolution, t: float, x0: float, lo: float, hi: float, h_max: float
) -> float:
    """Distance from the exact shock to the farthest spurious signal ahead of it.

    Parameters
    ----------
    x, u : array_like, shape (n,)
        Particle positions and velocities (whole domain, any order).
    sol, t, x0
        Exact solution and where/when it is placed.
    lo, hi : float
        Domain walls; particles within ``h_max`` of a wall are ignored.
    h_max : float
        Largest kernel support H of the snapshot.

    Returns
    -------
    float
        max |x_i - x_shock| over particles on the unshocked side with
        |u_i - u_exact(x_i)| > 0.01 |u* - u_K| (u_K: the undisturbed velocity
        the shock runs into); 0.0 if none; the larger value when there are two
        shocks; NaN if the solution has no shock.
    """
    x = _as1d(x)
    u = _as1d(u)
    shocks = [w for w in sol.wave_positions(t, x0) if w["kind"] == "shock"]
    if not shocks:
        return float("nan")
    u_ex = sol.sample(x, t, x0)[1]
    search = (x >= lo + h_max) & (x <= hi - h_max)
    dev = np.abs(u - u_ex)
    best = 0.0
    for w in shocks:
        xs = w["x_head"]
        if w["side"] == "right":
            ahead = x > xs
            u_k = sol.right[1]
        else:
            ahead = x < xs
            u_k = sol.left[1]
        jump = abs(sol.u_star - u_k)
        if jump == 0.0:
            jump = abs(sol.u_star)
        flagged = search & ahead & (dev > 0.01 * jump)
        if flagged.any():
            best = max(best, float(np.max(np.abs(x[flagged] - xs))))
    return best


def entropy_error(
    x, rho, p, sol: RiemannSolution, t: float, x0: float, window, gamma: float, band: float = 0.0
) -> float:
    """L1 error of the entropy function P/rho^gamma over the plateaus and the fan.

    Parameters
    ----------
    x, rho, p : array_like, shape (n,)
    sol, t, x0
        Exact solution and where/when it is placed.
    window : (float, float)
        Evaluation window.
    gamma : float
        Ratio of specific heats (that of ``sol``).
    band : float
        Half-width of the band excluded around the contact and each shock
        (the discontinuities of P/rho^gamma); 0 keeps every window particle.

    Returns
    -------
    float
        mean |P_i/rho_i^gamma - P_exact/rho_exact^gamma| (NaN if no particle qualifies).
    """
    x = _as1d(x)
    rho = _as1d(rho)
    p = _as1d(p)
    m = in_window(x, window)
    if band > 0.0:
        for w in sol.wave_positions(t, x0):
            if w["kind"] != "rarefaction":
                m &= np.abs(x - w["x_head"]) > band
    if not m.any():
        return float("nan")
    rho_ex, _, p_ex, _ = sol.sample(x[m], t, x0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # rho ~ 1e300: inf
        a_num = p[m] / rho[m] ** gamma
    a_ex = p_ex / rho_ex**gamma
    return float(np.mean(np.abs(a_num - a_ex)))


# --------------------------------------------------------------------------------------
# All shock-tube metrics
# --------------------------------------------------------------------------------------


def _clean(v):
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def _named_width(feats: list[dict], wave: str):
    hits = [d for d in feats if d["wave"] == wave]
    if len(hits) != 1:
        return None
    return _clean(hits[0]["width"])


def shock_tube_metrics(
    x,
    rho,
    u,
    p,
    e,
    sol: RiemannSolution,
    t: float,
    x0: float,
    window,
    gamma: float,
    h_max: float,
    domain,
    spacing: float | None = None,
    grid_points: int = 4000,
) -> dict:
    """Every shock-tube metric of docs/metrics.md for one snapshot.

    Parameters
    ----------
    x, rho, u, p, e : array_like, shape (n,)
        Particle positions, density, velocity, pressure, specific internal energy.
    sol, t, x0
        Exact solution and where/when it is placed.
    window : (float, float)
        Evaluation window (all metrics but the precursor).
    gamma : float
    h_max : float
        Largest kernel support H (precursor wall strips; entropy bands 2 H_max).
    domain : (float, float)
        Tube walls.
    spacing : float, optional
        Dense-side particle spacing (delta in spacings).
    grid_points : int
        Convolution grid of the width fits.

    Returns
    -------
    dict
        ``l1_rho, l1_u, l1_p, l1_e, r2_rho, r2_u, w_rt_rho, w_cd_rho,
        w_sw_rho, w_rt_u, w_cd_u, w_sw_u, precursor, entropy_error`` (Python
        floats, None where undefined) and ``widths`` = {"rho": [...], "u":
        [...]} (see :func:`feature_widths`). ``w_rt_*`` / ``w_sw_*`` are None
        unless the solution has exactly one rarefaction / one shock (Sod-like,
        either orientation); the per-wave lists are then the full answer.
    """
    x = _as1d(x)
    fields = {"rho": _as1d(rho), "u": _as1d(u), "p": _as1d(p), "e": _as1d(e)}
    m = in_window(x, window)
    exact = dict(zip(("rho", "u", "p", "e"), sol.sample(x[m], t, x0), strict=True))
    out: dict = {}
    for name in ("rho", "u", "p", "e"):
        out[f"l1_{name}"] = _clean(l1(fields[name][m], exact[name]))
    for name in ("rho", "u"):
        out[f"r2_{name}"] = _clean(r2(fields[name][m], exact[name]))
    widths = {}
    for name in ("rho", "u"):
        feats = feature_widths(x, fields[name], sol, t, x0, name, window, grid_points, spacing)
        widths[name] = feats
        out[f"w_rt_{name}"] = _named_width(feats, "rarefaction_tail")
        out[f"w_cd_{name}"] = _named_width(feats, "contact")
        out[f"w_sw_{name}"] = _named_width(feats, "shock")
    out["precursor"] = _clean(
        precursor(x, fields["u"], sol, t, x0, float(domain[0]), float(domain[1]), h_max)
    )
    out["entropy_error"] = _clean(
        entropy_error(x, fields["rho"], fields["p"], sol, t, x0, window, gamma, band=2.0 * h_max)
    )
    out["widths"] = widths
    return out
