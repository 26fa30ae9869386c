"""The figures shared by the report, ``psph plot`` and ``psph exact``
(matplotlib, Agg, the house style ``psph.mplstyle``): settling and shock-tube
panels, the exact solution, and the house style, colours and helpers that the
report's study modules (``psph_bench.report.studies``) and the 2D scenes'
drawings (:mod:`psph_bench.scene_figures`) draw their own figures with.

Every function takes plain numbers and arrays (gathered by
:mod:`psph_bench.report`) and returns a :class:`matplotlib.figure.Figure`;
:func:`png_bytes` renders one to PNG in memory so the report can write all
its outputs only after every figure has been drawn. Scheme colours are the
same in every figure (:data:`SCHEME_COLOURS`), as are status colours.
"""

from __future__ import annotations

import io as _stdio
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
    tagged = _wave_tags(waves, lo, hi)  # the tags above the top row, and their levels
    pad = 8 + 10 * (1 + max((lv for *_, lv in tagged), default=-1))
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
                        pad=pad,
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
            if lo <= xv <= hi:  # a wave past the domain (a run asked too late) is not drawn
                ax.axvline(xv, color="#555555", lw=0.8, ls=(0, (2, 2)), zorder=1)
    ax.grid(axis="x", visible=False)


def _wave_labels(ax, tagged: list[tuple[float, str, int]]) -> None:
    """The wave tags (RH, RT, CD, SW) above the axes, one text level each."""
    trans = ax.get_xaxis_transform()
    for xv, tag, level in tagged:
        ax.text(xv, 1.01 + 0.045 * level, tag, transform=trans, ha="center", va="bottom",
                fontsize=7.5, color="#444444")


def _wave_tags(waves: list[dict], lo: float, hi: float) -> list[tuple[float, str, int]]:
    """(x, tag, text level) of every wave position inside [lo, hi]; close tags
    go on higher levels. (A tag a billion widths out, from an infeasible run
    asked for t = 1e9, once overflowed matplotlib's text raster.)"""
    tags: list[tuple[float, str]] = []
    for w in waves:
        if w["kind"] == "rarefaction":
            tags += [(w["x_head"], "RH"), (w["x_tail"], "RT")]
        else:
            tags.append((w["x_head"], "CD" if w["kind"] == "contact" else "SW"))
    tags = [(xv, tag) for xv, tag in tags if lo <= xv <= hi]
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


