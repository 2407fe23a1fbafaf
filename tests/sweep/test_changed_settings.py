"""A rerun with other settings for a label never pools its rows with the old ones."""

from __future__ import annotations

import io
import re

import pytest
from rich.console import Console

from harness.cli import main
from harness.sweep.runner import ChangedSettingsError, changed_rows, run_sweep
from harness.sweep.spec import spec_from_mapping
from harness.sweep.store import ResultsStore, read_rows


def _spec(suite, sleep: float, eval_episodes: int = 2):
    learners = {"fake": {"learner": "sweep-fake", "sleep": sleep}, "other": "sweep-fake"}
    learners["other"] = {"learner": "sweep-fake"}
    return spec_from_mapping(
        suite(learners=learners, n_corrupted=[0], seeds=[0, 1], eval_episodes=eval_episodes)
    )


def _run(spec, store, **kwargs):
    return run_sweep(spec, store, workers=1, console=Console(file=io.StringIO()), **kwargs)


def test_changed_options_stop_the_rerun_and_name_label_and_options(tmp_path, suite) -> None:
    store = tmp_path / "s.sqlite"
    assert _run(_spec(suite, 0.0), store).ok == 4
    message = (
        f"{store} holds 2 rows of suite 't' run with other settings than now (label 'fake' on "
        'gridworld: learner_options {"sleep":0.0} stored, {"sleep":0.01} now); a leaderboard '
        "would pool them with the new rows. Pass --replace-changed"
    )
    with pytest.raises(ChangedSettingsError, match=re.escape(message)):
        _run(_spec(suite, 0.01), store)
    with pytest.raises(ChangedSettingsError, match=re.escape("eval_episodes 2 stored, 3 now")):
        _run(_spec(suite, 0.0, eval_episodes=3), store)
    assert len(read_rows(store)) == 4  # nothing was run or deleted


def test_replace_changed_deletes_only_the_stale_rows_of_that_label(tmp_path, suite) -> None:
    store = tmp_path / "s.sqlite"
    _run(_spec(suite, 0.0), store)
    before = {r["job_key"]: r for r in read_rows(store) if r["label"] == "other"}
    summary = _run(_spec(suite, 0.01), store, replace_changed=True)
    assert (summary.ok, summary.skipped) == (2, 2)
    rows = read_rows(store)
    assert sorted((r["label"], r["learner_options"].get("sleep")) for r in rows) == [
        ("fake", 0.01),
        ("fake", 0.01),
        ("other", None),
        ("other", None),
    ]
    assert {r["job_key"]: r for r in rows if r["label"] == "other"} == before
    with ResultsStore.open(store) as reader:
        assert changed_rows(_spec(suite, 0.01).jobs(), reader.settings("t")) == {}


def test_the_cli_says_it_in_one_line_and_leaderboard_of_the_store_works(
    tmp_path, suite, capsys
) -> None:
    suite_file = tmp_path / "t.toml"
    store = tmp_path / "s.sqlite"

    def write(sleep: float) -> None:
        suite_file.write_text(
            'name = "t"\nenvs = ["gridworld"]\nseeds = [0, 1]\neval_episodes = 2\nn_clean = 3\n'
            f'[learners.fake]\nlearner = "sweep-fake"\nsleep = {sleep}\n'
        )

    argv = ["run", "--suite", str(suite_file), "--store", str(store), "--workers", "1"]
    write(0.0)
    assert main([*argv, "--no-progress"]) == 0
    write(0.01)
    capsys.readouterr()
    assert main([*argv, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"harness run: error: {store} holds 2 rows") and err.count("\n") == 1
    assert main([*argv, "--no-progress", "--replace-changed"]) == 0
    out = tmp_path / "board"
    assert main(["leaderboard", "--store", str(store), "--out", str(out)]) == 0
    assert '| `fake` | sweep-fake | sweep-fakes 1.0 | `{"sleep":0.01}` |' in (
        (out / "README.md").read_text()
    )
