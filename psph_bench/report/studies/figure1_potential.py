"""Figure 1: P-SPH's pair functions (the paper's parameters and the suite's)."""

from __future__ import annotations

from psph_bench import figures as figs
from psph_bench.report.study import Build, Study


def build(b: Build) -> None:
    try:
        b.figure(
            "fig1_potential.png",
            figs.fig_potential(b.paper.get("settings", {}).get("figure1")),
            "P-SPH pair functions against q = r/H: the paper's φ (eq. 12, dimensionless), the "
            "force shape f (eq. 13) and the force's true potential Φ(q) = ∫_q^1 f, for the "
            "paper's Figure 1 parameters and the suite's defaults; the hard core 0.9ε and the "
            "zero of the force q0 are marked.",
        )
    except figs.FigureUnavailable as exc:
        b.note(f"Figure 1 not drawn: {exc}")


STUDY = Study("figure1_potential", build)
