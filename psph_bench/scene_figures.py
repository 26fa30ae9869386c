"""The 2D scenes' drawings (issue #15), one per case (:data:`SCENE_FIGURES`),
and the Gresho convergence ladder: used by the report's scene studies and
by ``psph plot``. The house style, colours and helpers are
:mod:`psph_bench.figures`'.
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from psph_bench.figures import EXACT_COLOUR, colour, label, no_data, style, wrap

# Each takes panels (one per run, from report.panels.scene_panel: scheme,
# title, subtitle, status, reason, metrics, and where a snapshot was read x,
# v, rho, P, time; series for a recorded one), scene_info(cfg) and a title.


def scene_info(cfg: dict) -> dict:
    """What a scene drawing needs of the configuration (the runs drawn share it)."""
    return {"case": cfg["case"], "cfg": cfg, "t": float(cfg["t_end"]),
            "gamma": float(cfg["gamma"])}


#: The narrowest scene figure, inches: one run's panel alone (psph plot RUN)
#: at 3.6 inches cut off its title and its legend's row.
MIN_WIDTH = 6.4


def _scene_axes(rows: int, n: int, width: float = 3.6, height: float = 2.7, extra: int = 0):
    fig, axes = plt.subplots(rows, n + extra,
                             figsize=(max(width * (n + extra), MIN_WIDTH), height * rows + 0.9),
                             squeeze=False)
    return fig, axes


#: Inches per character of a bold suptitle at the house style's size (an
#: average over the titles' mixed text; measured on the scene titles).
TITLE_CHAR_IN = 0.105


def _suptitle(fig: Figure, text: str) -> None:
    """The figure's title, wrapped to its width: one run drawn alone (``psph
    plot``) is a narrow figure, and a scene's long title ran off both sides."""
    fig.suptitle(wrap(text, max(20, int(fig.get_figwidth() / TITLE_CHAR_IN))))


def _panel_head(p: dict, line: str = "", t_end: float | None = None) -> str:
    parts = [p["title"] + (f", {p['subtitle']}" if p.get("subtitle") else "")]
    st = p.get("status")
    t = p.get("time")
    if t_end is not None and t is not None and abs(t - t_end) > 1e-9 * max(t_end, 1.0):
        st = f"{st}, last snapshot at t = {t:.3g}"  # a run that stopped early
    if st and st != "stable":
        parts.append(st)
    if line:
        parts.append(line)
    return "\n".join(parts)


def _points(ax, r, y, scheme: str, n: int | None) -> None:
    ms = 2.2 if (n or 0) <= 2000 else 1.0
    ax.plot(r, y, ls="none", marker=".", ms=ms, color=colour(scheme), alpha=0.6,
            rasterized=True, zorder=2)


def _missing(ax, p: dict) -> None:
    no_data(ax, wrap(f"{p.get('status') or 'no run'}: {p.get('reason') or 'no snapshot'}", 34))


def _radius(p: dict, centre, box):
    from psph_bench.analysis.scenes import polar  # lazy: figures loads no analysis at import

    d, r = polar(p["x"], centre, box)
    return d, r


