"""The figures shared by the report, ``psph plot`` and ``psph exact``
(matplotlib, Agg, the house style ``psph.mplstyle``): settling and shock-tube
panels, the exact solution, and the house style, colours and helpers that the
report's study modules (``psph_bench.report.studies``) draw their own figures with.

Every function takes plain numbers and arrays (gathered by
:mod:`psph_bench.report`) and returns a :class:`matplotlib.figure.Figure`;
:func:`png_bytes` renders one to PNG in memory so the report can write all
its outputs only after every figure has been drawn. Scheme colours are the
same in every figure (:data:`SCHEME_COLOURS`), as are status colours.
"""

from __future__ import annotations

import io as _stdio
import math
import textwrap
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch, Rectangle  # noqa: E402

STYLE = Path(__file__).with_name("psph.mplstyle")
#: Okabe-Ito colours, one per scheme, in every figure.
SCHEME_COLOURS = {"mpm": "#0072B2", "gsph": "#E69F00", "psph": "#CC79A7"}
SCHEME_MARKERS = {"mpm": "o", "gsph": "s", "psph": "D"}
EXACT_COLOUR = "#222222"
STATUS_ORDER = ("stable", "inaccurate", "unstable", "infeasible", "timeout", "missing")
STATUS_COLOURS = {
    "stable": "#009E73",
    "inaccurate": "#F0C400",
    "unstable": "#D55E00",
    "infeasible": "#8C8C8C",
    "timeout": "#6A3D9A",
    "missing": "#FFFFFF",
}


class FigureUnavailable(RuntimeError):
    """A figure whose inputs the code base does not provide (yet)."""


@contextmanager
def style() -> Iterator[None]:
    """The house style (``psph.mplstyle``) for the figures drawn inside."""
    with plt.style.context(str(STYLE)):
        yield


def colour(scheme: str) -> str:
    return SCHEME_COLOURS.get(scheme, "#555555")


def label(scheme: str) -> str:
    """The scheme's display name: its module's ``LABEL`` (the one home of the names)."""
    from psph_bench.schemes import SCHEMES  # lazy: the scheme registry imports numba

    mod = SCHEMES.get(scheme)
    return getattr(mod, "LABEL", scheme.upper()) if mod is not None else scheme.upper()


def png_bytes(fig: Figure, fmt: str = "png") -> bytes:
    """Render a figure to PNG (or ``fmt``: pdf, svg) bytes, and close it."""
    buf = _stdio.BytesIO()
    try:
        fig.savefig(buf, format=fmt)
    finally:
        plt.close(fig)
    return buf.getvalue()


def no_data(ax, text: str) -> None:
    ax.text(
        0.5,
        0.5,
        text,
        transform=ax.transAxes,
        ha="center",
        va="center",
        fontsize=10,
        color="#444444",
        wrap=True,
        bbox={"boxstyle": "round,pad=0.5", "fc": "white", "ec": "#bbbbbb"},
    )


def wrap(text: str, width: int = 38) -> str:
    return "\n".join(textwrap.wrap(str(text), width)) if text else ""


# ---------------------------------------------------------------------------
# Figure 1: P-SPH pair functions
# ---------------------------------------------------------------------------


# ---------------------------------------------------------------------------
# Figure 2: settling
# ---------------------------------------------------------------------------


def _draw_particles(ax, x, box, c, size) -> None:
    ax.add_patch(Rectangle((0, 0), box[0], box[1], fill=False, ec="#333333", lw=1.0, zorder=3))
    if x is not None:
        xw = np.mod(np.asarray(x)[:, :2], np.asarray(box))
        ax.scatter(xw[:, 0], xw[:, 1], s=size, c=c, lw=0, zorder=2)
    pad = 0.02 * max(box)
    ax.set_xlim(-pad, box[0] + pad)
    ax.set_ylim(-pad, box[1] + pad)
    ax.set_aspect("equal")
    ax.grid(False)
    for sp in ax.spines.values():
        sp.set_visible(False)
    ax.set_xticks(np.linspace(0, box[0], 3))
    ax.set_yticks(np.linspace(0, box[1], 3))


