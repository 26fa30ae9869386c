"""The report's figures (matplotlib, Agg, the house style ``psph.mplstyle``).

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
from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch, Rectangle  # noqa: E402
from matplotlib.transforms import Bbox  # noqa: E402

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
LABELS = {"mpm": "MPM", "gsph": "GSPH", "psph": "P-SPH"}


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
    return LABELS.get(scheme, scheme.upper())


def png_bytes(fig: Figure, fmt: str = "png") -> bytes:
    """Render a figure to PNG (or ``fmt``: pdf, svg) bytes, and close it."""
    buf = _stdio.BytesIO()
    try:
        fig.savefig(buf, format=fmt)
    finally:
        plt.close(fig)
    return buf.getvalue()


def _no_data(ax, text: str) -> None:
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


def _wrap(text: str, width: int = 38) -> str:
    return "\n".join(textwrap.wrap(str(text), width)) if text else ""


# ---------------------------------------------------------------------------
# Figure 1: P-SPH pair functions
# ---------------------------------------------------------------------------


def _psph_functions():
    try:
        from psph_bench.schemes import psph
    except ImportError as exc:  # pragma: no cover - the package always has it
        raise FigureUnavailable(f"psph_bench.schemes.psph cannot be imported ({exc})") from None
    need = ("phi", "force_shape", "Phi")
    lacking = [n for n in need if not callable(getattr(psph, n, None))]
    if lacking:
        raise FigureUnavailable(
            "psph_bench.schemes.psph does not provide "
            + ", ".join(lacking)
            + " (phi(q, eps, zeta, sigma), force_shape(q, eps, zeta), Phi(q, eps, zeta), q0) yet"
        )
    return psph


def _q0(psph, eps: float, zeta: float) -> float:
    q0 = getattr(psph, "q0", None)
    if callable(q0):
        try:
            return float(q0(eps, zeta))
        except TypeError:
            pass
    from scipy.optimize import brentq

    def f(q):
        return float(np.asarray(psph.force_shape(np.array([q]), eps, zeta)).ravel()[0])

    a, b = 0.9 * eps + 1e-6, 1.0 - 1e-7
    if f(a) * f(b) >= 0:
        return float("nan")
    return float(brentq(f, a, b, xtol=1e-12))


def fig_potential(paper_fig1: dict | None = None) -> Figure:
    """φ, Φ (top) and f (bottom) against q for the paper's Figure 1 and the defaults."""
    psph = _psph_functions()
    p1 = paper_fig1 or {"h": 3.0, "epsilon": 0.6, "zeta": 1.25, "sigma": 1.0}
    sets = [
        (
            "Paper's Figure 1",
            float(p1["epsilon"]),
            float(p1["zeta"]),
            float(p1["sigma"]),
            float(p1.get("h", 3.0)),
        ),
        ("Suite defaults", 0.45, 1.0, 1.0, None),
    ]
    with style():
        fig, axes = plt.subplots(2, 2, figsize=(10.5, 7.2), sharex="col")
        for j, (title, eps, zeta, sigma, h) in enumerate(sets):
            core = 0.9 * eps
            q = np.linspace(core + 1e-4, 1.0, 2000)
            phi = np.asarray(psph.phi(q, eps, zeta, sigma), float)
            Phi = np.asarray(psph.Phi(q, eps, zeta), float)
            f = np.asarray(psph.force_shape(q, eps, zeta), float)
            q0 = _q0(psph, eps, zeta)
            top, bot = axes[0, j], axes[1, j]
            top.plot(q, phi, color="#0072B2", label="φ(q), eq. 12 (the paper's Figure 1)")
            top.plot(q, Phi, color="#D55E00", ls="--", label="Φ(q) = ∫$_q^1$ f ds (true potential)")
            bot.plot(q, f, color="#009E73", label="f(q), eq. 13 (> 0: repulsive)")
            # y ranges: the divergence at the core is cut so that the well stays readable.
            pmin = float(min(np.nanmin(phi), np.nanmin(Phi)))
            fmin = float(np.nanmin(f))
            top.set_ylim(1.35 * pmin, -1.5 * pmin)
            bot.set_ylim(1.6 * fmin, -4.0 * fmin)
            for ax in (top, bot):
                ax.axhline(0, color="#888888", lw=0.7)
                ax.axvspan(0, core, color="#bbbbbb", alpha=0.45, lw=0)
                ax.axvline(core, color="#555555", lw=1.0)
                ax.text(
                    core - 0.012,
                    0.5,
                    f"hard core  q ≤ 0.9ε = {core:.3g}",
                    rotation=90,
                    transform=ax.get_xaxis_transform(),
                    ha="right",
                    va="center",
                    fontsize=8.5,
                    color="#333333",
                )
                if math.isfinite(q0):
                    ax.axvline(q0, color="#555555", lw=1.0, ls=":")
            if math.isfinite(q0):
                bot.text(
                    q0 + 0.008,
                    0.04,
                    f"q0 = {q0:.3f} (f = 0)",
                    transform=bot.get_xaxis_transform(),
                    ha="left",
                    va="bottom",
                    fontsize=8.5,
                    color="#333333",
                )
                bot.text(
                    0.5 * (core + q0),
                    -1.2 * fmin,
                    "repulsive",
                    ha="center",
                    va="bottom",
                    fontsize=9,
                    color="#009E73",
                )
                bot.text(
                    0.5 * (q0 + 1.0),
                    1.3 * fmin,
                    "attractive",
                    ha="center",
                    va="top",
                    fontsize=9,
                    color="#009E73",
                )
            top.set_title(f"{title}: ε = {eps:g}, ζ = {zeta:g}, σ = {sigma:g}")
            top.set_ylabel("potential (dimensionless)")
            bot.set_ylabel("force shape f(q)")
            bot.set_xlabel("q = r / H")
            for ax in (top, bot):
                ax.set_xlim(max(0.0, core - 0.12), 1.0)
                ax.legend(loc="upper right", fontsize=8.5)
            if h is not None:
                sec = top.secondary_xaxis(
                    "top", functions=(lambda x, h=h: x * h, lambda x, h=h: x / h)
                )
                sec.set_xlabel(f"R = q h  (h = {h:g}, as in the paper)")
        fig.suptitle("P-SPH pair potential and force (Figure 1)")
    return fig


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
                _no_data(bot, _wrap(f"{p['status']}: {p.get('reason', '')}"))
                _no_data(top, f"{p['status']}: nothing ran")
                continue
            s0 = _pct(p.get("sig0"))
            s1 = _pct(p.get("sig1"))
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


