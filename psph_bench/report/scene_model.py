"""What a scene study is made of, and how it judges a number.

The data of the 2D scene battery's studies (issue #15): a scheme's setting
(:class:`Variant`, the defaults and main variants every scene runs), a
metric and how it is judged (:class:`Metric`), a quoted PySPH anchor
(:class:`Anchor`), a ``make peers`` run shown beside the suite's
(:class:`PeerRow`) and one judged without a quoted anchor
(:class:`Counterpart`), a scene (:class:`Scene`) and a planned run's role
(:class:`SceneRun`); and the verdict against an anchor (:func:`judge`,
:func:`verdict_text`), which the scene studies (``report.studies.scenes``)
and the comparison with PySPH run here (``report.scene_peers``) share.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field

from psph_bench.peers.codes import PYSPH_KERNEL_FACTOR, pysph_gaussian_neighbours
from psph_bench.report.gathering import Entry, Gathered
from psph_bench.report.model import extra_fmt
from psph_bench.report.plan import RunSpec


@dataclass(frozen=True)
class Variant:
    """A scheme's setting the scenes run: ``key`` names it in anchors and run roles."""

    key: str
    scheme: str
    label: str
    overrides: tuple[str, ...] = ()
    short: str = ""  # a figure panel's title, where the label is too long for one
    drawn: bool = True  # an extra variant gets a panel of its scene's figure


#: Each scheme's default and its main variants (configs/defaults.yaml's keys):
#: MPM's fixed alpha and its two switches (alpha between mpm.alpha_min and
#: mpm.alpha), GSPH's two per-pair Riemann solvers, P-SPH's default.
VARIANTS = (
    Variant("mpm", "mpm", "MPM, default (fixed α)"),
    Variant("mpm_mm", "mpm", "MPM, Morris–Monaghan switch", ("mpm.switch=morris_monaghan",)),
    Variant("mpm_cd", "mpm", "MPM, Cullen–Dehnen switch", ("mpm.switch=cullen_dehnen",)),
    Variant("gsph", "gsph", "GSPH, default (exact Riemann solver)"),
    Variant("gsph_hllc", "gsph", "GSPH, HLLC Riemann solver", ("gsph.riemann=hllc",)),
    Variant("psph", "psph", "P-SPH, default"),
)
#: A variant one scene adds (``Scene.extra_variants``): MPM with the
#: physical viscosity alone, where the flow has one (Taylor-Green), to
#: separate the artificial viscosity's dissipation from the rest.
MPM_NO_AV = Variant("mpm_a0", "mpm", "MPM, α = 0 (physical viscosity only)", ("mpm.alpha=0",))


def neighbours_text(n: float) -> str:
    """A neighbour count as a ``--set`` value: six digits (PySPH's 40.7150... as 40.715)."""
    return f"{n:.6g}"


#: The overrides that give MPM PySPH's kernel at PySPH's h in 2D: its
#: Gaussian cut at 3h with h = 1.2 spacings (kernel_factor 1.2), 40.7
#: neighbours (``peers.codes.pysph_gaussian_neighbours``).
PYSPH_GAUSSIAN_2D = ("kernel=gaussian", "neighbours.mpm=" + neighbours_text(
    pysph_gaussian_neighbours(PYSPH_KERNEL_FACTOR, 2)))
#: A variant of Gresho and Kelvin-Helmholtz: the default's fixed alpha = 1
#: with PySPH's kernel at PySPH's h, beside PySPH's "alpha >= 1" anchors, so
#: the default's gap to them splits into the kernel's share (Wendland C4 at 40
#: neighbours against PySPH's Gaussian at 40.7) and the rest. Not drawn in
#: the scene's figure (``drawn``): its flow looks like the default's.
MPM_GAUSSIAN = Variant(
    "mpm_gauss", "mpm", "MPM, fixed α = 1, Gaussian kernel at PySPH's h", PYSPH_GAUSSIAN_2D,
    short="MPM, α = 1, Gaussian", drawn=False)