def fig_settling(
    panels: list[dict],
    title: str = "Settling of a random distribution in the periodic box (Figure 2)",
) -> Figure:
    """Start (top) and settled state (bottom) per scheme, ς in the titles."""
    n = max(len(panels), 1)
    box = panels[0]["box"] if panels else (1.0, 0.6)
    w = 4.1
    with style():
        panel_h = (w - 0.5) * box[1] / box[0]
        fig, axes = plt.subplots(2, n, figsize=(w * n, 2 * panel_h + 2.1), squeeze=False)
        for j, p in enumerate(panels):
            c = colour(p["scheme"])
            npart = p.get("n") or 1000
            size = 9.0 * 980 / max(npart, 1)
            top, bot = axes[0, j], axes[1, j]
            sub = f"\n({p['subtitle']})" if p.get("subtitle") else ""
            ngb = f"N_ngb {p['n_ngb']:g}, " if p.get("n_ngb") is not None else ""
            if p.get("x0") is None and p.get("x1") is None:
                for ax in (top, bot):
                    _draw_particles(ax, None, box, c, size)
                top.set_title(f"{p['title']}\nstart")
                bot.set_title(f"{p['status']}")
                no_data(bot, wrap(f"{p['status']}: {p.get('reason', '')}"))
                no_data(top, f"{p['status']}: nothing ran")
                continue
            s0 = pct(p.get("sig0"))
            s1 = pct(p.get("sig1"))
            _draw_particles(top, p.get("x0"), box, c, size)
            _draw_particles(bot, p.get("x1"), box, c, size)
            top.set_title(f"{p['title']}{sub}\nstart: {ngb}ς = {s0}")
            st = p.get("used_status", "")
            tag = "" if st == "stable" else f" ({st})"
            bot.set_title(f"settled: ς = {s1}{tag}")
        for ax in axes[1, :]:
            ax.set_xlabel("x")
        for ax in axes[:, 0]:
            ax.set_ylabel("y")
        fig.suptitle(title)
    return fig


def pct(v: Any) -> str:
    return "n/a" if v is None else f"{float(v):.1f} %"


# ---------------------------------------------------------------------------
# Figures 3 and 4: shock tubes
# ---------------------------------------------------------------------------

_WAVE_TAGS = {"rarefaction": ("head", "tail"), "contact": ("CD",), "shock": ("SW",)}


