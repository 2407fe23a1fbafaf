"""Return-vs-corruption plots: valid, deterministic PNG files."""

from __future__ import annotations

import io

from PIL import Image

from harness.leaderboard import plots
from harness.leaderboard.aggregate import aggregate
from harness.leaderboard.rows import parse_rows

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_same_board_gives_identical_png_bytes(suite_rows) -> None:
    board = aggregate(parse_rows(suite_rows, "t"), reference_learner="rment", reps=200).boards[0]
    colors = plots.learner_colors(["bc", "rment"])
    first = plots.board_png(board, colors)
    assert first == plots.board_png(board, colors)
    assert first.startswith(PNG_SIGNATURE)


def test_png_carries_no_software_version(suite_rows) -> None:
    board = aggregate(parse_rows(suite_rows, "t"), reference_learner="rment", reps=200).boards[0]
    png = plots.board_png(board, plots.learner_colors(["bc", "rment"]))
    assert b"Software" not in png and b"matplotlib" not in png.lower()
    image = Image.open(io.BytesIO(png))
    assert image.size == (900, 600)


def test_colors_follow_sorted_labels_not_input_order() -> None:
    assert plots.learner_colors(["rment", "bc"]) == plots.learner_colors(["bc", "rment"])
    colors = plots.learner_colors(["bc", "fem", "gtal", "rment"])
    assert len(set(colors.values())) == 4