def _pct(v: Any) -> str:
    return "n/a" if v is None else f"{float(v):.1f} %"


def fig_gr(panels: list[dict]) -> Figure:
    """g(r) of the settled states, r in units of the hexagonal spacing d_l."""
    from psph_bench.analysis.order import hex_spacing, rdf

    with style():
        fig, ax = plt.subplots(figsize=(7.5, 4.6))
        ref_drawn = False
        for p in panels:
            gr = p.get("gr")
            if not gr:
                continue
            box = p["box"]
            n = p.get("n") or 980
            d_l = hex_spacing(int(n), float(box[0] * box[1]))
            r = np.asarray(gr["r"], float) / d_l
            g = np.asarray(gr["g"], float)
            ax.plot(
                r, g, color=colour(p["scheme"]), label=f"{p['title']} (ς {_pct(p.get('sig1'))})"
            )
            if not ref_drawn and p.get("x0") is not None:
                r0, g0 = rdf(np.asarray(p["x0"])[:, :2], box, nbins=len(r))
                ax.plot(
                    r0 / d_l,
                    g0,
                    color="#999999",
                    lw=1.0,
                    ls="--",
                    label=f"{p['title']} start (ς {_pct(p.get('sig0'))})",
                )
                ref_drawn = True
        for k, shell in enumerate((1.0, math.sqrt(3), 2.0, math.sqrt(7), 3.0)):
            ax.axvline(
                shell,
                color="#777777",
                lw=0.7,
                ls=":",
                label="hexagonal lattice shells" if k == 0 else None,
            )
        ax.axhline(1.0, color="#555555", lw=0.7)
        ax.set_xlabel("r / d_l  (d_l: hexagonal spacing at the same density)")
        ax.set_ylabel("g(r)")
        ax.set_xlim(0, 5.0)
        ax.set_ylim(0, None)
        ax.legend(loc="lower right")
        ax.set_title("Radial distribution function of the settled states")
    return fig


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
                    _no_data(ax, _wrap(f"{p['status']}: {p.get('reason', '')}", 34))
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