#: Another (Gresho, Kelvin-Helmholtz): the Morris-Monaghan switch with the
#: kernel PySPH's MPM runs use (a Gaussian cut at 3h) at PySPH's own h (its
#: KH example's kernel_factor 1.2: n pi H^2 = pi 3.6^2 = 40.7 neighbours; the
#: variant ran at the schemes' 40 before 2026-12-24, h 0.9 % short of
#: PySPH's), so a gap to PySPH's "alpha >= 0.1" anchor can be split into the
#: kernel's share and the rest. How much one h decides is ``studies.pysph_h``'s.
MPM_MM_GAUSSIAN = Variant(
    "mpm_mm_gauss", "mpm", "MPM, Morris–Monaghan switch, Gaussian kernel at PySPH's h",
    ("mpm.switch=morris_monaghan", *PYSPH_GAUSSIAN_2D),
    short="MPM, M–M switch, Gaussian")
#: The last difference left between the two variants above and PySPH's
#: runs of them: where the switch starts. PySPH's GasDScheme starts alpha_i
#: at 0, below its floor, and lets it rise to the floor over its first tau
#: (``mpm.switch_start: zero``); the suite's smooth scenes start at the floor.
#: Run at Gresho's and Kelvin-Helmholtz's counts beside PySPH's two classes:
#: alpha >= 0.1 (the Morris-Monaghan switch from 0) ...
MPM_MM_GAUSSIAN_ZERO = Variant(
    "mpm_mm_gauss0", "mpm", "MPM, Morris–Monaghan switch from α = 0 (PySPH's start), "
    "Gaussian kernel at PySPH's h",
    ("mpm.switch=morris_monaghan", "mpm.switch_start=zero", *PYSPH_GAUSSIAN_2D),
    short="MPM, M–M from 0, Gaussian", drawn=False)
#: ... and alpha >= 1 (the same switch with a floor of 1 and room above it,
#: mpm.alpha = 2, since PySPH's source is not capped at its alpha_max).
MPM_A1_GAUSSIAN_ZERO = Variant(
    "mpm_a1_gauss0", "mpm", "MPM, switch from α = 0 to a floor of 1 (PySPH's α ≥ 1), "
    "Gaussian kernel at PySPH's h",
    ("mpm.switch=morris_monaghan", "mpm.alpha_min=1", "mpm.alpha=2", "mpm.switch_start=zero",
     *PYSPH_GAUSSIAN_2D),
    short="MPM, α ≥ 1 from 0, Gaussian", drawn=False)
#: ... and MPM as PySPH's hydrostatic box runs it (the square's, there):
#: no artificial viscosity and no conductivity (its alpha1 = alpha2 = 0, no
#: switch), its Gaussian at its h (kernel_factor 1.2, as for KH).
MPM_BOX = Variant(
    "mpm_box", "mpm", "MPM, α = 0 and α_u = 0, Gaussian kernel at PySPH's h",
    ("mpm.alpha=0", "mpm.alpha_u=0", *PYSPH_GAUSSIAN_2D),
    short="MPM, α = 0, Gaussian")
#: ... and the same integrated as PySPH integrates it (time.integrator: pec,
#: its gas-dynamics predictor-corrector, at the suite's own adaptive step):
#: what is left of the gap to PySPH's box once the integrator is PySPH's too.
MPM_BOX_PEC = Variant(
    "mpm_box_pec", "mpm", "MPM, α = 0 and α_u = 0, Gaussian kernel at PySPH's h, "
    "PySPH's predictor–corrector",
    (*MPM_BOX.overrides, "time.integrator=pec"),
    short="MPM, α = 0, Gaussian, PySPH's integrator")
VARIANT = {v.key: v for v in (*VARIANTS, MPM_NO_AV, MPM_GAUSSIAN, MPM_MM_GAUSSIAN,
                              MPM_MM_GAUSSIAN_ZERO, MPM_A1_GAUSSIAN_ZERO, MPM_BOX, MPM_BOX_PEC)}
#: The variant drawn for each scheme in a scene's figure.
DEFAULTS = ("mpm", "gsph", "psph")


