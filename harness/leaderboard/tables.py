"""Leaderboard tables as text: Markdown for people, CSV and JSON for programs.

Pure functions of a :class:`~harness.leaderboard.aggregate.Leaderboard`: the
same numbers always give the same text. Markdown rounds for reading (two
decimals for normalized scores); CSV and JSON keep six decimals of every
aggregated number, with an empty field (CSV) or ``null`` (JSON) where a number
is undefined.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable, Sequence
from typing import Any

from harness.leaderboard.across import AcrossScore
from harness.leaderboard.aggregate import (
    Board,
    Cell,
    Control,
    Leaderboard,
    Level,
    options_text,
)
from harness.leaderboard.stats import NAN_INTERVAL, SHARE_RANGE, Interval

#: Decimals kept in CSV and JSON.
DIGITS = 6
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


def number(value: float | int | None) -> float | int | None:
    """Round a number for CSV/JSON; ``None`` for undefined values."""
    if value is None:
        return None
    if isinstance(value, int):
        return value
    if math.isnan(value):
        return None
    return round(float(value), DIGITS)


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

    One row per group of :attr:`Leaderboard.across`; the best is bold.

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
    header = ["corruption", "boards", "best"] + [f"`{lb}`" for lb in labels]
    rows = []
    for (corruption, n_clean), scores in groups.items():
        measured = {lb: getattr(a, measure) for lb, a in scores.items()}
        defined = [lb for lb in labels if lb in measured and not _undefined(measured[lb].value)]
        best = max(defined, key=lambda lb: measured[lb].value, default=None)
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


# CSV and JSON --------------------------------------------------------------------------


def _csv(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow(["" if v is None else v for v in (number_or_text(v) for v in row)])
    return buffer.getvalue()


def number_or_text(value: Any) -> Any:
    """Round floats as :func:`number` does; leave other values alone."""
    return number(value) if isinstance(value, float) else value


def cells_records(leaderboard: Leaderboard) -> list[dict[str, Any]]:
    """Return a record per board, learner and level: IQM normalized return, raw return."""
    records = []
    for board in leaderboard.boards:
        for label in board.learners:
            for level in board.levels:
                cell = board.cells.get((label, level))
                if cell is None:
                    continue
                records.append(
                    {
                        "env": board.env,
                        "corruption": board.corruption,
                        "n_clean": level.n_clean,
                        "n_corrupted": level.n_corrupted,
                        "share": number(level.share),
                        "learner": label,
                        "n": cell.n,
                        "failed": cell.failed,
                        "iqm": number(cell.normalized.value),
                        "ci_low": number(cell.normalized.low),
                        "ci_high": number(cell.normalized.high),
                        "mean_return": number(cell.mean_return),
                        "seeds": list(cell.seeds),
                    }
                )
    return records


def scores_records(leaderboard: Leaderboard) -> list[dict[str, Any]]:
    """Return a record per board and learner: rank, robustness score and its interval."""
    return [
        {
            "env": board.env,
            "corruption": board.corruption,
            "n_clean": board.n_clean,
            "rank": rank,
            "learner": label,
            "robustness": number(board.scores[label].value),
            "ci_low": number(board.scores[label].low),
            "ci_high": number(board.scores[label].high),
        }
        for board in leaderboard.boards
        for rank, label in enumerate(board.learners, start=1)
    ]


def detection_records(leaderboard: Leaderboard) -> list[dict[str, Any]]:
    """Return a record per board, weighting learner and level."""
    return [
        {
            "env": board.env,
            "corruption": board.corruption,
            "n_clean": d.level.n_clean,
            "n_corrupted": d.level.n_corrupted,
            "share": number(d.level.share),
            "learner": d.learner,
            "n": d.n,
            "precision": number(d.precision),
            "recall": number(d.recall),
            "auroc": number(d.auroc),
        }
        for board in leaderboard.boards
        for d in board.detection
    ]


def improvement_records(leaderboard: Leaderboard) -> list[dict[str, Any]]:
    """Return a record per board and (reference learner, baseline) pair."""
    return [
        {
            "env": board.env,
            "corruption": board.corruption,
            "n_clean": board.n_clean,
            "learner": imp.learner,
            "baseline": imp.baseline,
            "probability": number(imp.probability.value),
            "ci_low": number(imp.probability.low),
            "ci_high": number(imp.probability.high),
            "levels": imp.levels,
        }
        for board in leaderboard.boards
        for imp in board.improvements
    ]


def cost_records(leaderboard: Leaderboard) -> list[dict[str, Any]]:
    """Return a record per environment and learner."""
    return [
        {
            "env": c.env,
            "learner": c.learner,
            "runs": c.runs,
            "fit_seconds_mean": number(c.fit_seconds_mean),
            "fit_seconds_max": number(c.fit_seconds_max),
            "cpu_seconds_mean": number(c.cpu_seconds_mean),
            "env_steps_mean": number(c.env_steps_mean),
            "env_steps_max": c.env_steps_max,
            "env_step_budget": c.env_step_budget,
        }
        for c in leaderboard.costs
    ]


def control_records(leaderboard: Leaderboard) -> list[dict[str, Any]]:
    """Return a record per environment and learner: its control's IQM normalized return."""
    return [_control_record(c) for c in leaderboard.controls]


