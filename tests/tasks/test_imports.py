"""Importing demonstrations that users already have: imitation datasets and Minari."""

from __future__ import annotations

import re

import numpy as np
import pytest
from imitation.data import serialize
from imitation.data.types import Trajectory

from harness import demos
from harness.cli import main
from harness.demos import DatasetError

pytestmark = [
    pytest.mark.filterwarnings("ignore:keys will default"),
    # minari 0.4 calls its own deprecated save_to_disk from create_dataset.
    pytest.mark.filterwarnings("ignore:This method is deprecated:DeprecationWarning"),
]


def test_imitation_directory_round_trips_through_the_cli(tmp_path, mc_demos, capsys) -> None:
    serialize.save(tmp_path / "imitation", mc_demos.trajectories)
    out = tmp_path / "d"
    assert (
        main(
            [
                "demos",
                "mountaincar",
                "--from-imitation",
                str(tmp_path / "imitation"),
                "--out",
                str(out),
            ]
        )
        == 0
    )
    assert "wrote 3 demonstrations of mountaincar" in capsys.readouterr().out
    loaded = demos.load(out)
    assert loaded.seed is None and loaded.sources == ("expert",) * 3
    assert loaded.info == {"imported_from": "imitation", "path": str(tmp_path / "imitation")}
    for got, want in zip(loaded.trajectories, mc_demos.trajectories, strict=True):
        np.testing.assert_array_equal(got.obs, want.obs)
        np.testing.assert_array_equal(got.acts, want.acts)


def test_imitation_data_of_another_env_is_rejected(tmp_path, mc_demos, capsys) -> None:
    serialize.save(tmp_path / "imitation", mc_demos.trajectories)
    capsys.readouterr()  # datasets' progress bar
    assert (
        main(
            [
                "demos",
                "cartpole",
                "--from-imitation",
                str(tmp_path / "imitation"),
                "--out",
                str(tmp_path / "d"),
            ]
        )
        == 2
    )
    message = (
        f"harness demos: error: {tmp_path / 'imitation'}: trajectory 0: field 'obs': "
        "per-step shape (2,) does not match cartpole's observation space"
    )
    assert capsys.readouterr().err.startswith(message)
    assert not (tmp_path / "d").exists()


def test_imitation_data_without_rewards_is_rejected(tmp_path, mc_demos) -> None:
    t = mc_demos.trajectories[0]
    serialize.save(tmp_path / "imitation", [Trajectory(t.obs, t.acts, None, True)])
    message = (
        f"{tmp_path / 'imitation'}: trajectory 0: field 'rews': has no rewards; the harness "
        "needs TrajectoryWithRew."
    )
    with pytest.raises(DatasetError, match=re.escape(message)):
        demos.from_imitation(tmp_path / "imitation", demos_spec())


def demos_spec():
    from harness import plugins

    return plugins.get_env("mountaincar")


def _minari_dataset(root, env_id: str, seeds, max_steps: int):
    import gymnasium as gym

    minari = pytest.importorskip("minari")
    collector = minari.DataCollector(gym.make(env_id, max_episode_steps=max_steps))
    for seed in seeds:
        collector.reset(seed=seed)
        done = False
        while not done:
            _, _, terminated, truncated, _ = collector.step(collector.action_space.sample())
            done = terminated or truncated
    collector.create_dataset(
        dataset_id="mc-random-v0",
        eval_env=env_id,
        algorithm_name="random",
        author="tests",
        author_email="tests@example.org",
        code_permalink="tests/tasks/test_imports.py",
        minari_version="~=0.4",
    )
    return root / "mc-random-v0"


def test_minari_dataset_by_id_and_by_path(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    path = _minari_dataset(tmp_path / "minari", "MountainCar-v0", [11, 12], max_steps=40)
    spec = demos_spec()
    by_id = demos.from_minari("mc-random-v0", spec)
    by_path = demos.from_minari(path, spec)
    assert by_id.info == {"imported_from": "minari", "dataset_id": "mc-random-v0"}
    assert by_id.episode_seeds == (11, 12)
    assert len(by_path) == 2
    for t, seed in zip(by_id.trajectories, [11, 12], strict=True):
        assert (t.obs.shape, t.acts.shape, t.terminal) == ((41, 2), (40,), False)
        np.testing.assert_array_equal(demos.replay(spec, t.acts, seed).obs, t.obs)
    assert (
        main(["demos", "mountaincar", "--from-minari", str(path), "--out", str(tmp_path / "d")])
        == 0
    )
    assert demos.load(tmp_path / "d").aligned_episode_seeds() == [11, 12]


def test_minari_dataset_of_another_env_is_rejected(tmp_path, monkeypatch) -> None:
    from harness import plugins

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    path = _minari_dataset(tmp_path / "minari", "MountainCar-v0", [1], max_steps=10)
    message = f"{path}: field 'env_spec': was recorded in MountainCar-v0, not CartPole-v1."
    with pytest.raises(DatasetError, match=re.escape(message)):
        demos.from_minari(path, plugins.get_env("cartpole"))


def test_unknown_minari_dataset(tmp_path, monkeypatch) -> None:
    pytest.importorskip("minari")
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    with pytest.raises(
        DatasetError, match=re.escape("nope-v0: cannot be opened as a Minari dataset")
    ):
        demos.from_minari("nope-v0", demos_spec())
