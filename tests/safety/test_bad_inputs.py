"""Bad input is refused at the edge, in one line with exit code 2; tracebacks only with --debug."""

from __future__ import annotations

import re

import pytest

from harness.cli import main
from harness.options import OptionError, build_options
from harness.registry import UnknownNameError
from harness.sweep.spec import SpecError, spec_from_mapping


def _one_line_error(capsys, prefix: str) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    last = err.rstrip("\n").splitlines()[-1]
    assert last.startswith(prefix), err
    return last


@pytest.mark.parametrize(
    ("option", "message"),
    [
        ("l2=nan", "learner RMENT option 'l2' must be a finite number, got nan."),
        ("l2=inf", "learner RMENT option 'l2' must be a finite number, got inf."),
        ("features=1", "learner RMENT option 'features' takes a FeatureMap object, which can be"),
        ("restarts=true", "learner RMENT option 'restarts' expects int, got 'true'."),
    ],
)
def test_fit_refuses_bad_options(grid_dir, capsys, option, message) -> None:
    argv = ["fit", "rment", "--env", "gridworld", "--demos", str(grid_dir), "--opt", option]
    assert main(argv) == 2
    _one_line_error(capsys, f"harness fit: error: {message}")


def test_suite_values_are_checked_like_flags() -> None:
    from harness import plugins

    options = plugins.learners.load("rment").Options
    with pytest.raises(OptionError, match=re.escape("option 'l2' must be a finite number")):
        build_options(options, {"l2": float("nan")}, owner="learner 'rment'")
    with pytest.raises(OptionError, match=re.escape("option 'restarts' expects int, got True.")):
        build_options(options, {"restarts": True}, owner="learner 'rment'")
    suite = {"name": "s", "envs": ["gridworld"], "learners": {"r": {"learner": "rment"}}}
    suite["learners"]["r"]["l2"] = float("inf")
    with pytest.raises(SpecError, match=re.escape("option 'l2' must be a finite number, got inf")):
        spec_from_mapping(suite).jobs()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["corrupt", "d", "--corruption", "action-flip", "--count", "100000000"],
         "argument --count: must be 1 to 10,000, got 100000000."),
        (["demos", "gridworld", "--n", "0"], "argument --n: must be 1 to 10,000, got 0."),
        (["run", "--envs", "gridworld", "--learners", "bc", "--workers", "0"],
         "argument --workers: must be at least 1, got 0."),
        (["run", "--envs", "gridworld", "--learners", "bc", "--job-timeout", "0"],
         "argument --job-timeout: must be a finite number of seconds above 0, got 0."),
        (["run", "--envs", "gridworld", "--learners", "bc", "--job-timeout", "nan"],
         "argument --job-timeout: must be a finite number of seconds above 0, got nan."),
        (["bench", "--workers", "-1"], "argument --workers: must be at least 1, got -1."),
    ],
)  # fmt: skip
def test_flags_out_of_range_are_refused_by_argparse(argv, message, capsys) -> None:
    full = [*argv, "--seed", "0", "--out", "x"] if argv[0] in ("corrupt", "demos") else argv
    with pytest.raises(SystemExit) as exit_info:
        main(full)
    assert exit_info.value.code == 2
    assert capsys.readouterr().err.splitlines()[-1].endswith(message)


def test_unknown_env_is_one_line_with_exit_2_and_a_traceback_with_debug(tmp_path, capsys) -> None:
    argv = ["demos", "nosuch", "--n", "2", "--out", str(tmp_path / "d")]
    assert main(argv) == 2
    assert _one_line_error(capsys, "harness demos: error: No environment named 'nosuch'.")
    with pytest.raises(UnknownNameError):
        main(["--debug", *argv])


def test_a_multi_agent_corruption_on_a_single_agent_env(grid_dir, tmp_path, capsys) -> None:
    argv = ["corrupt", str(grid_dir), "--corruption", "traitor", "--count", "1", "--seed", "0"]
    assert main([*argv, "--out", str(tmp_path / "o")]) == 2
    _one_line_error(
        capsys, "harness corrupt: error: Corruption 'traitor' needs a multi-agent environment"
    )


def test_results_export_onto_a_directory_and_a_store_under_a_file(tmp_path, capsys) -> None:
    from harness.sweep.store import ResultsStore

    store = tmp_path / "s.sqlite"
    with ResultsStore.open(store, write=True):
        pass
    assert main(["results", "export", "--store", str(store), "--out", str(tmp_path)]) == 2
    _one_line_error(capsys, f"harness results: error: --out {tmp_path} is a directory")
    (tmp_path / "file").write_text("")
    argv = ["run", "--envs", "gridworld", "--learners", "bc", "--no-progress"]
    assert main([*argv, "--store", str(tmp_path / "file" / "s.sqlite")]) == 2
    _one_line_error(
        capsys, f"harness run: error: Cannot create the folder {tmp_path / 'file'} of the results"
    )