def _control_record(control: Control) -> dict[str, Any]:
    cell = control.cell
    return {
        "env": control.env,
        "learner": cell.learner,
        "n_clean": cell.level.n_clean,
        "n_corrupted": cell.level.n_corrupted,
        "n": cell.n,
        "failed": cell.failed,
        "iqm": number(cell.normalized.value),
        "ci_low": number(cell.normalized.low),
        "ci_high": number(cell.normalized.high),
        "mean_return": number(cell.mean_return),
        "seeds": list(cell.seeds),
    }


def value_records(leaderboard: Leaderboard) -> list[dict[str, Any]]:
    """Return the value from demonstrations per board and learner, then per level.

    ``measure`` is ``"robustness"`` for the robustness score minus the control
    IQM (its ``n_corrupted`` and ``share`` are empty) and ``"cell"`` for a
    cell's IQM minus the control IQM.
    """
    records = []
    for board in leaderboard.boards:
        for label in board.learners:
            if label not in board.controls:
                continue
            entries = [(None, board.value_scores.get(label, NAN_INTERVAL))] + [
                (level, board.values[(label, level)])
                for level in board.levels
                if (label, level) in board.values
            ]
            for level, value in entries:
                records.append(
                    {
                        "env": board.env,
                        "corruption": board.corruption,
                        "n_clean": board.n_clean,
                        "n_corrupted": None if level is None else level.n_corrupted,
                        "share": None if level is None else number(level.share),
                        "learner": label,
                        "measure": "robustness" if level is None else "cell",
                        "value": number(value.value),
                        "ci_low": number(value.low),
                        "ci_high": number(value.high),
                    }
                )
    return records


def across_records(leaderboard: Leaderboard) -> list[dict[str, Any]]:
    """Return a record per group and learner: the mean robustness score and its interval."""
    return [
        {
            "corruption": a.corruption,
            "n_clean": a.n_clean,
            "learner": a.learner,
            "boards": a.boards,
            "envs": list(a.envs),
            "robustness": number(a.score.value),
            "ci_low": number(a.score.low),
            "ci_high": number(a.score.high),
            "value": number(a.value.value),
            "value_ci_low": number(a.value.low),
            "value_ci_high": number(a.value.high),
        }
        for a in leaderboard.across
    ]


def records_csv(records: Sequence[dict[str, Any]], header: Sequence[str]) -> str:
    """Return records as CSV with the given columns; lists become JSON text."""
    rows = [[json.dumps(r[k]) if isinstance(r[k], list) else r[k] for k in header] for r in records]
    return _csv(header, rows)


