"""Dataset directories: round trips, byte-identical writes, atomicity and validation errors."""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from imitation.data import serialize
from imitation.data.types import TrajectoryWithRew

from harness import demos, plugins
from harness.cli import main
from harness.dataset import Demonstrations
from harness.demos import DatasetError


def _files(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in root.rglob("*") if p.is_file()}


def _rewrite_digests(root: Path) -> None:
    """Make meta.json vouch for the current trajectory files, as a careless writer would."""
    meta = json.loads((root / "meta.json").read_text())
    meta["files"] = {
        p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted((root / "trajectories").rglob("*"))
        if p.is_file()
    }
    (root / "meta.json").write_text(json.dumps(meta))


def _with_trajectory(demo_set: Demonstrations, index: int, **changes) -> Demonstrations:
    trajectories = list(demo_set.trajectories)
    old = trajectories[index]
    fields = {"obs": old.obs, "acts": old.acts, "infos": None, "terminal": old.terminal}
    fields["rews"] = old.rews
    fields.update(changes)
    trajectories[index] = TrajectoryWithRew(**fields)
    return replace(demo_set, trajectories=tuple(trajectories))


def test_cli_same_seed_writes_byte_identical_datasets(tmp_path, capsys) -> None:
    for out in ("a", "b"):
        assert (
            main(["demos", "mountaincar", "--n", "10", "--seed", "0", "--out", str(tmp_path / out)])
            == 0
        )
    assert "wrote 10 demonstrations of mountaincar" in capsys.readouterr().out
    first, second = _files(tmp_path / "a"), _files(tmp_path / "b")
    assert sorted(first) == [
        "meta.json",
        "trajectories/data-00000-of-00001.arrow",
        "trajectories/dataset_info.json",
        "trajectories/state.json",
    ]
    assert first == second
    main(["demos", "mountaincar", "--n", "10", "--seed", "1", "--out", str(tmp_path / "c")])
    assert (
        _files(tmp_path / "c")["trajectories/data-00000-of-00001.arrow"]
        != first["trajectories/data-00000-of-00001.arrow"]
    )


def test_round_trip_keeps_every_field_and_dtype(tmp_path, mc_demos) -> None:
    loaded = demos.load(demos.save(mc_demos, tmp_path / "d"))
    assert (loaded.env, loaded.seed, loaded.sources) == ("mountaincar", 0, ("expert",) * 3)
    assert loaded.info == mc_demos.info
    np.testing.assert_array_equal(loaded.corrupted, mc_demos.corrupted)
    for got, want in zip(loaded.trajectories, mc_demos.trajectories, strict=True):
        assert got.obs.dtype == np.float32 and got.acts.dtype == want.acts.dtype
        np.testing.assert_array_equal(got.obs, want.obs)
        np.testing.assert_array_equal(got.acts, want.acts)
        np.testing.assert_array_equal(got.rews, want.rews)
        assert got.infos is None and got.terminal == want.terminal


def test_corrupted_labels_sources_and_numpy_info_survive(tmp_path, mc_demos) -> None:
    marked = replace(
        mc_demos,
        corrupted=np.array([False, True, False]),
        sources=("expert", "action-flip", "expert"),
        info={"indices": np.array([1]), "rate": np.float64(0.5)},
    )
    loaded = demos.load(demos.save(marked, tmp_path / "d"))
    assert loaded.corrupted.tolist() == [False, True, False]
    assert loaded.sources == ("expert", "action-flip", "expert")
    assert loaded.info == {"indices": [1], "rate": 0.5}


def test_save_refuses_to_overwrite_unless_asked(tmp_path, mc_demos) -> None:
    path = demos.save(mc_demos, tmp_path / "d")
    before = _files(path)
    with pytest.raises(
        FileExistsError, match=re.escape(f"{path} already exists; refusing to overwrite it.")
    ):
        demos.save(replace(mc_demos, seed=7), path)
    assert _files(path) == before
    demos.save(replace(mc_demos, seed=7), path, overwrite=True)
    assert demos.load(path).seed == 7
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d"]


def test_cli_refuses_existing_out_without_force(tmp_path, capsys) -> None:
    out = tmp_path / "d"
    out.mkdir()
    assert main(["demos", "gridworld", "--n", "2", "--out", str(out)]) == 2
    assert "Pass --force to replace it." in capsys.readouterr().err
    assert main(["demos", "gridworld", "--n", "2", "--out", str(out), "--force"]) == 0
    assert len(demos.load(out)) == 2