def plain_log_ticks(ax) -> None:
    """Log axes' ticks as plain numbers (0.05, not 5e-2); the minor ticks
    labelled too where an axis spans less than 1.3 decades, and placed at
    1.5 and 2.5 as well below 0.6 (a panel from 0.12 to 0.33 had only 0.2
    and 0.3 labelled)."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    fmt = FuncFormatter(lambda v, _pos: f"{v:g}")
    for axis, lim in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        axis.set_major_formatter(fmt)
        span = np.log10(lim[1] / lim[0]) if lim[0] > 0 else np.inf
        axis.set_minor_formatter(fmt if span < 1.3 else NullFormatter())
        if span < 0.6:
            axis.set_minor_locator(LogLocator(subs=(1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 7.0,
                                                    8.0, 9.0)))
    ax.tick_params(which="minor", labelsize=8)


# --- point labels on crowded plots (the speed-accuracy fronts) ---------------

#: Offsets (points) a point's label tries in turn: beside the point first,
#: then above and below it, then farther out.
LABEL_OFFSETS = ((6, 1), (6, -9), (-20, 1), (-20, -9), (1, 7), (1, -15), (10, 9), (10, -17),
                 (-24, 8), (-24, -16), (14, 1))


def tag_point(ax, text: str, xy, colour_: str):
    """A point's small label, on a pale ground so that a line under it does
    not cross the digits; :func:`declutter` then finds it a place."""
    return ax.annotate(text, xy, textcoords="offset points", xytext=LABEL_OFFSETS[0],
                       fontsize=7, color=colour_, zorder=6,
                       bbox={"boxstyle": "square,pad=0.05", "fc": "white", "ec": "none",
                             "alpha": 0.8})


def _obstacles(ax, fig: Figure) -> tuple[np.ndarray, np.ndarray]:
    """Pixel boxes (x0, y0, x1, y1 rows) of the axes' markers, plotted and
    scattered (a Pareto ring is a scatter marker), and of short pieces along
    its lines (one per 3 pixels)."""
    px_pt = fig.dpi / 72.0
    marks, lines = [], []

    def boxes(pix, r):
        """Squares of half-side r (a number, or one per point) about the finite points."""
        keep = np.isfinite(pix).all(axis=1)
        pix, r = pix[keep], np.broadcast_to(np.asarray(r, float), (len(keep),))[keep]
        return np.column_stack([pix[:, 0] - r, pix[:, 1] - r, pix[:, 0] + r, pix[:, 1] + r])

    for line in ax.get_lines():
        xy = np.asarray(line.get_xydata(), float)
        if not len(xy):
            continue
        if line.get_marker() not in (None, "None", "", " "):
            marks.append(boxes(ax.transData.transform(xy), 0.5 * line.get_markersize() * px_pt
                               + 1.0))
        if line.get_linestyle() in ("None", "", " ") or len(xy) < 2:
            continue
        if line.get_drawstyle() == "steps-post":  # the Pareto staircase's corners
            corners = np.column_stack([xy[1:, 0], xy[:-1, 1]])
            xy = np.insert(xy, np.arange(1, len(xy)), corners, axis=0)
        pix = ax.transData.transform(xy)
        for p0, p1 in zip(pix[:-1], pix[1:], strict=True):
            k = int(np.hypot(*(p1 - p0)) / 3.0) + 1 if np.isfinite([p0, p1]).all() else 0
            s = np.linspace(0.0, 1.0, k + 1)[:, None]
            lines.append(boxes(p0 + (p1 - p0) * s, 0.5 * line.get_linewidth() * px_pt + 0.5))
    for coll in ax.collections:
        offs = np.asarray(coll.get_offsets(), float)
        if not len(offs):
            continue
        sizes = np.asarray(coll.get_sizes() if len(coll.get_sizes()) else [36.0], float)
        r = 0.5 * np.sqrt(np.resize(sizes, len(offs))) * px_pt + 1.0
        marks.append(boxes(ax.transData.transform(offs), r))
    empty = np.empty((0, 4))
    return (np.vstack(marks) if marks else empty), (np.vstack(lines) if lines else empty)


def overlaps(b, boxes: np.ndarray) -> bool:
    """Does the Bbox ``b`` touch any (x0, y0, x1, y1) row of ``boxes``
    (matplotlib's ``Bbox.overlaps``, for many boxes at once)?"""
    return bool(np.any((boxes[:, 0] <= b.x1) & (b.x0 <= boxes[:, 2])
                       & (boxes[:, 1] <= b.y1) & (b.y0 <= boxes[:, 3])))


def declutter(fig: Figure, tags: list) -> None:
    """Move each point label to the first offset (:data:`LABEL_OFFSETS`)
    where it stays inside its axes and overlaps no marker, no line and no
    label placed before it; failing that, the first where it overlaps no
    marker and no label (its pale ground keeps it legible over a line); a
    label with no such place is hidden (its line's other labels still give
    the sequence)."""
    if not tags:
        return
    fig.canvas.draw()  # run the layout so that extents are final
    renderer = fig.canvas.get_renderer()
    by_axes: dict = {}
    for t in tags:
        by_axes.setdefault(t.axes, []).append(t)
    for ax, mine in by_axes.items():
        frame = ax.get_window_extent(renderer)
        placed, lines = _obstacles(ax, fig)
        for t in mine:
            spot = None
            for with_lines in (True, False):
                for off in LABEL_OFFSETS:
                    t.xyann = off
                    b = t.get_window_extent(renderer)
                    inside = (b.x0 >= frame.x0 and b.x1 <= frame.x1
                              and b.y0 >= frame.y0 and b.y1 <= frame.y1)
                    if (inside and not overlaps(b, placed)
                            and not (with_lines and overlaps(b, lines))):
                        spot = (off, b)
                        break
                if spot:
                    break
            if spot:
                t.xyann = spot[0]
                placed = np.vstack([placed, [spot[1].extents]])
            else:
                t.set_visible(False)