#: The CSV files of a leaderboard: file name -> (records function, columns).
CSV_FILES = {
    "cells.csv": (
        cells_records,
        (
            "env",
            "corruption",
            "n_clean",
            "n_corrupted",
            "share",
            "learner",
            "n",
            "failed",
            "iqm",
            "ci_low",
            "ci_high",
            "mean_return",
            "seeds",
        ),
    ),
    "scores.csv": (
        scores_records,
        ("env", "corruption", "n_clean", "rank", "learner", "robustness", "ci_low", "ci_high"),
    ),
    "detection.csv": (
        detection_records,
        (
            "env",
            "corruption",
            "n_clean",
            "n_corrupted",
            "share",
            "learner",
            "n",
            "precision",
            "recall",
            "auroc",
        ),
    ),
    "improvement.csv": (
        improvement_records,
        (
            "env",
            "corruption",
            "n_clean",
            "learner",
            "baseline",
            "probability",
            "ci_low",
            "ci_high",
            "levels",
        ),
    ),
    "cost.csv": (
        cost_records,
        (
            "env",
            "learner",
            "runs",
            "fit_seconds_mean",
            "fit_seconds_max",
            "cpu_seconds_mean",
            "env_steps_mean",
            "env_steps_max",
            "env_step_budget",
        ),
    ),
}


#: The CSV files of a leaderboard whose rows have controls (absent otherwise).
CONTROL_CSV_FILES = {
    "controls.csv": (
        control_records,
        (
            "env",
            "learner",
            "n_clean",
            "n_corrupted",
            "n",
            "failed",
            "iqm",
            "ci_low",
            "ci_high",
            "mean_return",
            "seeds",
        ),
    ),
    "value.csv": (
        value_records,
        (
            "env",
            "corruption",
            "n_clean",
            "n_corrupted",
            "share",
            "learner",
            "measure",
            "value",
            "ci_low",
            "ci_high",
        ),
    ),
}


#: The CSV file of a leaderboard with scores across environments (absent otherwise).
ACROSS_CSV_FILES = {
    "across.csv": (
        across_records,
        (
            "corruption",
            "n_clean",
            "learner",
            "boards",
            "envs",
            "robustness",
            "ci_low",
            "ci_high",
            "value",
            "value_ci_low",
            "value_ci_high",
        ),
    ),
}


def csv_files(leaderboard: Leaderboard) -> dict[str, tuple[Any, tuple[str, ...]]]:
    """Return the CSV files this leaderboard has: :data:`CSV_FILES`, then the optional ones."""
    return {
        **CSV_FILES,
        **(ACROSS_CSV_FILES if leaderboard.across else {}),
        **(CONTROL_CSV_FILES if leaderboard.controls else {}),
    }


def leaderboard_json(leaderboard: Leaderboard) -> str:
    """Return every aggregated number and the provenance facts as one JSON document."""
    document = {
        "suite": leaderboard.suite,
        "runs": leaderboard.runs,
        "failed": leaderboard.failed,
        "seeds": list(leaderboard.seeds),
        "eval_episodes": list(leaderboard.eval_episodes),
        "normalization": NORMALIZATION,
        "robustness_range": list(SHARE_RANGE),
        "references": [
            {"env": r.env, "random": number(r.random), "expert": number(r.expert)}
            for r in leaderboard.references
        ],
        "learners": [
            {
                "label": info.label,
                "learner": info.learner,
                "options": json.loads(options_text(info.options)),
                "distribution": info.distribution,
                "version": info.version,
            }
            for info in leaderboard.learners
        ],
        "versions": {k: list(v) for k, v in leaderboard.versions.items()},
        "harness_versions": list(leaderboard.harness_versions),
        "boards": [
            {
                "env": board.env,
                "corruption": board.corruption,
                "corruption_options": json.loads(options_text(board.corruption_options)),
                "n_clean": board.n_clean,
                "levels": [
                    {
                        "n_clean": v.n_clean,
                        "n_corrupted": v.n_corrupted,
                        "share": number(v.share),
                    }
                    for v in board.levels
                ],
                "ranking": list(board.learners),
            }
            for board in leaderboard.boards
        ],
        **{
            name[: -len(".csv")]: records(leaderboard)
            for name, (records, _) in csv_files(leaderboard).items()
        },
    }
    return json.dumps(document, indent=2, sort_keys=True, allow_nan=False) + "\n"