def fig_gresho(panels: list[dict], info: dict, title: str,
               fields: tuple[str, ...] = ("vphi", "rho", "P")) -> Figure:
    """Gresho-Chan: v_phi(r) and, per ``fields``, rho(r) and P(r) of every particle
    against the exact (initial) profile, one column per run."""
    from psph_bench.cases import gresho  # lazy: the case modules load the solver (numba)
    from psph_bench.exact import gresho as exact  # lazy: with the case module above

    re = np.linspace(0.0, 0.71, 800)
    ex = {"vphi": exact.v_phi(re), "rho": np.full_like(re, gresho.RHO0),
          "P": exact.pressure(re, gresho.RHO0)}
    names = {"vphi": "v_φ", "rho": "density ρ", "P": "pressure P"}
    with style():
        fig, axes = _scene_axes(len(fields), len(panels))
        for j, p in enumerate(panels):
            m = p.get("metrics") or {}
            l1 = m.get("l1_vphi")
            head = _panel_head(p, f"L1 v_φ = {l1:.4f}" if l1 is not None else "", info["t"])
            for i, f in enumerate(fields):
                ax = axes[i, j]
                if p.get("x") is not None and (f != "P" or p.get("P") is not None):
                    d, r = _radius(p, gresho.CENTRE, (1.0, 1.0))
                    if f == "vphi":
                        safe = np.where(r > 0, r, 1.0)
                        y = (-p["v"][:, 0] * d[:, 1] + p["v"][:, 1] * d[:, 0]) / safe
                    else:
                        y = np.asarray(p[f])
                    _points(ax, r, y, p["scheme"], p.get("n"))
                elif i == 0 or f == "P":
                    _missing(ax, p)
                ax.plot(re, ex[f], color=EXACT_COLOUR, lw=1.1, zorder=3)
                ax.set_xlim(0.0, 0.71)
                if f == "vphi":
                    ax.set_ylim(-0.1, 1.15)
                if i == 0:
                    ax.set_title(head, fontsize=9)
                if j == 0:
                    ax.set_ylabel(names[f])
                if i == len(fields) - 1:
                    ax.set_xlabel("r (distance to the vortex centre)")
        handles = [Line2D([], [], color=EXACT_COLOUR, lw=1.2, label="exact (steady) profile")]
        handles += [Line2D([], [], ls="none", marker=".", ms=8, color=colour(s),
                           label=f"{label(s)} particles")
                    for s in dict.fromkeys(p["scheme"] for p in panels if p.get("x") is not None)]
        fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8.5)
        fig.get_layout_engine().set(rect=(0, 0.05, 1, 0.95))
        _suptitle(fig, f"{title} at t = {info['t']:g}")
    return fig


def _radial_density(panels: list[dict], info: dict, title: str, exact,
                    shock_radius, r_max: float, y_max: float, exact_label: str,
                    line) -> Figure:
    """rho(r) about the origin of every run's particles against an exact profile
    ``exact(t)`` = (r, rho), the exact shock radius ``shock_radius(t)`` dashed;
    ``line(metrics)`` is the panel's one-line summary (Sedov's and Noh's
    drawings). A run that stopped early is drawn against the answer at its
    last snapshot's time, not at t_end."""
    t = info["t"]
    early = False  # a panel drawn at its last snapshot's time, before t
    with style():
        fig, axes = _scene_axes(1, len(panels), height=3.2)
        for j, p in enumerate(panels):
            ax = axes[0, j]
            if p.get("x") is not None:
                _, r = _radius(p, (0.0, 0.0), None)
                _points(ax, r, p["rho"], p["scheme"], p.get("n"))
            else:
                _missing(ax, p)
            tp = p.get("time")
            tp = tp if tp is not None and 0.0 < tp < t else t
            early = early or tp < t
            ax.plot(*exact(tp), color=EXACT_COLOUR, lw=1.1, zorder=3)
            ax.axvline(shock_radius(tp), color="#555555", lw=0.8, ls=(0, (2, 2)), zorder=1)
            ax.set_xlim(0.0, r_max)
            ax.set_ylim(0.0, y_max)
            ax.set_title(_panel_head(p, line(p.get("metrics") or {}), t), fontsize=9)
            ax.set_xlabel("r")
            if j == 0:
                ax.set_ylabel("density ρ")
        handles = [Line2D([], [], color=EXACT_COLOUR, lw=1.2, label=exact_label),
                   Line2D([], [], color="#555555", lw=0.8, ls=(0, (2, 2)),
                          label=("exact shock radius at each panel's time" if early else
                                 f"exact shock radius ({shock_radius(t):.3f} at t = {t:g})"))]
        handles += [Line2D([], [], ls="none", marker=".", ms=8, color=colour(s),
                           label=f"{label(s)} particles")
                    for s in dict.fromkeys(p["scheme"] for p in panels if p.get("x") is not None)]
        fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8.5)
        fig.get_layout_engine().set(rect=(0, 0.08, 1, 0.9))
        _suptitle(fig, f"{title} at t = {t:g} (γ = {info['gamma']:.4g})")
    return fig