def _status_of(s: Any) -> str:
    s = str(s) if s is not None else "missing"
    return s if s in STATUS_COLOURS else "missing"


def fig_neighbour_sweep(rows, paper_ranges: dict, ranges: dict, title: str) -> Figure:
    """Status per neighbour count per scheme (and variant), with the stable ranges."""
    df = rows
    var = "variant" in df.columns
    keys = list(ranges)
    with style():
        fig, ax = plt.subplots(figsize=(9.0, 1.2 + 0.75 * max(len(keys), 1) + 0.9))
        ylabels = []
        for k, (scheme, variant) in enumerate(keys):
            y = len(keys) - 1 - k
            sub = df[df["scheme"] == scheme]
            if var:
                sub = sub[sub["variant"].fillna("").astype(str) == variant]
            xs = sub["neighbours"].astype(float).to_numpy()
            st = [_status_of(s) for s in sub["status"]]
            lo, hi, best = ranges[(scheme, variant)]
            if lo is not None:
                ax.plot(
                    [lo, hi],
                    [y + 0.18, y + 0.18],
                    color=colour(scheme),
                    lw=5,
                    alpha=0.55,
                    solid_capstyle="butt",
                )
                if best is not None:
                    ax.plot(
                        [best],
                        [y + 0.18],
                        marker="*",
                        ms=11,
                        color=colour(scheme),
                        mec="k",
                        mew=0.5,
                        zorder=5,
                    )
            pr = paper_ranges.get(scheme)
            if pr:
                ax.plot(pr, [y - 0.2, y - 0.2], color="#999999", lw=3, solid_capstyle="butt")
            ax.scatter(
                xs,
                np.full(xs.shape, y),
                c=[STATUS_COLOURS[s] for s in st],
                s=46,
                edgecolors="#333333",
                linewidths=0.6,
                zorder=4,
            )
            ylabels.append(
                label(scheme) + (f"\n{variant}" if variant not in ("", "default") else "")
            )
        ax.set_yticks(range(len(keys)))
        ax.set_yticklabels(ylabels[::-1])
        ax.set_ylim(-0.7, len(keys) - 0.3)
        ax.set_xscale("log")
        ax.set_xlabel("target neighbour count N_ngb")
        ax.grid(axis="y", visible=False)
        present = [s for s in STATUS_ORDER if s in {_status_of(x) for x in df["status"]}]
        handles = [
            Line2D(
                [], [], ls="none", marker="o", ms=7, mfc=STATUS_COLOURS[s], mec="#333333", label=s
            )
            for s in present
        ]
        handles += [
            Line2D([], [], color="#777777", lw=5, alpha=0.55, label="measured stable range"),
            Line2D(
                [],
                [],
                ls="none",
                marker="*",
                ms=10,
                color="#777777",
                mec="k",
                label="best count (lowest ς)",
            ),
            Line2D([], [], color="#999999", lw=3, label="paper's range (Table 1)"),
        ]
        ax.legend(
            handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=4, fontsize=8.5
        )
        ax.set_title(title)
    return fig


def _plain_log_ticks(ax) -> None:
    from matplotlib.ticker import FuncFormatter, NullFormatter

    fmt = FuncFormatter(lambda v, _pos: f"{v:g}")
    for axis, lim in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        axis.set_major_formatter(fmt)
        few = lim[0] > 0 and np.log10(lim[1] / lim[0]) < 1.3
        axis.set_minor_formatter(fmt if few else NullFormatter())
    ax.tick_params(which="minor", labelsize=8)