def fig_shock(panels: list[dict], info: dict, title: str) -> Figure:
    """Density (top) and velocity (bottom) per scheme against the exact solution."""
    n = max(len(panels), 1)
    sol, t, x0 = info["sol"], info["t"], info["x0"]
    lo, hi = info["domain"]
    wlo, whi = info["window"]
    xe = np.linspace(lo, hi, 4001)
    rho_e, u_e, _, _ = sol.sample(xe, t, x0)
    waves = sol.wave_positions(t, x0)
    with style():
        fig, axes = plt.subplots(  # one panel alone is widened to hold the legend
            2, n, figsize=(max(4.3 * n, 7.0), 6.6), sharex=True, sharey="row", squeeze=False
        )
        for j, p in enumerate(panels):
            for i, (fld, ye, name) in enumerate(
                (("rho", rho_e, "density ρ"), ("u", u_e, "velocity u"))
            ):
                ax = axes[i, j]
                _wave_backdrop(ax, lo, hi, (wlo, whi), waves)
                if p.get("x") is not None:
                    ax.plot(
                        p["x"],
                        p[fld],
                        ls="none",
                        marker=".",
                        ms=3.2,
                        color=colour(p["scheme"]),
                        label=f"{label(p['scheme'])} particles",
                        zorder=2,
                    )
                ax.plot(xe, ye, color=EXACT_COLOUR, lw=1.0, label="exact", zorder=3)
                if i == 0:
                    m = p.get("metrics") or {}
                    r2 = m.get("r2_rho")
                    head = p["title"] + (f"\n{p['subtitle']}" if p.get("subtitle") else "")
                    st = p.get("used_status")
                    tag = f", {st}" if st and st != "stable" else ""
                    ax.set_title(
                        head
                        + (f"\nr²(ρ) = {r2:.4f}{tag}" if r2 is not None else f"\n{p['status']}"),
                        pad=8 + 10 * (1 + max(lv for *_, lv in _wave_tags(waves, lo, hi))),
                    )
                else:
                    r2 = (p.get("metrics") or {}).get("r2_u")
                    if r2 is not None:
                        ax.text(
                            0.03,
                            0.95,
                            f"r²(u) = {r2:.4f}",
                            transform=ax.transAxes,
                            va="top",
                            fontsize=9,
                            bbox={"fc": "white", "ec": "none", "alpha": 0.8},
                        )
                if p.get("x") is None:
                    no_data(ax, wrap(f"{p['status']}: {p.get('reason', '')}", 34))
                if j == 0:
                    ax.set_ylabel(name)
                if i == 1:
                    ax.set_xlabel("x")
        # wave labels on the top row, above the axes
        tagged = _wave_tags(waves, lo, hi)
        for ax in axes[0, :]:
            _wave_labels(ax, tagged)
        for ax in axes.ravel():
            ax.set_xlim(lo, hi)
        xs_c = [w["x_head"] for w in waves if w["kind"] == "contact"]
        xs_s = [w["x_head"] for w in waves if w["kind"] == "shock"]
        if xs_c and xs_s and min(abs(a - b) for a in xs_c for b in xs_s) < 0.08 * (hi - lo):
            a = min(xs_c + xs_s)
            b = max(xs_c + xs_s)
            pad = 0.6 * (b - a) + 0.01 * (hi - lo)
            for j, p in enumerate(panels):
                if p.get("x") is not None:
                    _zoom_inset(axes[0, j], p, xe, rho_e, (a - pad, b + pad), waves)
        handles = [
            Line2D([], [], color=EXACT_COLOUR, lw=1.2, label="exact solution"),
            Line2D(
                [],
                [],
                color="#555555",
                lw=0.8,
                ls=(0, (2, 2)),
                label="exact wave positions (RH, RT, CD, SW)",
            ),
            Patch(color="#cccccc", alpha=0.45, label="outside the evaluation window"),
        ]
        drawn = []  # one legend entry per scheme, however many panels show it
        for p in panels:
            if p.get("x") is not None and p["scheme"] not in drawn:
                drawn.append(p["scheme"])
                handles.append(
                    Line2D(
                        [],
                        [],
                        ls="none",
                        marker=".",
                        ms=8,
                        color=colour(p["scheme"]),
                        label=f"{label(p['scheme'])} particles",
                    )
                )
        fig.legend(
            handles=handles, loc="lower center", ncol=3, bbox_to_anchor=(0.5, -0.005), fontsize=8.5
        )
        fig.get_layout_engine().set(rect=(0, 0.075, 1, 0.93))
        fig.suptitle(f"{title} at t = {t:g} (γ = {info['gamma']:g})")
    return fig