def fig_sedov(panels: list[dict], info: dict, title: str) -> Figure:
    """Sedov-Taylor: rho(r) of every particle against the self-similar solution."""
    from psph_bench.cases import CASES  # lazy: the case modules load the solver (numba)

    sol = CASES["sedov"].exact(info["cfg"])
    t = info["t"]
    re = np.linspace(0.0, 0.5, 1500)
    post = sol.post_shock(t)["rho"]

    def line(m: dict) -> str:
        r_pk, ratio = m.get("shock_radius"), m.get("peak_rho_ratio")
        return (f"peak at r = {r_pk:.3f}, peak/{post:g} = {ratio:.3f}"
                if r_pk is not None and ratio is not None else "")

    return _radial_density(panels, info, title, lambda tp: (re, sol.profile(re, tp)[0]),
                           sol.shock_radius, 0.5, 1.12 * post, "self-similar solution", line)


def _density_maps(fig, axes, panels: list[dict], t_end: float, box=(1.0, 1.0),
                  lines=None) -> None:
    have = [p["rho"] for p in panels if p.get("x") is not None]
    lo, hi = ((float(np.percentile(np.concatenate(have), 0.5)),
               float(np.percentile(np.concatenate(have), 99.5))) if have else (0.0, 1.0))
    if hi <= lo:
        lo, hi = lo - 0.5, hi + 0.5
    sc = None
    for j, p in enumerate(panels):
        ax = axes[j]
        if p.get("x") is not None:
            x = np.mod(p["x"], np.asarray(box))
            size = min(30.0, 3.6e4 / max(p.get("n") or len(x), 1))
            sc = ax.scatter(x[:, 0], x[:, 1], c=p["rho"], s=size, lw=0, cmap="viridis",
                            vmin=lo, vmax=hi, rasterized=True)
        else:
            _missing(ax, p)
        ax.set_xlim(0, box[0])
        ax.set_ylim(0, box[1])
        ax.set_aspect("equal")
        ax.grid(False)
        ax.set_xlabel("x")
        if j == 0:
            ax.set_ylabel("y")
        ax.set_title(_panel_head(p, lines[j] if lines else "", t_end), fontsize=9)
    if sc is not None:
        fig.colorbar(sc, ax=list(axes), shrink=0.85, label="density ρ")


def fig_square(panels: list[dict], info: dict, title: str) -> Figure:
    """Pressure-equilibrium square: the particles coloured by density (the exact
    state is the starting square, at rest)."""
    with style():
        fig, axes = _scene_axes(1, len(panels), width=3.4, height=3.3)
        lines = []
        for p in panels:
            m = p.get("metrics") or {}
            v, esc = m.get("v_rms"), m.get("escaped")
            lines.append(f"v_rms = {v:.3g}, {esc} escaped" if v is not None else "")
        _density_maps(fig, axes[0], panels, info["t"], lines=lines)
        _suptitle(fig, f"{title} at t = {info['t']:g}: density")
    return fig