def fig_tradeoff(df, case: str) -> Figure:
    """L1(ρ) against loop wall time, log-log, one line per scheme, Pareto front marked."""
    with style():
        fig, ax = plt.subplots(figsize=(7.6, 5.2))
        tags = []
        groups = [
            c
            for c in ("variant", "neighbours")
            if c in df.columns and df[c].astype(str).nunique() > 1
        ]
        for keys, sub in df.groupby(["scheme"] + groups):
            keys = keys if isinstance(keys, tuple) else (keys,)
            scheme = keys[0]
            extra = ", ".join(
                f"{c} {_short(str(v))}" for c, v in zip(groups, keys[1:], strict=True)
            )
            sub = sub.sort_values("wall_s")
            mine = df[df["scheme"] == scheme]
            rank = 0
            if groups:
                vals = sorted(mine[groups[0]].astype(str).unique(), key=_num_key)
                rank = vals.index(str(keys[1]))
            ax.plot(
                sub["wall_s"],
                sub["l1_rho"],
                marker=SCHEME_MARKERS.get(scheme, "o"),
                ms=6,
                ls=["-", "--", "-.", ":"][rank % 4],
                color=colour(scheme),
                label=label(scheme) + (f" ({extra})" if extra else ""),
            )
            if "N" in sub.columns:
                for _, r in sub.iterrows():
                    if np.isfinite(r["wall_s"]) and np.isfinite(r["l1_rho"]):
                        tags.append(ax.annotate(
                            f"{int(r['N'])}",
                            (r["wall_s"], r["l1_rho"]),
                            textcoords="offset points",
                            xytext=LABEL_OFFSETS[0],
                            fontsize=7,
                            color=colour(scheme),
                        ))
        front = df[df["pareto"]].sort_values("wall_s")
        if not front.empty:
            ax.step(
                front["wall_s"],
                front["l1_rho"],
                where="post",
                color="k",
                lw=1.0,
                ls=":",
                label="Pareto front (no run both faster and more accurate)",
            )
            ax.scatter(
                front["wall_s"],
                front["l1_rho"],
                s=140,
                facecolors="none",
                edgecolors="k",
                lw=1.0,
                zorder=5,
            )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.autoscale_view()
        _plain_log_ticks(ax)
        ax.set_xlabel("solver loop wall time (s)")
        ax.set_ylabel("L1(ρ) in the evaluation window")
        ax.set_title(f"Speed–accuracy trade-off: {case} (labels: particle count N)")
        ax.legend(fontsize=8)
        _declutter(fig, tags)
    return fig


# Where a point's label may go (offset points), in order of preference.
LABEL_OFFSETS = ((6, 1), (6, -9), (-20, 1), (-20, -9), (1, 7), (1, -15), (10, 9), (10, -17))


def _declutter(fig: Figure, tags: list) -> None:
    """Move each point label to the first offset where it overlaps no marker
    and no label placed before it; a label with no free place is hidden (its
    line's other labels still give the sequence)."""
    if not tags:
        return
    fig.canvas.draw()  # run the layout so that extents are final
    renderer = fig.canvas.get_renderer()
    ax = tags[0].axes
    r = 4.5 * fig.dpi / 72  # a marker's half-size in pixels (markers are 6 points)
    placed = [Bbox.from_extents(px - r, py - r, px + r, py + r)
              for line in ax.get_lines() if line.get_marker() not in (None, "None", "")
              for px, py in ax.transData.transform(line.get_xydata())
              if np.isfinite(px) and np.isfinite(py)]
    for t in tags:
        for off in LABEL_OFFSETS:
            t.xyann = off
            box = t.get_window_extent(renderer)
            if not any(box.overlaps(b) for b in placed):
                placed.append(box)
                break
        else:
            t.set_visible(False)


def _num_key(v: str):
    try:
        return (0, float(v), "")
    except ValueError:
        return (1, 0.0, v)


