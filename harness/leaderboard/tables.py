"""Leaderboard tables in Markdown, for people to read.

Pure functions of a :class:`~harness.leaderboard.boards.Leaderboard`: the
same numbers always give the same text, rounded for reading (two decimals for
normalized scores). The same numbers for programs, unrounded to six decimals,
are :mod:`harness.leaderboard.records`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

from harness.leaderboard.across import AcrossScore, best_learner
from harness.leaderboard.boards import Board, Cell, Leaderboard, Level
from harness.leaderboard.stats import NAN_INTERVAL, SHARE_RANGE, Interval

#: Shown where a number is undefined or a learner did not run.
MISSING = "—"
NORMALIZATION = "(R - R_random) / (R_expert - R_random)"


# Formatting ----------------------------------------------------------------------------


def _undefined(value: float | None) -> bool:
    return value is None or math.isnan(value)


def fmt(value: float | None, digits: int = 2) -> str:
    """Format a number for Markdown; undefined numbers show as an em dash."""
    return MISSING if _undefined(value) else f"{value:.{digits}f}"


def fmt_return(value: float) -> str:
    """Format a raw return with four significant digits and no exponent (``-110.2``, ``0.9412``)."""
    if _undefined(value):
        return MISSING
    if value == 0:
        return "0"
    decimals = max(0, 3 - math.floor(math.log10(abs(value))))
    return f"{value:.{decimals}f}"


def fmt_interval(interval: Interval, digits: int = 2) -> str:
    """Format ``value [low, high]``."""
    if _undefined(interval.value):
        return MISSING
    return f"{interval.value:.{digits}f} [{interval.low:.{digits}f}, {interval.high:.{digits}f}]"


def fmt_share(level: Level) -> str:
    """Format a level as its share and counts, ``17% (2/12)``."""
    total = level.n_clean + level.n_corrupted
    return f"{100 * level.share:.0f}% ({level.n_corrupted}/{total})"


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    """Return a GitHub Markdown table; ``|`` in cells is escaped."""

    def line(cells: Sequence[str]) -> str:
        return "| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |"

    lines = [line(header), "|" + "|".join("---" for _ in header) + "|"]
    lines.extend(line(r) for r in rows)
    return "\n".join(lines) + "\n"


def board_slugs(boards: Sequence[Board]) -> list[str]:
    """Return the boards' file-name stems: ``env--corruption`` (``--Nclean`` if ambiguous)."""
    pairs = [(b.env, b.corruption) for b in boards]
    return [
        f"{b.env}--{b.corruption}" + (f"--{b.n_clean}clean" if pairs.count(pair) > 1 else "")
        for b, pair in zip(boards, pairs, strict=True)
    ]


def board_title(board: Board) -> str:
    """Return a board's title, ``mountaincar · action-flip (10 clean)``."""
    return f"{board.env} · {board.corruption} ({board.n_clean} clean)"


# Markdown ------------------------------------------------------------------------------


def _cell_text(cell: Cell | None) -> str:
    if cell is None:
        return MISSING
    count = f"N={cell.n}" + (f", {cell.failed} failed" if cell.failed else "")
    return f"{fmt_interval(cell.normalized)} {count}<br>R {fmt_return(cell.mean_return)}"


def returns_markdown(board: Board) -> str:
    """Return the board's main table: learners by robustness, corruption levels as columns."""
    start, stop = SHARE_RANGE
    header = ["learner", f"robustness ({start:g}-{stop:g})"] + [fmt_share(v) for v in board.levels]
    rows = [
        [f"`{label}`", fmt_interval(board.scores[label])]
        + [_cell_text(board.cells.get((label, level))) for level in board.levels]
        for label in board.learners
    ]
    return markdown_table(header, rows)


def value_markdown(board: Board) -> str:
    """Return the board's value from demonstrations: each learner's control, then score minus it.

    A row per learner with a control, in the order of the main table: its
    control cell, its robustness score minus the control IQM, and per level
    the cell's IQM minus the control IQM.
    """
    start, stop = SHARE_RANGE
    header = ["learner", "control", f"robustness − control ({start:g}-{stop:g})"] + [
        fmt_share(v) for v in board.levels
    ]
    rows = [
        [
            f"`{label}`",
            _control_text(board.controls[label]),
            fmt_interval(board.value_scores.get(label, NAN_INTERVAL)),
        ]
        + [fmt_interval(board.values.get((label, level), NAN_INTERVAL)) for level in board.levels]
        for label in board.learners
        if label in board.controls
    ]
    return markdown_table(header, rows)


def _control_text(cell: Cell) -> str:
    return f"{_cell_text(cell)}<br>{cell.level.n_corrupted} random, 0 clean"


