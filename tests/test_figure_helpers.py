"""The shared figure helpers (psph_bench.figures): point labels on crowded
fronts stay off markers, lines and each other, and log ladders label both
halves of a decade."""

from __future__ import annotations

import numpy as np
from matplotlib.transforms import Bbox

from psph_bench import figures, scene_figures
from psph_bench.figures import plt


def _crowded():
    """Two descending fronts that cross, points close together, a ringed point:
    the trade-off figures' shape, where labels used to land on each other."""
    fig, ax = plt.subplots(figsize=(5, 4))
    x = np.array([0.04, 0.05, 0.1, 0.15, 0.3, 0.7, 1.5])
    ya = np.array([0.014, 0.0068, 0.005, 0.0037, 0.0023, 0.0014, 0.0009])
    yb = ya * np.array([1.0, 1.9, 1.3, 1.2, 1.7, 1.6, 1.5])
    tags = []
    for y, c in ((ya, "C0"), (yb, "C1")):
        ax.plot(x, y, marker="o", ms=6, color=c)
        tags += [figures.tag_point(ax, f"{100 * 2 ** k}", (xi, yi), c)
                 for k, (xi, yi) in enumerate(zip(x, y, strict=True))]
    ax.scatter(x[:3], ya[:3], s=140, facecolors="none", edgecolors="k")  # Pareto rings
    ax.step(x[:3], ya[:3], where="post", color="k", ls=":")
    ax.set_xscale("log")
    ax.set_yscale("log")
    return fig, ax, tags


def test_declutter_keeps_labels_off_markers_rings_and_each_other():
    fig, ax, tags = _crowded()
    figures.declutter(fig, tags)
    renderer = fig.canvas.get_renderer()
    marks, _lines = figures._obstacles(ax, fig)
    shown = [t.get_window_extent(renderer) for t in tags if t.get_visible()]
    # Most labels find a place (these fronts have room for nearly all of them)...
    assert len(shown) >= len(tags) - 2
    frame = ax.get_window_extent(renderer)
    for n, b in enumerate(shown):
        # ...inside the axes, on no marker or ring, and on no other label.
        assert frame.x0 <= b.x0 and b.x1 <= frame.x1 and frame.y0 <= b.y0 and b.y1 <= frame.y1
        assert not figures.overlaps(b, marks)
        assert not any(b.overlaps(o) for o in shown[n + 1:])
    plt.close(fig)


def test_obstacles_include_scatter_rings_and_the_staircase_corners():
    fig, ax, _ = _crowded()
    fig.canvas.draw()
    marks, lines = figures._obstacles(ax, fig)
    # 14 plotted markers and 3 rings; a ring (s = 140) is larger than a marker (ms 6).
    assert len(marks) == 17
    widths = marks[:, 2] - marks[:, 0]
    assert widths.max() > widths.min() + 2.0
    # The staircase's corner (x[1], y[0]) lies on a line piece: steps-post drawn as drawn.
    cx, cy = ax.transData.transform((0.05, 0.014))
    assert figures.overlaps(Bbox.from_extents(cx - 0.5, cy - 0.5, cx + 0.5, cy + 0.5), lines)
    plt.close(fig)


def test_a_label_with_no_free_place_is_hidden_not_stacked():
    fig, ax = plt.subplots(figsize=(1.2, 1.0))
    ax.plot([1.0], [1.0], marker="o")
    tags = [figures.tag_point(ax, "a long label", (1.0, 1.0), "k") for _ in range(4)]
    figures.declutter(fig, tags)
    assert sum(t.get_visible() for t in tags) < 4
    plt.close(fig)


def test_ladder_labels_a_tick_in_the_lower_half_of_a_decade_and_gives_slopes():
    # Values from 0.025 to 0.3: with 1, 2 and 5 per decade the axis below 0.05
    # had no label; 3 per decade adds 0.03.
    pts = {"MPM": ("mpm", {1024: 0.3, 4096: 0.1, 16384: 0.025})}
    fig = scene_figures.fig_ladder(pts, [1024, 4096, 16384], "t", "L1", slopes={"MPM": -1.21})
    fig.canvas.draw()
    ax = fig.axes[0]
    lo, hi = ax.get_ylim()
    labelled = [t.get_text() for t, v in zip(ax.get_yticklabels(), ax.get_yticks(), strict=True)
                if lo <= v <= hi and t.get_text()]
    assert "0.03" in labelled and "0.3" in labelled
    # The fitted slope is in the legend, with a true minus sign.
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["MPM, slope −1.21"]
    plt.close(fig)


def test_plain_log_ticks_label_a_narrow_axis_often_enough():
    # An axis from 0.12 to 0.33 (under half a decade): 0.15 and 0.25 labelled
    # beside 0.2 and 0.3, as plain numbers.
    fig, ax = plt.subplots()
    ax.loglog([1.0, 10.0], [0.12, 0.33])
    ax.set_ylim(0.12, 0.33)
    figures.plain_log_ticks(ax)
    fig.canvas.draw()
    lo, hi = ax.get_ylim()
    labels = {t.get_text() for t, v in zip(ax.yaxis.get_minorticklabels(),
                                           ax.yaxis.get_minorticklocs(), strict=True)
              if lo <= v <= hi}
    assert {"0.15", "0.2", "0.25", "0.3"} <= labels
    plt.close(fig)
