"""A suite's leaderboard directory: README, tables, plots and data, from result rows.

:func:`render` is a pure function from raw rows to the files of the directory,
as bytes; :func:`harness.leaderboard.output.write` puts them on disk. The
directory holds the rows it was made from (``rows.csv``), so ``harness
leaderboard --rows rows.csv --out .`` run inside it regenerates every file
byte for byte.

Layout::

    README.md          summary, setup (normalization, budgets, versions), links
    boards/*.md        per environment and corruption: returns, value from demonstrations
                       (with controls), detection, improvement
    plots/*.png        per environment and corruption: normalized return vs share
    detection.md       detection metrics of the learners that weight demonstrations
    improvement.md     probability of improvement of RM-ENT over each baseline
    cost.md            fit seconds and environment steps
    cells.csv  scores.csv  detection.csv  improvement.csv  cost.csv  leaderboard.json
    controls.csv  value.csv        only when the rows have information-free controls
    rows.csv           the raw rows
    .harness-leaderboard          marker: the files this directory's leaderboard wrote
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from harness.leaderboard import plots, records, tables
from harness.leaderboard.aggregate import aggregate, options_text
from harness.leaderboard.boards import Board, Leaderboard
from harness.leaderboard.output import MARKER_FILE, marker
from harness.leaderboard.rows import parse_rows
from harness.leaderboard.stats import DEFAULT_REPS, SHARE_RANGE
from harness.sweep.row import rows_csv

ROWS_FILE = "rows.csv"

_STATISTICS = (
    "Cells show the interquartile mean (IQM) over seeds of the normalized return "
    "with its 95% stratified-bootstrap confidence interval (rliable's method: "
    f"{DEFAULT_REPS:,} resamples of the seeds within each level, percentile interval) and N, "
    "the number of seeds; R is the raw mean return over those seeds."
)
_ROBUSTNESS = (
    "Robustness is the area under the IQM normalized-return curve over corruption shares "
    f"{SHARE_RANGE[0]:g} to {SHARE_RANGE[1]:g}, divided by the width of that range: "
    "1 = the expert's return at every share, 0 = the random policy's. The curve joins the "
    f"measured shares by straight lines and is cut at {SHARE_RANGE[1]:g} by interpolating "
    "between its neighbours; a learner without a level at share 0 and one at or beyond "
    f"{SHARE_RANGE[1]:g} has no score (—). Its interval resamples seeds within every level. "
    "Rows are ranked by it."
)
_ACROSS = (
    "Each learner's robustness score averaged over the environments a corruption was run "
    "in (each environment weighs the same), and over every board (`all`). The interval "
    "resamples the seeds within every environment and level; a learner without a score on "
    "every board of a row has none there (—). The best mean is bold."
)
_IMPROVEMENT = (
    "P(X > Y) is rliable's probability of improvement: per level, the chance that a random "
    "seed of X has a higher normalized return than a random seed of Y (ties count half), "
    "averaged over the levels both ran; the interval resamples X's and Y's seeds "
    "independently within each level. 0.5 means no difference."
)


_VALUE = (
    "The control is the learner fitted on random-policy rollouts alone (no clean "
    "demonstration), IQM over its seeds with the 95% interval and N. The other columns are "
    "the value from demonstrations: the learner's robustness score, and its IQM in each cell "
    "of the table above, minus its control IQM on this environment; the interval resamples "
    "the cell's seeds and the control's seeds independently. The plot marks each control "
    "with a dash-dotted line in the learner's color."
)


_BEST_WITH_CONTROLS = (
    "With controls, the best is the learner whose score most exceeds what the task gives "
    "away to it: its score minus its control IQM on the environment, or minus 0 (the random "
    "policy) where the control is below that, so a learner that scores as well fitted on "
    "random rollouts alone is not named best for it. The across-environment table takes "
    "the same difference with the mean of the learner's controls."
)


def _control_text(leaderboard: Leaderboard) -> str:
    counts = sorted({c.cell.level.n_corrupted for c in leaderboard.controls})
    rollouts = " or ".join(str(n) for n in counts)
    return (
        f"Each learner's control is the same learner fitted, per environment and seed, on "
        f"{rollouts} rollouts of the uniformly random policy and no clean demonstration, "
        "demonstrations that carry no information about the task, so what it scores there "
        "the task itself gives away (an episode that ends at the goal rewards a learner that "
        "merely ends it sooner). The value from demonstrations is a score minus the learner's "
        "own control IQM on that environment, the part of the score the demonstrations "
        "earned; each board shows it beside its returns."
    )


def _link(text: str, target: str) -> str:
    return f"[{text}]({target})"


def _regenerate_command(flags: str) -> str:
    return f"harness leaderboard --rows {ROWS_FILE}{flags} --out ."


def _board_markdown(board: Board, slug: str, reference: str) -> str:
    parts = [
        f"# {tables.board_title(board)}",
        "",
        f"Corruption options: `{options_text(board.corruption_options)}`. "
        f"{_STATISTICS} {_ROBUSTNESS}",
        "",
        tables.returns_markdown(board),
        f"![{tables.board_title(board)}](../plots/{slug}.png)",
        "",
    ]
    if board.controls:
        parts += ["## Value from demonstrations", "", _VALUE, "", tables.value_markdown(board)]
    if board.detection:
        parts += ["## Detection", "", tables.detection_markdown(board)]
    if board.improvements:
        parts += [
            f"## Probability of improvement of `{reference}`",
            "",
            _IMPROVEMENT,
            "",
            tables.improvement_markdown([board]),
        ]
    return "\n".join(parts)


def _setup_markdown(leaderboard: Leaderboard) -> str:
    levels = sorted({(v.n_clean, v.n_corrupted) for b in leaderboard.boards for v in b.levels})
    n_clean = sorted({c for c, _ in levels})
    n_corrupted = sorted({k for _, k in levels})
    known = {r.env: r for r in leaderboard.references}
    references = tables.markdown_table(
        ["env", "R_random (0)", "R_expert (1)"],
        [
            [env, tables.fmt_return(known[env].random), tables.fmt_return(known[env].expert)]
            if env in known
            else [env, tables.MISSING, f"{tables.MISSING} (the rows carry raw returns only)"]
            for env in sorted({b.env for b in leaderboard.boards})
        ],
    )
    learners = tables.markdown_table(
        ["label", "learner", "distribution", "options"],
        [
            [
                f"`{i.label}`",
                i.learner,
                f"{i.distribution} {', '.join(i.versions)}".strip() or tables.MISSING,
                f"`{options_text(i.options)}`",
            ]
            for i in leaderboard.learners
        ],
    )
    budgets = sorted(
        {(c.env, c.env_step_budget) for c in leaderboard.costs if c.env_step_budget is not None}
    )
    budget_text = (
        ", ".join(f"{env} {budget:,}" for env, budget in budgets) if budgets else "not recorded"
    )
    episodes = ", ".join(str(e) for e in leaderboard.eval_episodes) or "not recorded"
    versions = tables.markdown_table(
        ["package", "version"],
        [[package, ", ".join(v)] for package, v in leaderboard.versions.items()],
    )
    return "\n".join(
        [
            "## Setup",
            "",
            f"- Demonstrations per job: {', '.join(map(str, n_clean))} clean plus "
            f"{', '.join(map(str, n_corrupted))} corrupted (the levels).",
            f"- Seeds: {', '.join(map(str, leaderboard.seeds))}; "
            f"evaluation episodes per job: {episodes}.",
            f"- Environment-step budget of interactive learners: {budget_text} "
            "(steps actually used: [cost.md](cost.md)).",
            f"- Rows: {leaderboard.runs}, of which {leaderboard.failed} failed.",
            *(
                [
                    f"- Controls: {len(leaderboard.controls)} learner-environment pairs, each "
                    "fitted on random rollouts alone ([controls.csv](controls.csv))."
                ]
                if leaderboard.controls
                else []
            ),
            "",
            f"Normalized return = {tables.NORMALIZATION}, with the reference returns the "
            "rows were scored with (recovered from their raw and normalized returns):",
            "",
            references,
            "Learners:",
            "",
            learners,
            "Package versions recorded in the rows:",
            "",
            versions,
        ]
    )


def _incomplete_paragraph(suite: str, missing_jobs: Mapping[str, int]) -> list[str]:
    if not missing_jobs:
        return []
    counts = ", ".join(f"`{label}` {n}" for label, n in missing_jobs.items())
    return [
        f"**Incomplete.** The shipped suite `{suite}` has {sum(missing_jobs.values())} jobs "
        f"without a row here ({counts}); learners without rows are not on these boards, and "
        f"a board's best is the best of those present. `harness run --suite {suite} --store "
        "STORE` runs the missing jobs into a store that holds these rows.",
        "",
    ]


def _readme(
    leaderboard: Leaderboard,
    slugs: list[str],
    reference: str,
    flags: str,
    missing_jobs: Mapping[str, int],
) -> str:
    from harness.sweep.suites import list_suites

    suite = leaderboard.suite
    board_links = [f"boards/{slug}.md" for slug in slugs]
    bench = (
        f"`harness bench --suite {suite}`"
        if suite in list_suites()
        else f'`harness bench --suite SUITE.toml` (the suite file with `name = "{suite}"`)'
    )
    lines = [
        f"# Leaderboard: suite `{suite}`",
        "",
        f"Made from the {leaderboard.runs} result rows in {_link(ROWS_FILE, ROWS_FILE)}: "
        f"{bench} runs the suite into a results store and writes "
        f"this directory (`harness leaderboard --store STORE --suite {suite} --out DIR` "
        "does the second step for any store). "
        f"Inside this directory, `{_regenerate_command(flags)}` "
        "regenerates every file byte for byte from the rows.",
        "",
        *_incomplete_paragraph(suite, missing_jobs),
        "## Summary",
        "",
        f"Best learner per environment and corruption by robustness score. {_ROBUSTNESS}"
        + (f" {_BEST_WITH_CONTROLS}" if leaderboard.controls else ""),
        "",
        tables.summary_markdown(leaderboard, board_links),
    ]
    if leaderboard.across:
        lines += [
            "## Across environments",
            "",
            _ACROSS,
            "",
            tables.across_markdown(leaderboard),
        ]
        if any(not math.isnan(a.value.value) for a in leaderboard.across):
            lines += [
                "Value from demonstrations across environments: each mean above minus the mean "
                "of the learner's own control IQMs on the same boards (interval: the runs of "
                "every level and of the controls resampled).",
                "",
                tables.across_markdown(leaderboard, "value"),
            ]
    if leaderboard.controls:
        lines += [
            "## Information-free controls",
            "",
            _control_text(leaderboard),
            "",
            tables.controls_markdown(leaderboard),
        ]
    lines += [
        "## Tables and plots",
        "",
    ]
    for board, slug, link in zip(leaderboard.boards, slugs, board_links, strict=True):
        lines.append(
            f"- {_link(tables.board_title(board), link)} · {_link('plot', f'plots/{slug}.png')}"
        )
    lines += [
        f"- {_link('Detection of corrupted demonstrations', 'detection.md')}",
        f"- {_link(f'Probability of improvement of {reference}', 'improvement.md')}",
        f"- {_link('Cost: fit seconds and environment steps', 'cost.md')}",
    ]
    data = [*records.csv_files(leaderboard), "leaderboard.json", ROWS_FILE]
    lines += [
        "- Data: " + ", ".join(_link(name, name) for name in data),
        "",
        _setup_markdown(leaderboard),
    ]
    return "\n".join(lines)


def _section(title: str, intro: str, body: str) -> str:
    return f"# {title}\n\n{intro}\n\n{body}"


def render(
    rows: Iterable[Mapping[str, Any]],
    *,
    source: str = ROWS_FILE,
    reference_learner: str,
    reference_is_default: bool = True,
    missing_jobs: Mapping[str, int] | None = None,
) -> dict[str, bytes]:
    """Return every file of a leaderboard directory by relative path.

    Args:
        rows: Raw result rows of one suite (CSV strings or store values).
        source: Where the rows come from, for error messages.
        reference_learner: Registry name of the learner compared with the others.
        reference_is_default: Whether it is the suite's own reference; if not, the
            README's regeneration command names it (``--reference``).
        missing_jobs: Jobs of the shipped suite without a row, by label; the
            README then says the board is incomplete.

    """
    rows = list(rows)
    leaderboard = aggregate(parse_rows(rows, source), reference_learner=reference_learner)
    slugs = tables.board_slugs(leaderboard.boards)
    colors = plots.learner_colors([info.label for info in leaderboard.learners])
    files: dict[str, str | bytes] = {
        "README.md": _readme(
            leaderboard,
            slugs,
            reference_learner,
            "" if reference_is_default else f" --reference {reference_learner}",
            missing_jobs or {},
        ),
        ROWS_FILE: rows_csv(rows),
        "leaderboard.json": records.leaderboard_json(leaderboard),
    }
    for board, slug in zip(leaderboard.boards, slugs, strict=True):
        files[f"boards/{slug}.md"] = _board_markdown(board, slug, reference_learner)
        files[f"plots/{slug}.png"] = plots.board_png(board, colors)
    detecting = [b for b in leaderboard.boards if b.detection]
    files["detection.md"] = _section(
        "Detection of corrupted demonstrations",
        "For learners that weight demonstrations: a demonstration counts as dropped when its "
        "weight is at most 1e-6. Precision = share of dropped demonstrations that are "
        "corrupted, recall = share of corrupted ones dropped, AUROC = probability that a "
        "corrupted demonstration has a lower weight than a clean one (ties half). Each is "
        "the mean over the N seeds where it is defined (— where it never is).",
        "\n".join(
            f"## {tables.board_title(b)}\n\n{tables.detection_markdown(b)}" for b in detecting
        )
        or "No learner in these rows weights demonstrations.\n",
    )
    files["improvement.md"] = _section(
        f"Probability of improvement of `{reference_learner}`",
        _IMPROVEMENT,
        tables.improvement_markdown(leaderboard.boards)
        if any(b.improvements for b in leaderboard.boards)
        else f"No rows of `{reference_learner}` beside another learner.\n",
    )
    files["cost.md"] = _section(
        "Cost",
        "Wall time of the fit (seconds, on the machine that ran the rows; it grows when "
        "other processes share the cores), CPU time of the whole job (demonstrations, fit "
        "and evaluation, in the job's process; it does not) and environment steps the "
        "learner took while fitting (0 for learners that only read demonstrations), over "
        "the successful runs of every level and corruption.",
        tables.cost_markdown(leaderboard),
    )
    for name, (make_records, header) in records.csv_files(leaderboard).items():
        files[name] = records.records_csv(make_records(leaderboard), header)
    files[MARKER_FILE] = marker(sorted(files))
    return {
        path: content if isinstance(content, bytes) else content.encode("utf-8")
        for path, content in sorted(files.items())
    }