def fig_exact(sol, t: float, x0: float, domain, window, title: str) -> Figure:
    """The exact Riemann solution at time t: density, velocity, pressure and
    specific internal energy (``psph exact --plot``), with every wave marked."""
    lo, hi = float(domain[0]), float(domain[1])
    xe = np.linspace(lo, hi, 4001)
    fields = sol.sample(xe, t, x0)
    names = ("density ρ", "velocity u", "pressure P", "internal energy e")
    waves = sol.wave_positions(t, x0)
    tagged = _wave_tags(waves, lo, hi)
    top = max((lv for *_, lv in tagged), default=0)
    with style():
        fig, axes = plt.subplots(2, 2, figsize=(9.0, 6.4), sharex=True, squeeze=False)
        for ax, y, name in zip(axes.ravel(), fields, names, strict=True):
            _wave_backdrop(ax, lo, hi, window, waves)
            ax.plot(xe, y, color=EXACT_COLOUR, lw=1.3, zorder=3)
            ax.set_ylabel(name)
            ax.set_xlim(lo, hi)
            _wave_labels(ax, tagged)
            ax.set_title(" ", pad=4 + 10 * (1 + top))  # room for the wave tags
        for ax in axes[1, :]:
            ax.set_xlabel("x")
        handles = [
            Line2D([], [], color=EXACT_COLOUR, lw=1.3, label="exact solution"),
            Line2D([], [], color="#555555", lw=0.8, ls=(0, (2, 2)),
                   label="wave positions (RH/RT rarefaction head/tail, CD contact, SW shock)"),
            Patch(color="#cccccc", alpha=0.45, label="outside the evaluation window"),
        ]
        fig.legend(handles=handles, loc="lower center", ncol=2, bbox_to_anchor=(0.5, -0.005),
                   fontsize=8.5)
        fig.get_layout_engine().set(rect=(0, 0.07, 1, 0.94))
        fig.suptitle(f"{title}: exact solution at t = {t:g} (γ = {sol.gamma:g}); "
                     f"p* = {sol.p_star:.4g}, u* = {sol.u_star:.4g}")
    return fig


def _wave_backdrop(ax, lo: float, hi: float, window, waves: list[dict]) -> None:
    """Shade outside the evaluation window and dash every exact wave position."""
    ax.axvspan(lo, window[0], color="#cccccc", alpha=0.45, lw=0)
    ax.axvspan(window[1], hi, color="#cccccc", alpha=0.45, lw=0)
    for w in waves:
        for xv in {w["x_head"], w["x_tail"]}:
            ax.axvline(xv, color="#555555", lw=0.8, ls=(0, (2, 2)), zorder=1)
    ax.grid(axis="x", visible=False)


def _wave_labels(ax, tagged: list[tuple[float, str, int]]) -> None:
    """The wave tags (RH, RT, CD, SW) above the axes, one text level each."""
    trans = ax.get_xaxis_transform()
    for xv, tag, level in tagged:
        ax.text(xv, 1.01 + 0.045 * level, tag, transform=trans, ha="center", va="bottom",
                fontsize=7.5, color="#444444")


def _wave_tags(waves: list[dict], lo: float, hi: float) -> list[tuple[float, str, int]]:
    """(x, tag, text level) of every wave position; close tags go on higher levels."""
    tags: list[tuple[float, str]] = []
    for w in waves:
        if w["kind"] == "rarefaction":
            tags += [(w["x_head"], "RH"), (w["x_tail"], "RT")]
        else:
            tags.append((w["x_head"], "CD" if w["kind"] == "contact" else "SW"))
    out = []
    ends: list[float] = []  # per text level, the x of its last tag
    gap = 0.045 * (hi - lo)
    for xv, tag in sorted(tags):
        level = next((k for k, e in enumerate(ends) if xv - e >= gap), len(ends))
        if level == len(ends):
            ends.append(xv)
        ends[level] = xv
        out.append((xv, tag, level))
    return out


def _zoom_inset(ax, p: dict, xe, ye, xr: tuple[float, float], waves) -> None:
    """A zoom on the thin shell between contact and shock (the blast wave)."""
    ins = ax.inset_axes([0.05, 0.33, 0.42, 0.5])
    sel = (xe >= xr[0]) & (xe <= xr[1])
    ins.plot(xe[sel], ye[sel], color=EXACT_COLOUR, lw=1.0, zorder=3)
    if p.get("x") is not None:
        m = (p["x"] >= xr[0]) & (p["x"] <= xr[1])
        ins.plot(
            p["x"][m],
            p["rho"][m],
            ls="none",
            marker=".",
            ms=3.5,
            color=colour(p["scheme"]),
            zorder=2,
        )
    for w in waves:
        for xv in {w["x_head"], w["x_tail"]}:
            if xr[0] <= xv <= xr[1]:
                ins.axvline(xv, color="#555555", lw=0.8, ls=(0, (2, 2)))
    ins.set_xlim(*xr)
    ins.tick_params(labelsize=7)
    ins.set_title("zoom: contact and shock", fontsize=7.5, pad=2)
    ins.grid(False)
    for sp in ("top", "right"):
        ins.spines[sp].set_visible(True)


