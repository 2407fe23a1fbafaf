"""``harness fit``: any registered learner on a dataset directory."""

from __future__ import annotations

import json

import numpy as np
import pytest

from harness import demos as demos_io
from harness.cli import main
from harness.dataset import Demonstrations


@pytest.fixture(scope="module")
def grid_dir(tmp_path_factory, grid_paths):
    dataset = Demonstrations(
        (grid_paths["correct_1"], grid_paths["correct_2"], grid_paths["adversarial"]),
        np.array([False, False, True]),
        "gridworld",
        sources=("expert", "expert", "adversarial"),
    )
    return demos_io.save(dataset, tmp_path_factory.mktemp("fit") / "grid")


def fit_argv(grid_dir, *extra: str) -> list[str]:
    """``harness fit rment`` on the grid dataset with the paper's M = 2."""
    return ["fit", "rment", "--env", "gridworld", "--demos", str(grid_dir), "--opt", "M=2", *extra]


def test_json_report_has_weights_detection_and_return(grid_dir, capsys) -> None:
    assert main(fit_argv(grid_dir, "--eval-episodes", "2", "--json")) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["weights"] == [0.5, 0.5, 0.0]
    assert (report["precision"], report["recall"], report["auroc"]) == (1.0, 1.0, 1.0)
    assert report["episode_returns"] == [-8.0, -8.0] and report["mean_return"] == -8.0
    assert report["env_steps"] == 0 and report["fit_seconds"] > 0
    assert report["corrupted"] == [False, False, True]
    assert report["learner_options"]["M"] == 2
    assert report["diagnostics"]["M"] == 2.0 and len(report["diagnostics"]["scores"]) == 3


def test_table_report(grid_dir, capsys) -> None:
    assert main(fit_argv(grid_dir, "--eval-episodes", "0")) == 0
    out = capsys.readouterr().out
    assert "adversarial" in out and "0.0000" in out
    assert "detection   precision 1.000  recall 1.000  AUROC 1.000" in out
    assert "return" not in out


def test_any_learner_fits_and_unweighted_ones_report_no_detection(grid_dir, capsys) -> None:
    argv = [
        "fit",
        "bc",
        "--env",
        "gridworld",
        "--demos",
        str(grid_dir),
        "--opt",
        "n_batches=5",
        "--opt",
        "check_every=5",
        "--eval-episodes",
        "1",
        "--json",
    ]
    assert main(argv) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["weights"] is None and report["auroc"] is None
    assert len(report["episode_returns"]) == 1


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--opt", "M=9"], "harness fit: error: RM-ENT option M=9 exceeds the 3 demonstrations"),
        (
            ["--opt", "restart=2"],
            "harness fit: error: learner RMENT has no option 'restart'. Did you mean 'restarts'?",
        ),
        (["--opt", "M"], "harness fit: error: Option 'M' is not of the form KEY=VALUE."),
    ],
)
def test_usage_errors_exit_2_with_the_reason(grid_dir, capsys, extra, message) -> None:
    argv = ["fit", "rment", "--env", "gridworld", "--demos", str(grid_dir), *extra]
    assert main(argv) == 2
    assert message in capsys.readouterr().err


def test_unknown_learner_suggests_the_closest(grid_dir, capsys) -> None:
    assert main(["fit", "rmnet", "--env", "gridworld", "--demos", str(grid_dir)]) == 2
    assert "No learner named 'rmnet'. Did you mean 'rment'?" in capsys.readouterr().err