def fig_stability_maps(df, swept: list[str], sweep_name: str) -> list[tuple[str, Figure]]:
    """Status maps over the swept values: one figure per config (and part), a panel per scheme.

    Two swept values that vary give a heat map (x: the first, y: the second);
    one gives a strip (y: the variant when there are several). Several runs
    in one cell (a third swept value) show the worst status.
    """
    out: list[tuple[str, Figure]] = []
    if df.empty:
        return out
    cmap = ListedColormap([STATUS_COLOURS[s] for s in STATUS_ORDER])
    keys = ["config"] + (["part"] if "part" in df.columns else [])
    for key, sub in df.groupby(keys, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        cand = [
            c
            for c in swept
            if c in sub.columns
            and c not in ("part", "variant")
            and sub[c].dropna().astype(str).nunique() > 1
        ]
        if not cand:
            continue
        xcol = cand[0]
        ycol = cand[1] if len(cand) > 1 else None
        if ycol is None and "variant" in sub.columns and sub["variant"].astype(str).nunique() > 1:
            ycol = "variant"
        schemes = [s for s in ("mpm", "gsph", "psph") if s in set(sub["scheme"])]
        schemes += [s for s in sub["scheme"].unique() if s not in schemes]
        nx = max(len(_sorted_values(sub[xcol].dropna())), 1)
        ny = max(len(_sorted_values(sub[ycol].dropna())), 1) if ycol else 1
        with style():
            # One row per scheme, stacked: a long swept axis stays readable
            # (side by side, a 19-count sweep made a figure 3400 px wide).
            fig, axes = plt.subplots(
                len(schemes),
                1,
                figsize=(
                    max(5.0, 0.42 * nx + 1.6),
                    ((1.9 if ycol else 1.5) + 0.42 * ny) * len(schemes) + 0.6,
                ),
                squeeze=False,
            )
            for j, s in enumerate(schemes):
                ax = axes[j, 0]
                ss = sub[sub["scheme"] == s]
                xv = _sorted_values(ss[xcol].dropna())
                yv = _sorted_values(ss[ycol].dropna()) if ycol else [""]
                grid = np.full((len(yv), len(xv)), STATUS_ORDER.index("missing"), float)
                seen = np.zeros(grid.shape, bool)
                for _, r in ss.iterrows():
                    if str(r[xcol]) not in xv or (ycol and str(r[ycol]) not in yv):
                        continue
                    ix = xv.index(str(r[xcol]))
                    iy = yv.index(str(r[ycol])) if ycol else 0
                    code = STATUS_ORDER.index(_status_of(r["status"]))
                    grid[iy, ix] = code if not seen[iy, ix] else max(grid[iy, ix], code)
                    seen[iy, ix] = True
                ax.imshow(
                    grid,
                    cmap=cmap,
                    vmin=-0.5,
                    vmax=len(STATUS_ORDER) - 0.5,
                    aspect="auto",
                    origin="lower",
                    interpolation="nearest",
                )
                ax.set_xticks(np.arange(len(xv) + 1) - 0.5, minor=True)
                ax.set_yticks(np.arange(len(yv) + 1) - 0.5, minor=True)
                ax.grid(which="minor", color="white", lw=1.5)
                ax.grid(which="major", visible=False)
                ax.tick_params(which="minor", length=0)
                rot = len(xv) > 5
                ax.set_xticks(range(len(xv)))
                ax.set_xticklabels(
                    [_short(v) for v in xv],
                    rotation=45 if rot else 0,
                    ha="right" if rot else "center",
                )
                ax.set_yticks(range(len(yv)) if ycol else [])
                if ycol:
                    ax.set_yticklabels([_short(v) for v in yv])
                ax.set_xlabel(xcol)
                if ycol:
                    ax.set_ylabel(ycol)
                ax.set_title(label(s))
                for sp in ax.spines.values():
                    sp.set_visible(False)
            present = [s for s in STATUS_ORDER if s in {_status_of(x) for x in sub["status"]}]
            fig.legend(
                handles=[Patch(fc=STATUS_COLOURS[s], ec="#333333", label=s) for s in present],
                loc="outside lower center",
                ncol=len(present),
            )
            where = ", ".join(str(k) for k in key if isinstance(k, str) and k)
            fig.suptitle(f"Stability map: sweep {sweep_name} ({where})")
        tag = "_".join(_slug(str(k)) for k in key if isinstance(k, str) and k)
        out.append((f"stability_{_slug(sweep_name)}_{tag}.png", fig))
    return out


def _short(v: str) -> str:
    try:
        f = float(v)
    except ValueError:
        return v
    return f"{f:g}"


def _sorted_values(col) -> list[str]:
    vals = list(dict.fromkeys(col.astype(str)))
    try:
        return sorted(vals, key=float)
    except ValueError:
        return vals


def _slug(s: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in s)