def fig_kelvin_helmholtz(panels: list[dict], info: dict, title: str) -> Figure:
    """Kelvin-Helmholtz: each run's density map at the end, and the mode
    amplitude M(t) of every run against the linear theory's growth rate."""
    with style():
        fig, axes = _scene_axes(1, len(panels), width=3.4, height=3.9, extra=1)
        lines = []
        for p in panels:
            rate = (p.get("metrics") or {}).get("growth_rate")
            lines.append(f"growth rate {rate:.3g}" if rate is not None else "")
        _density_maps(fig, axes[0, :len(panels)], panels, info["t"], lines=lines)
        ax = axes[0, -1]
        lin = None
        anchor = None
        for p in panels:
            m = p.get("metrics") or {}
            lin = m.get("growth_rate_linear", lin)
            got = _log_series(ax, p, "mode_amplitude", f"{p['title']}" + (
                f" ({m['growth_rate']:.3g})" if m.get("growth_rate") is not None else ""))
            if got is None:
                continue
            t, M = got
            win = m.get("fit_window") or []
            if anchor is None and len(win) == 2 and win[0] is not None and np.isfinite(win[0]):
                k = int(np.argmin(np.abs(t - win[0])))
                anchor = (t[k], M[k])
        if lin is not None and anchor is not None:
            tt = np.linspace(anchor[0], info["t"], 50)
            ax.semilogy(tt, anchor[1] * np.exp(lin * (tt - anchor[0])), color=EXACT_COLOUR,
                        ls="--", lw=1.1, label=f"linear theory, rate {lin:.3g}")
        if not ax.lines:
            no_data(ax, "no mode-amplitude series")
        ax.set_xlabel("t")
        ax.set_ylabel("mode amplitude M")
        ax.set_title("McNally et al.'s mode amplitude\n(fitted rate in the legend)", fontsize=9)
        if ax.lines:  # below the axes: inside, it hid the curves and the axis label
            ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.16),
                      frameon=False)
        _suptitle(fig, f"{title}: density at t = {info['t']:g} and mode growth")
    return fig


def fig_ladder(points: dict, ladder, title: str, ylabel: str,
               slopes: dict | None = None) -> Figure:
    """A convergence ladder: ``points`` label -> (scheme or "pysph", {N: value}),
    the value against sqrt(N), log-log; PySPH's quoted values open and dashed,
    its values measured here ("pysph_run") filled black and dotted. ``slopes``
    (label -> the fitted d ln value / d ln sqrt(N)) go into the legend."""
    from matplotlib.ticker import LogLocator, NullFormatter, StrMethodFormatter

    slopes = slopes or {}
    suffix = {"pysph": " (quoted)", "pysph_run": " (measured)"}

    def legend(lab: str, kind: str) -> str:
        """The line's legend entry: PySPH's kind, then the fitted slope."""
        v = slopes.get(lab)
        sl = f", slope {v:.2f}".replace("-", "−") if v is not None and np.isfinite(v) else ""
        return lab + suffix.get(kind, "") + sl

    # The legend goes below the axes, in two columns while every label fits
    # half the width, else one (a long variant label in two columns ran off
    # both edges); the figure grows by its rows, so the axes keep their size.
    labels = [legend(lab, kind) for lab, (kind, pts) in points.items() if pts]
    ncol = 2 if max(map(len, labels), default=0) <= 48 else 1
    rows = -(-len(labels) // ncol)
    with style():
        fig, ax = plt.subplots(figsize=(6.8, 4.0 + 0.19 * rows))
        # The suite's series and PySPH's each take the next marker of their
        # own cycle, so no two series of a figure share one.
        markers = {"suite": ("o", "s", "D", "^", "v", "P", "X", "*", "h", "d"),
                   "pysph": ("s", "D", "^", "v", "P", "X", "o", "*")}
        taken = {"suite": 0, "pysph": 0}
        seen: dict[str, int] = {}

        def marker(kind: str) -> str:
            k = taken[kind]
            taken[kind] += 1
            return markers[kind][k % len(markers[kind])]

        for lab, (scheme, pts) in points.items():
            ns = sorted(pts)
            if not ns:
                continue
            x = np.sqrt(np.asarray(ns, float))
            y = np.asarray([pts[n] for n in ns], float)
            if scheme == "pysph":
                ax.loglog(x, y, ls="--", marker=marker("pysph"), mfc="white", ms=7,
                          mew=1.2, color=EXACT_COLOUR, lw=0.9, label=legend(lab, scheme))
            elif scheme == "pysph_run":  # PySPH run by make peers: measured
                ax.loglog(x, y, ls=":", marker=marker("pysph"), ms=8,
                          color=EXACT_COLOUR, lw=0.9, label=legend(lab, scheme))
            else:
                nth = seen[scheme] = seen.get(scheme, -1) + 1  # a scheme's variants: own dashes
                ax.loglog(x, y, ls=("-", ":", "-.")[nth % 3], marker=marker("suite"),
                          ms=6, color=colour(scheme), lw=1.2, label=legend(lab, scheme))
        if not ax.lines:
            # Linear axes then: a log locator on an empty axis has no positive
            # value to place ticks at.
            no_data(ax, "no ladder runs in this build")
        else:
            ax.set_xticks([math.sqrt(n) for n in ladder])
            ax.set_xticklabels([f"{round(math.sqrt(n))}²" for n in ladder])
            ax.xaxis.set_minor_formatter(NullFormatter())
            # 1, 2, 3 and 5 per decade: a ladder spans about one decade, and
            # with 1, 2, 5 alone its lower half could hold no label at all.
            ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 3.0, 5.0)))
            ax.yaxis.set_major_formatter(StrMethodFormatter("{x:g}"))
            ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("particles (square lattice)")
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize=10)
        if ax.lines:
            # Below the axes: inside, it hid the top curve's finest point, and
            # beside them it left the axes a third of the figure's width.
            ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=ncol,
                      frameon=False)
    return fig