# ---------------------------------------------------------------------------
# Sweeps
# ---------------------------------------------------------------------------


def status_of(s: Any) -> str:
    s = str(s) if s is not None else "missing"
    return s if s in STATUS_COLOURS else "missing"


# Where a point's label may go (offset points), in order of preference.


def num_key(v: str):
    try:
        return (0, float(v), "")
    except ValueError:
        return (1, 0.0, v)


def short(v: str) -> str:
    try:
        f = float(v)
    except ValueError:
        return v
    return f"{f:g}"




# ---------------------------------------------------------------------------
# The 2D scenes (issue #15): one drawing per case, SCENE_FIGURES
# ---------------------------------------------------------------------------
# Each takes panels (one per run, from report.panels.scene_panel: scheme,
# title, subtitle, status, reason, metrics, and where a snapshot was read x,
# v, rho, P, time; series for a recorded one), scene_info(cfg) and a title.


def scene_info(cfg: dict) -> dict:
    """What a scene drawing needs of the configuration (the runs drawn share it)."""
    return {"case": cfg["case"], "cfg": cfg, "t": float(cfg["t_end"]),
            "gamma": float(cfg["gamma"])}


def _scene_axes(rows: int, n: int, width: float = 3.6, height: float = 2.7, extra: int = 0):
    fig, axes = plt.subplots(rows, n + extra, figsize=(width * (n + extra), height * rows + 0.9),
                             squeeze=False)
    return fig, axes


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
        fig.suptitle(f"{title} at t = {info['t']:g}")
    return fig


def _radial_density(panels: list[dict], info: dict, suptitle: str, exact: tuple,
                    shock_radius: float, r_max: float, y_max: float, exact_label: str,
                    line) -> Figure:
    """rho(r) about the origin of every run's particles against an exact profile
    ``exact`` = (r, rho), the exact shock radius dashed; ``line(metrics)`` is the
    panel's one-line summary (Sedov's and Noh's drawings)."""
    t = info["t"]
    with style():
        fig, axes = _scene_axes(1, len(panels), height=3.2)
        for j, p in enumerate(panels):
            ax = axes[0, j]
            if p.get("x") is not None:
                _, r = _radius(p, (0.0, 0.0), None)
                _points(ax, r, p["rho"], p["scheme"], p.get("n"))
            else:
                _missing(ax, p)
            ax.plot(*exact, color=EXACT_COLOUR, lw=1.1, zorder=3)
            ax.axvline(shock_radius, color="#555555", lw=0.8, ls=(0, (2, 2)), zorder=1)
            ax.set_xlim(0.0, r_max)
            ax.set_ylim(0.0, y_max)
            ax.set_title(_panel_head(p, line(p.get("metrics") or {}), t), fontsize=9)
            ax.set_xlabel("r")
            if j == 0:
                ax.set_ylabel("density ρ")
        handles = [Line2D([], [], color=EXACT_COLOUR, lw=1.2, label=exact_label),
                   Line2D([], [], color="#555555", lw=0.8, ls=(0, (2, 2)),
                          label=f"exact shock radius {shock_radius:.3f}")]
        handles += [Line2D([], [], ls="none", marker=".", ms=8, color=colour(s),
                           label=f"{label(s)} particles")
                    for s in dict.fromkeys(p["scheme"] for p in panels if p.get("x") is not None)]
        fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8.5)
        fig.get_layout_engine().set(rect=(0, 0.08, 1, 0.9))
        fig.suptitle(suptitle)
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

    return _radial_density(panels, info, f"{title} at t = {t:g} (γ = {info['gamma']:.4g})",
                           (re, sol.profile(re, t)[0]), sol.shock_radius(t), 0.5, 1.12 * post,
                           "self-similar solution", line)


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
        fig.suptitle(f"{title} at t = {info['t']:g}: density")
    return fig


