"""Return-vs-corruption plots of a leaderboard, as deterministic PNG bytes.

One figure per board: the IQM normalized return of each learner against the
share of corrupted demonstrations, a line with a 95% confidence band per
learner, the expert (1) and random (0) levels marked, and, where the rows
have them, each learner's information-free control as a dash-dotted line in
its color. Rendering uses matplotlib's Agg renderer (a bare
:class:`~matplotlib.figure.Figure`, never pyplot, so no display or global
figure state is involved) with the ``Software`` PNG key removed, so the same
numbers give byte-identical files (PNG output has no timestamp otherwise).
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence

import matplotlib
from matplotlib.figure import Figure

from harness.leaderboard.boards import Board
from harness.leaderboard.stats import SHARE_RANGE
from harness.leaderboard.tables import board_title

#: Figure size in inches and resolution: 900 x 600 pixels.
FIGSIZE = (7.5, 5.0)
DPI = 120
#: PNG text chunks: matplotlib would otherwise write its version into every file.
PNG_METADATA = {"Software": None}


def learner_colors(labels: Sequence[str]) -> dict[str, tuple[float, float, float, float]]:
    """Return a fixed color per learner label, so a learner looks the same in every plot."""
    palette = matplotlib.colormaps["tab10"]
    return {label: palette(i % palette.N) for i, label in enumerate(sorted(labels))}


def board_figure(board: Board, colors: dict[str, tuple[float, float, float, float]]) -> Figure:
    """Draw one board's normalized return against corruption share.

    Args:
        board: The board.
        colors: Color of every learner label (see :func:`learner_colors`).

    """
    # Constrained layout makes room for the legend outside the axes.
    figure = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    axes = figure.add_subplot()
    shares = [level.share for level in board.levels]
    axes.axhline(1.0, color="0.35", linestyle="--", linewidth=1.0)
    axes.axhline(0.0, color="0.35", linestyle=":", linewidth=1.0)
    lows, highs = [0.0], [1.0]
    drawn = False
    for label in board.learners:
        cells = [board.cells.get((label, level)) for level in board.levels]
        points = [
            (share, cell.normalized)
            for share, cell in zip(shares, cells, strict=True)
            if cell is not None and not math.isnan(cell.normalized.value)
        ]
        if not points:
            continue
        x = [share for share, _ in points]
        color = colors[label]
        axes.plot(
            x, [iv.value for _, iv in points], marker="o", color=color, label=label, linewidth=1.6
        )
        low, high = [iv.low for _, iv in points], [iv.high for _, iv in points]
        axes.fill_between(x, low, high, color=color, alpha=0.18, linewidth=0)
        lows.append(min(low))
        highs.append(max(high))
        drawn = True
        control = board.controls.get(label)
        if control is not None and not math.isnan(control.normalized.value):
            # The learner's score without information: what the curve must stay above.
            axes.axhline(control.normalized.value, color=color, linestyle="-.", linewidth=1.2)
            lows.append(control.normalized.value)
            highs.append(control.normalized.value)
    right = max(shares, default=0.0)
    if right > SHARE_RANGE[1]:
        # Mark where the robustness score stops integrating.
        axes.axvline(SHARE_RANGE[1], color="0.75", linewidth=0.8, zorder=0)
    right = right if right > 0 else SHARE_RANGE[1]
    axes.set_xlim(-0.02 * right, 1.02 * right)
    span = max(highs) - min(lows)
    axes.set_ylim(min(lows) - 0.06 * span, max(highs) + 0.06 * span)
    # Name the reference levels just outside the right edge, clear of the data.
    transform = axes.get_yaxis_transform()
    for level, name in ((1.0, "expert"), (0.0, "random")):
        axes.text(1.01, level, name, transform=transform, ha="left", va="center", color="0.35")
    axes.set_xlabel("share of corrupted demonstrations")
    axes.set_ylabel("normalized return (IQM over seeds, 95% CI)")
    axes.set_title(board_title(board))
    axes.grid(True, color="0.92", linewidth=0.8)
    axes.set_axisbelow(True)
    if drawn:
        axes.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False)
    return figure


def figure_png(figure: Figure) -> bytes:
    """Render a figure to PNG bytes without metadata that varies between runs."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", metadata=PNG_METADATA)
    return buffer.getvalue()


def board_png(board: Board, colors: dict[str, tuple[float, float, float, float]]) -> bytes:
    """Return the PNG of one board's plot."""
    return figure_png(board_figure(board, colors))