def controls_markdown(leaderboard: Leaderboard) -> str:
    """Return every learner's control on every environment."""
    rows = [
        [
            c.env,
            f"`{c.cell.learner}`",
            fmt_interval(c.cell.normalized),
            str(c.cell.n) + (f" ({c.cell.failed} failed)" if c.cell.failed else ""),
            str(c.cell.level.n_corrupted),
            fmt_return(c.cell.mean_return),
        ]
        for c in leaderboard.controls
    ]
    header = ["env", "learner", "control IQM [95% CI]", "N", "random rollouts", "R"]
    return markdown_table(header, rows)


def detection_markdown(board: Board) -> str:
    """Return the detection metrics of the weighting learners, a row per learner and level."""
    rows = [
        [
            f"`{d.learner}`",
            fmt_share(d.level),
            str(d.n),
            fmt(d.precision),
            fmt(d.recall),
            fmt(d.auroc),
        ]
        for d in board.detection
    ]
    return markdown_table(["learner", "level", "N", "precision", "recall", "AUROC"], rows)


def improvement_markdown(boards: Sequence[Board]) -> str:
    """Return the probability of improvement of the reference learner over each other one."""
    rows = [
        [
            board.env,
            board.corruption,
            f"`{imp.learner}`",
            f"`{imp.baseline}`",
            fmt_interval(imp.probability),
            str(imp.levels),
        ]
        for board in boards
        for imp in board.improvements
    ]
    header = ["env", "corruption", "X", "Y (baseline)", "P(X > Y) [95% CI]", "levels"]
    return markdown_table(header, rows)


def cost_markdown(leaderboard: Leaderboard) -> str:
    """Return the fit time and environment steps of every learner on every environment."""
    rows = [
        [
            c.env,
            f"`{c.learner}`",
            str(c.runs),
            fmt(c.fit_seconds_mean, 1),
            fmt(c.fit_seconds_max, 1),
            fmt(c.cpu_seconds_mean, 1),
            fmt(c.env_steps_mean, 0),
            str(c.env_steps_max),
            MISSING if c.env_step_budget is None else str(c.env_step_budget),
        ]
        for c in leaderboard.costs
    ]
    header = [
        "env",
        "learner",
        "runs",
        "fit s (mean)",
        "fit s (max)",
        "job CPU s (mean)",
        "env steps (mean)",
        "env steps (max)",
        "budget",
    ]
    return markdown_table(header, rows)


def summary_markdown(leaderboard: Leaderboard, links: Sequence[str]) -> str:
    """Return the best learner per board, then every learner's robustness score.

    Args:
        leaderboard: The aggregated numbers.
        links: Relative path of each board's Markdown file, in board order.

    """
    labels = [info.label for info in leaderboard.learners]
    header = ["env", "corruption", "best", "robustness [95% CI]"] + [f"`{lb}`" for lb in labels]
    rows = []
    for board, link in zip(leaderboard.boards, links, strict=True):
        best = board.best
        scores = [
            (f"**{fmt(board.scores[lb].value)}**" if lb == best else fmt(board.scores[lb].value))
            if lb in board.scores
            else MISSING
            for lb in labels
        ]
        rows.append(
            [
                board.env,
                f"[{board.corruption}]({link})",
                MISSING if best is None else f"`{best}`",
                MISSING if best is None else fmt_interval(board.scores[best]),
            ]
            + scores
        )
    return markdown_table(header, rows)


def across_markdown(leaderboard: Leaderboard, measure: str = "score") -> str:
    """Return each learner's mean robustness per corruption and over all boards, with CIs.

    One row per group of :attr:`Leaderboard.across`; the best is bold: by value
    the highest, by score the one :func:`~harness.leaderboard.across.best_learner` names.

    Args:
        leaderboard: The aggregated numbers.
        measure: ``"score"`` (the mean robustness score) or ``"value"`` (the mean
            value from demonstrations: score minus control).

    """
    labels = [info.label for info in leaderboard.learners]
    groups: dict[tuple[str, int], dict[str, AcrossScore]] = {}
    for score in leaderboard.across:
        groups.setdefault((score.corruption, score.n_clean), {})[score.learner] = score
    several_n_clean = len({n for _, n in groups}) > 1
    controls = {(c.env, c.cell.learner): c.cell for c in leaderboard.controls}
    header = ["corruption", "boards", "best"] + [f"`{lb}`" for lb in labels]
    rows = []
    for (corruption, n_clean), scores in groups.items():
        measured = {lb: getattr(a, measure) for lb, a in scores.items()}
        defined = [lb for lb in labels if lb in measured and not _undefined(measured[lb].value)]
        if measure == "value":
            best = max(defined, key=lambda lb: measured[lb].value, default=None)
        else:
            best = best_learner([scores[lb] for lb in defined], controls)
        name = f"{corruption} ({n_clean} clean)" if several_n_clean else corruption
        cells = [
            MISSING
            if lb not in defined
            else f"**{fmt_interval(measured[lb])}**"
            if lb == best
            else fmt_interval(measured[lb])
            for lb in labels
        ]
        boards = next(iter(scores.values())).boards
        rows.append([name, str(boards), MISSING if best is None else f"`{best}`", *cells])
    return markdown_table(header, rows)
