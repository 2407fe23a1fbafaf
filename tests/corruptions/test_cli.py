from __future__ import annotations

import json

import numpy as np
import pytest

from harness.cli import main
from harness.corruptions.action_flip import ActionFlip
from harness.demos import load, save


@pytest.fixture
def saved(tmp_path, clean):
    return save(clean, tmp_path / "clean")


def test_corrupt_writes_the_dataset_with_its_labels(saved, tmp_path, grid, clean, capsys) -> None:
    out = tmp_path / "flipped"
    argv = [str(saved), "--corruption", "action-flip", "--count", "2", "--seed", "3"]
    assert main(["corrupt", *argv, "--out", str(out), "--opt", "permutation=[1,2,3,0]"]) == 0
    assert capsys.readouterr().out.strip() == (
        f"Wrote 6 demonstrations of 'gridworld' to {out}: 2 added by 'action-flip', "
        f"2 corrupted in all."
    )
    written = load(out)
    expected = ActionFlip({"permutation": (1, 2, 3, 0)}).apply(clean, grid, 2, seed=3)
    assert written.corrupted.tolist() == [False] * 4 + [True] * 2
    assert written.sources == expected.sources and written.seed == 3
    for a, b in zip(written.trajectories, expected.trajectories, strict=True):
        np.testing.assert_array_equal(a.acts, b.acts)
        np.testing.assert_array_equal(a.obs, b.obs)
    meta = json.loads((out / "meta.json").read_text())
    assert meta["corrupted"] == [False] * 4 + [True] * 2
    record = meta["corruptions"][0]
    assert record["options"] == {"permutation": [1, 2, 3, 0]} and record["indices"] == [4, 5]


def test_corrupt_replace_mode(saved, tmp_path) -> None:
    out = tmp_path / "noisy"
    argv = ["corrupt", str(saved), "--corruption", "step-noise", "--count", "3", "--replace"]
    assert main([*argv, "--opt", "p=0.5", "--seed", "0", "--out", str(out)]) == 0
    written = load(out)
    assert len(written) == 4 and int(written.corrupted.sum()) == 3


def test_corrupt_refuses_a_dataset_of_another_environment(saved, tmp_path, capsys) -> None:
    argv = ["corrupt", str(saved), "--corruption", "random", "--count", "1", "--seed", "0"]
    assert main([*argv, "--out", str(tmp_path / "x"), "--env", "cartpole"]) == 2
    assert "holds demonstrations of 'gridworld', not 'cartpole'" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_corrupt_names_an_unknown_corruption(saved, tmp_path, capsys) -> None:
    argv = ["corrupt", str(saved), "--corruption", "actoin-flip", "--count", "1", "--seed", "0"]
    assert main([*argv, "--out", str(tmp_path / "x")]) == 2
    assert capsys.readouterr().err.startswith(
        "harness corrupt: error: No corruption named 'actoin-flip'. Did you mean 'action-flip'?"
    )


def test_corrupt_refuses_to_overwrite(saved, capsys) -> None:
    argv = ["corrupt", str(saved), "--corruption", "random", "--count", "1", "--seed", "0"]
    assert main([*argv, "--out", str(saved)]) == 2
    assert "already exists; refusing to overwrite it" in capsys.readouterr().err
    assert main([*argv, "--out", str(saved), "--force"]) == 0
    assert load(saved).corrupted.tolist() == [False] * 4 + [True]