@dataclass(frozen=True)
class Metric:
    """One number of a scene run's ``metrics`` and how a verdict reads it.

    ``judge``: ``smaller`` (an error: lower is more accurate) or ``closer``
    (nearer ``exact`` is more accurate: a metrics key holding the exact value,
    or a number).
    """

    key: str
    label: str
    judge: str = "smaller"
    exact: str | float | None = None


@dataclass(frozen=True)
class Anchor:
    """A PySPH 1.0b2 value quoted from docs/scenes.md (measured outside the
    project), compared with the suite's ``variants`` at ``n`` particles."""

    setting: str                # PySPH's scheme and setting, as measured
    variants: tuple[str, ...]   # the suite's variants it is compared with
    n: int                      # the particles.n that meets PySPH's resolution
    values: dict[str, float]    # metric key -> value (in the suite metric's units)
    quoted: str = ""            # how docs/scenes.md states it, where it differs
    #: The ``make peers`` run (its case/setting) that repeats this measurement
    #: here, if any: its scored values stand beside the quoted ones.
    peer: str = ""
    #: Where that run's setting is not the quoted one, what it is (the
    #: verdict lines name it, so the two numbers are not read as one setting's).
    peer_setting: str = ""


@dataclass(frozen=True)
class PeerRow:
    """A ``make peers`` run of PySPH's own example of the scene, shown as a
    row of the scene's table (scored by ``psph score``, not judged)."""

    run: str                    # case/setting under results/peers/pysph/
    label: str


@dataclass(frozen=True)
class Counterpart:
    """A ``make peers`` run of the suite's ``variants``' own scheme class that
    no quoted anchor stands for (PySPH's GSPH on KH, its WCSPH on
    Taylor-Green): the suite's runs at ``n`` are judged against its measured
    values of ``metrics``, as against an anchor's peer run, and nothing else."""

    peer: str                   # case/setting under results/peers/pysph/
    scheme: str                 # PySPH's scheme, as the verdict lines name it
    variants: tuple[str, ...]   # the suite's variants of its class
    n: int                      # the particles.n that meets its resolution
    metrics: tuple[str, ...]    # metric keys it is judged on


@dataclass(frozen=True)
class Scene:
    """One scene of the battery: everything its study needs, as data."""

    name: str                   # the study's name and extra table's (extra_scene_<name>)
    title: str
    config: str                 # the preset under configs/
    measured: str               # one short paragraph: what is measured, against what
    metrics: tuple[Metric, ...]
    default_n: int              # particles.n of the default build
    full_n: tuple[int, ...]     # further counts of the full build (the anchors')
    anchors: tuple[Anchor, ...] = ()
    #: Counts of the convergence ladder (the full build's), the metric it fits
    #: and PySPH's quoted ladder per setting (setting -> {n: value}).
    ladder: tuple[int, ...] = ()
    ladder_metric: str = ""
    ladder_anchors: dict[str, dict[int, float]] = field(default_factory=dict)
    #: Bars on the relative error of ``closer`` metrics, metric -> bar (issue
    #: #15's 3 % on Sedov's shock radius): the ladder's notes then give each
    #: scheme default's error at every count and the counts that meet it.
    ladder_bars: dict[str, float] = field(default_factory=dict)
    counts_note: str = ""       # how a count maps to the lattice, where not n = side²
    extra_variants: tuple[Variant, ...] = ()  # run beside VARIANTS in this scene only
    #: Where MPM's switches start (mpm.switch_start): ``max`` where a shock is
    #: there at t = 0 (Noh, Sedov), ``min`` in a smooth flow, as PySPH's own
    #: runs start theirs (its alpha1 particle property starts at 0 and relaxes
    #: up to its floor, so its "alpha >= 0.1" runs never see alpha = 1).
    switch_start: str = "max"
    peers: tuple[PeerRow, ...] = ()  # PySPH's example run by make peers
    counterparts: tuple[Counterpart, ...] = ()  # ... those judged without an anchor

    @property
    def variants(self) -> tuple[Variant, ...]:
        return (*VARIANTS, *self.extra_variants)

    @property
    def drawn_extras(self) -> tuple[Variant, ...]:
        """The extra variants the scene's figure draws beside the defaults."""
        return tuple(v for v in self.extra_variants if v.drawn)