def test_failed_write_leaves_nothing_behind(tmp_path, mc_demos, monkeypatch) -> None:
    def broken_save(path, trajectories):
        Path(path).mkdir()
        (Path(path) / "half.arrow").write_bytes(b"\0" * 10)
        raise OSError("disk full")

    monkeypatch.setattr(serialize, "save", broken_save)
    with pytest.raises(OSError, match="disk full"):
        demos.save(mc_demos, tmp_path / "d")
    assert list(tmp_path.iterdir()) == []


def test_truncated_trajectory_file_is_named(tmp_path, mc_demos) -> None:
    path = demos.save(mc_demos, tmp_path / "d")
    arrow = path / "trajectories" / "data-00000-of-00001.arrow"
    arrow.write_bytes(arrow.read_bytes()[:500])
    message = (
        f"{arrow}: SHA-256 differs from meta.json: the file is truncated or was changed "
        "after it was written."
    )
    with pytest.raises(DatasetError, match=re.escape(message)):
        demos.load(path)


def test_truncated_file_with_matching_digest_cannot_be_read(tmp_path, mc_demos) -> None:
    path = demos.save(mc_demos, tmp_path / "d")
    arrow = path / "trajectories" / "data-00000-of-00001.arrow"
    arrow.write_bytes(arrow.read_bytes()[:500])
    _rewrite_digests(path)
    prefix = f"{arrow}: cannot be read as an Arrow stream ("
    with pytest.raises(DatasetError, match=re.escape(prefix)):
        demos.load(path)


def test_missing_trajectory_in_meta_count(tmp_path, mc_demos) -> None:
    path = demos.save(mc_demos, tmp_path / "d")
    meta = json.loads((path / "meta.json").read_text())
    meta["n_trajectories"] = 4
    (path / "meta.json").write_text(json.dumps(meta))
    message = (
        f"{path / 'meta.json'}: field 'n_trajectories': says 4, but "
        f"{path / 'trajectories'} holds 3 trajectories."
    )
    with pytest.raises(DatasetError, match=re.escape(message)):
        demos.load(path)


@pytest.mark.filterwarnings("ignore:keys will default")
def test_nan_observation_is_named_by_trajectory_field_and_step(tmp_path, mc_demos) -> None:
    path = demos.save(mc_demos, tmp_path / "d")
    obs = mc_demos.trajectories[2].obs.copy()
    obs[5, 1] = np.nan
    bad = _with_trajectory(mc_demos, 2, obs=obs)
    serialize.save(path / "trajectories.new", bad.trajectories)
    (path / "trajectories").rename(path / "trajectories.old")
    (path / "trajectories.new").rename(path / "trajectories")
    _rewrite_digests(path)
    message = (
        f"{path / 'trajectories'}: trajectory 2: field 'obs': contains NaN or infinity at step 5."
    )
    with pytest.raises(DatasetError, match=re.escape(message)):
        demos.load(path)


def test_save_refuses_nan_rewards(tmp_path, mc_demos) -> None:
    rews = mc_demos.trajectories[0].rews.copy()
    rews[-1] = np.inf
    message = (
        f"{tmp_path / 'd' / 'trajectories'}: trajectory 0: field 'rews': "
        f"contains NaN or infinity at step {len(rews) - 1}."
    )
    with pytest.raises(DatasetError, match=re.escape(message)):
        demos.save(_with_trajectory(mc_demos, 0, rews=rews), tmp_path / "d")
    assert not (tmp_path / "d").exists()


def test_wrong_observation_shape_for_the_task(tmp_path, mc_demos) -> None:
    def widened(t):
        extra = np.zeros((len(t.obs), 1), dtype=t.obs.dtype)
        return TrajectoryWithRew(
            np.concatenate([t.obs, extra], axis=1), t.acts, None, t.terminal, t.rews
        )

    wide = replace(mc_demos, trajectories=tuple(widened(t) for t in mc_demos.trajectories))
    path = demos.save(wide, tmp_path / "d")
    message = (
        f"{path / 'trajectories'}: trajectory 0: field 'obs': per-step shape (3,) does not "
        "match mountaincar's observation space Box([-1.2  -0.07], [0.6  0.07], (2,), float32) "
        "(shape (2,))."
    )
    with pytest.raises(DatasetError, match=re.escape(message)):
        demos.load(path, plugins.get_env("mountaincar"))