def fig_noh(panels: list[dict], info: dict, title: str) -> Figure:
    """Noh: rho(r) of every particle against the closed form at t."""
    from psph_bench.exact import noh as exact_noh  # lazy: as the other scene drawings

    gamma = info["gamma"]
    re = np.linspace(1e-3, 0.8, 1600)
    post = exact_noh.post_shock(gamma)["rho"]

    def line(m: dict) -> str:
        pl, r_s = m.get("plateau_rho"), m.get("shock_radius")
        return (f"plateau {pl:.3g}, shock at r = {r_s:.3f}"
                if pl is not None and r_s is not None else "")

    return _radial_density(panels, info, title,
                           lambda tp: (re, exact_noh.profile(re, tp, gamma)[0]),
                           lambda tp: exact_noh.shock_radius(tp, gamma), 0.8, 1.15 * post,
                           "exact (closed form)", line)


def _log_series(ax, p: dict, key: str, label: str):
    """Draw a panel's positive ``series[key]`` against t on a log axis (the
    scheme's colour, the panel's ``linestyle``); (t, y) drawn from, or None."""
    s = p.get("series")
    if not s or key not in s:
        return None
    t, y = np.asarray(s["t"], float), np.asarray(s[key], float)
    ok = np.isfinite(y) & (y > 0)
    ax.semilogy(t[ok], y[ok], color=colour(p["scheme"]), lw=1.3, ls=p.get("linestyle", "-"),
                label=label)
    return t, y


def fig_taylor_green(panels: list[dict], info: dict, title: str) -> Figure:
    """Taylor-Green: every run's vortex amplitude A(t) against the exact e^{bt}."""
    with style():
        fig, ax = plt.subplots(figsize=(6.6, 4.4))
        b = None
        for p in panels:
            m = p.get("metrics") or {}
            b = m.get("decay_rate_exact", b)
            rate = m.get("decay_rate")
            _log_series(ax, p, "amplitude",
                        p["title"] + (f" (rate {rate:.3g})" if rate is not None else "")
                        + ("" if p.get("status") == "stable" else f", {p.get('status')}"))
        if b is not None:
            tt = np.linspace(0.0, info["t"], 100)
            ax.semilogy(tt, np.exp(b * tt), color=EXACT_COLOUR, ls="--", lw=1.1,
                        label=f"exact e^(bt), b = {b:.3g}")
        if not ax.lines:
            no_data(ax, "no amplitude series")
        ax.set_xlabel("t")
        ax.set_ylabel("vortex amplitude A (U = 1)")
        ax.set_ylim(1e-2, 1.5)
        if ax.lines:
            ax.legend(fontsize=7.5, loc="lower left")
        ax.set_title(f"{title}\nthe vortex's amplitude, projected on its mode", fontsize=10)
    return fig


#: The drawing of each scene case (``psph plot`` and the report's scene studies).
SCENE_FIGURES = {"gresho": fig_gresho, "sedov": fig_sedov, "square": fig_square,
                 "kelvin_helmholtz": fig_kelvin_helmholtz, "noh": fig_noh,
                 "taylor_green": fig_taylor_green}