@dataclass(frozen=True)
class SceneRun:
    """A run of a scene study: the scene, the variant and the particle count asked for."""

    scene: str
    variant: str
    n: int


def metrics_of(e: Entry) -> dict:
    return (e.summary or {}).get("metrics") or {}


def value_of(v) -> float | None:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def exact_of(m: Metric, metrics: dict) -> float | None:
    """The exact value a ``closer`` metric is judged against (None: none known)."""
    if isinstance(m.exact, str):
        return value_of(metrics.get(m.exact))
    return None if m.exact is None else float(m.exact)


def quoted_half_unit(anchor: float) -> float:
    """Half a unit in the last digit the anchor is quoted to (0.05 for 14.6,
    0.0005 for 0.037, 0.5 for a count of 48): PySPH's values are quoted, so
    any value within this of one is the same number at the precision given."""
    text = repr(float(anchor))
    if "e" in text or "E" in text:
        return 0.0  # not a typed decimal: no rounding assumed
    digits = text.partition(".")[2].rstrip("0")
    return 0.5 * 10.0 ** -len(digits)


def judge(m: Metric, value: float | None, anchor: float, exact: float | None) -> str:
    """One metric's verdict against an anchor: ``met`` (at least as accurate),
    ``tied`` (worse only by less than the anchor's quoted precision, so the two
    cannot be told apart), ``missed``, or ``no value``; "as accurate" is
    measured by ``m.judge``."""
    if value is None:
        return "no value"
    if m.judge == "smaller":
        better = value <= anchor
    elif exact is None:
        return "no value"
    else:
        better = abs(value - exact) <= abs(anchor - exact)
    if better:
        return "met"
    return "tied" if abs(value - anchor) < quoted_half_unit(anchor) else "missed"


#: How each verdict reads in the tables.
VERDICT_WORDS = {"met": "as accurate or more",
                 "tied": "the same at the anchor's quoted precision",
                 "missed": "less accurate"}


def verdict_text(m: Metric, value: float | None, anchor: float, exact: float | None,
                 setting: str) -> str:
    """``L1 v_φ 0.105 ≤ 0.118 (PySPH MPM (α ≥ 1)): as accurate or more`` and its like."""
    word = judge(m, value, anchor, exact)
    if word == "no value":
        return f"{m.label}: no value to compare with {setting}'s {extra_fmt(anchor)}"
    said = VERDICT_WORDS[word]
    if word == "tied":
        said += f" (±{extra_fmt(quoted_half_unit(anchor))})"
    rel = "≤" if word == "met" else ">"
    if m.judge == "smaller":
        return f"{m.label} {extra_fmt(value)} {rel} {extra_fmt(anchor)} ({setting}): {said}"
    return (f"{m.label} {extra_fmt(value)} is {extra_fmt(abs(value - exact))} from the exact "
            f"{extra_fmt(exact)}, {rel} {setting}'s {extra_fmt(abs(anchor - exact))} "
            f"({extra_fmt(anchor)}): {said}")


def lattice_label(n: int) -> str:
    s = int(round(math.sqrt(n)))
    return f"{s}²" if s * s == n else f"N = {n}"


def anchors_for(sc: Scene, variant: str, n: int | None) -> list[Anchor]:
    """The anchors that judge ``variant`` at the run's particle count ``n``."""
    return [a for a in sc.anchors if variant in a.variants and a.n == n]


def scene_specs(sc: Scene, g: Gathered) -> Iterator[RunSpec]:
    """The planned runs of scene ``sc`` (their ``side`` a :class:`SceneRun`), in plan order."""
    for spec in g.plan.runs:
        if isinstance(spec.side, SceneRun) and spec.side.scene == sc.name:
            yield spec