def test_inconsistent_shapes_between_trajectories(tmp_path, mc_demos) -> None:
    obs = mc_demos.trajectories[1].obs
    wide = np.concatenate([obs, obs[:, :1]], axis=1)
    message = (
        f"{tmp_path / 'd' / 'trajectories'}: trajectory 1: field 'obs': per-step shape (3,) and "
        "dtype float32 differ from trajectory 0's (2,) and float32."
    )
    with pytest.raises(DatasetError, match=re.escape(message)):
        demos.save(_with_trajectory(mc_demos, 1, obs=wide), tmp_path / "d")


def test_action_outside_the_action_space(tmp_path, mc_demos) -> None:
    acts = mc_demos.trajectories[0].acts.copy()
    acts[3] = 3
    path = demos.save(_with_trajectory(mc_demos, 0, acts=acts), tmp_path / "d")
    message = (
        f"{path / 'trajectories'}: trajectory 0: field 'acts': "
        "value 3 at step 3 is outside Discrete(3)."
    )
    with pytest.raises(DatasetError, match=re.escape(message)):
        demos.load(path, plugins.get_env("mountaincar"))


def test_empty_trajectory_written_by_another_tool(tmp_path, mc_demos) -> None:
    import datasets

    path = demos.save(mc_demos, tmp_path / "d")
    t = mc_demos.trajectories[0]
    rows = {
        "obs": [t.obs.tolist(), t.obs[:1].tolist()],
        "acts": [t.acts.tolist(), []],
        "infos": [["{}"] * len(t.acts), []],
        "terminal": [True, True],
        "rews": [t.rews.tolist(), []],
    }
    features = datasets.Dataset.from_dict(rows).features.copy()
    features["acts"] = datasets.Sequence(datasets.Value("int64"))
    features["rews"] = datasets.Sequence(datasets.Value("float64"))
    features["infos"] = datasets.Sequence(datasets.Value("string"))
    datasets.Dataset.from_dict(rows, features=features).save_to_disk(str(path / "trajectories.new"))
    (path / "trajectories").rename(path / "trajectories.old")
    (path / "trajectories.new").rename(path / "trajectories")
    _rewrite_digests(path)
    message = (
        f"{path / 'trajectories'}: trajectory 1: field 'acts': "
        "Degenerate trajectory: must have at least one action."
    )
    with pytest.raises(DatasetError, match=re.escape(message)):
        demos.load(path)


def test_validate_rejects_empty_trajectories(tmp_path) -> None:
    class Empty:
        obs = np.zeros((1, 2), np.float32)
        acts = np.zeros(0, np.int64)
        rews = np.zeros(0)

    with pytest.raises(
        DatasetError,
        match=re.escape(f"{tmp_path}: trajectory 0: field 'acts': is empty (no actions)."),
    ):
        demos.validate([Empty()], tmp_path)


def test_dataset_of_another_env(tmp_path, mc_demos) -> None:
    from harness import plugins

    path = demos.save(mc_demos, tmp_path / "d")
    message = (
        f"{path / 'meta.json'}: field 'env': holds demonstrations of 'mountaincar', not 'cartpole'."
    )
    with pytest.raises(DatasetError, match=re.escape(message)):
        demos.load(path, plugins.get_env("cartpole"))


def test_directory_without_meta(tmp_path) -> None:
    (tmp_path / "d").mkdir()
    with pytest.raises(
        DatasetError,
        match=re.escape(
            f"{tmp_path / 'd' / 'meta.json'}: missing: not a harness dataset directory"
        ),
    ):
        demos.load(tmp_path / "d")


def test_meta_without_a_required_field(tmp_path, mc_demos) -> None:
    path = demos.save(mc_demos, tmp_path / "d")
    meta = json.loads((path / "meta.json").read_text())
    del meta["corrupted"]
    (path / "meta.json").write_text(json.dumps(meta))
    with pytest.raises(
        DatasetError, match=re.escape(f"{path / 'meta.json'}: field 'corrupted': missing.")
    ):
        demos.load(path)