def fig_kelvin_helmholtz(panels: list[dict], info: dict, title: str) -> Figure:
    """Kelvin-Helmholtz: each run's density map at the end, and the mode
    amplitude M(t) of every run against the linear theory's growth rate."""
    with style():
        fig, axes = _scene_axes(1, len(panels), width=3.4, height=3.3, extra=1)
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
        if ax.lines:
            ax.legend(fontsize=7.5, loc="lower right")
        fig.suptitle(f"{title}: density at t = {info['t']:g} and mode growth")
    return fig


def fig_ladder(points: dict, ladder, title: str, ylabel: str) -> Figure:
    """A convergence ladder: ``points`` label -> (scheme or "pysph", {N: value}),
    the value against sqrt(N), log-log; PySPH's quoted values open and dashed."""
    from matplotlib.ticker import LogLocator, NullFormatter, StrMethodFormatter

    with style():
        fig, ax = plt.subplots(figsize=(6.6, 4.6))
        markers = ("o", "s", "D", "^", "v", "P", "X")
        seen: dict[str, int] = {}
        for k, (lab, (scheme, pts)) in enumerate(points.items()):
            ns = sorted(pts)
            if not ns:
                continue
            x = np.sqrt(np.asarray(ns, float))
            y = np.asarray([pts[n] for n in ns], float)
            if scheme == "pysph":
                ax.loglog(x, y, ls="--", marker=markers[k % len(markers)], mfc="white", ms=7,
                          mew=1.2, color=EXACT_COLOUR, lw=0.9, label=f"{lab} (quoted)")
            else:
                nth = seen[scheme] = seen.get(scheme, -1) + 1  # a scheme's variants: own dashes
                ax.loglog(x, y, ls=("-", ":", "-.")[nth % 3], marker=markers[k % len(markers)],
                          ms=6, color=colour(scheme), lw=1.2, label=lab)
        if not ax.lines:
            no_data(ax, "no ladder runs in this build")
        ax.set_xticks([math.sqrt(n) for n in ladder])
        ax.set_xticklabels([f"{round(math.sqrt(n))}²" for n in ladder])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.yaxis.set_major_formatter(StrMethodFormatter("{x:g}"))
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("particles (square lattice)")
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize=10)
        # Beside the axes: inside, it hid the top curve's finest point.
        ax.legend(fontsize=7.5, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    return fig


#: The drawing of each scene case (``psph plot`` and the report's scene studies).
def fig_noh(panels: list[dict], info: dict, title: str) -> Figure:
    """Noh: rho(r) of every particle against the closed form at t."""
    from psph_bench.exact import noh as exact_noh  # lazy: as the other scene drawings

    t, gamma = info["t"], info["gamma"]
    re = np.linspace(1e-3, 0.8, 1600)
    post = exact_noh.post_shock(gamma)["rho"]

    def line(m: dict) -> str:
        pl, r_s = m.get("plateau_rho"), m.get("shock_radius")
        return (f"plateau {pl:.3g}, shock at r = {r_s:.3f}"
                if pl is not None and r_s is not None else "")

    return _radial_density(panels, info, f"{title} at t = {t:g} (γ = {gamma:.4g})",
                           (re, exact_noh.profile(re, t, gamma)[0]),
                           exact_noh.shock_radius(t, gamma), 0.8, 1.15 * post,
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


SCENE_FIGURES = {"gresho": fig_gresho, "sedov": fig_sedov, "square": fig_square,
                 "kelvin_helmholtz": fig_kelvin_helmholtz, "noh": fig_noh,
                 "taylor_green": fig_taylor_green}
