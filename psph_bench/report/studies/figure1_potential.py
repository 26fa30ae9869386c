"""Figure 1: P-SPH's pair functions (the paper's parameters and the suite's)."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from psph_bench import figures as figs
from psph_bench.figures import plt, style
from psph_bench.report.study import Build, Study
from psph_bench.schemes import psph

# --- the figure ---------------------------------------------------------------


def fig_potential(paper_fig1: dict | None = None) -> Figure:
    """φ, Φ (top) and f (bottom) against q for the paper's Figure 1 and the defaults."""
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
            q0 = psph.q0(eps, zeta)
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


def build(b: Build) -> None:
    try:
        b.figure(
            "fig1_potential.png",
            fig_potential(b.paper.get("settings", {}).get("figure1")),
            "P-SPH pair functions against q = r/H: the paper's φ (eq. 12, dimensionless), the "
            "force shape f (eq. 13) and the force's true potential Φ(q) = ∫_q^1 f, for the "
            "paper's Figure 1 parameters and the suite's defaults; the hard core 0.9ε and the "
            "zero of the force q0 are marked.",
        )
    except figs.FigureUnavailable as exc:
        b.note(f"Figure 1 not drawn: {exc}")


STUDY = Study("figure1_potential", build)
