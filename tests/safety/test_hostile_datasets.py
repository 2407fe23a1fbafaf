"""Opening someone else's dataset never runs code from it."""

from __future__ import annotations

import json
import pickle
import re
import shutil

import numpy as np
import pytest

from harness import demos, plugins
from harness.cli import main
from harness.demos import DatasetError
from tests.safety.conftest import Payload, vouch_for_files


def _pickle_as_trajectories(root, marker) -> None:
    """Replace trajectories/ by a pickle file whose loading creates ``marker``."""
    shutil.rmtree(root / "trajectories")
    (root / "trajectories").write_bytes(pickle.dumps([Payload(marker)]))


@pytest.mark.parametrize("checksums", ["none", "vouching"])
def test_a_pickle_in_place_of_trajectories_is_never_unpickled(
    tmp_path, grid_dir, checksums, capsys
) -> None:
    marker = tmp_path / "PWNED"
    _pickle_as_trajectories(grid_dir, marker)
    if checksums == "none":
        meta = json.loads((grid_dir / "meta.json").read_text())
        meta["files"] = {}
        (grid_dir / "meta.json").write_text(json.dumps(meta))
    else:
        vouch_for_files(grid_dir)
    with pytest.raises(DatasetError):
        demos.load(grid_dir)
    with pytest.raises(DatasetError, match="is not a trajectory directory"):
        demos.load(grid_dir, verify=False)
    assert main(["fit", "bc", "--env", "gridworld", "--demos", str(grid_dir)]) == 2
    corrupt = ["corrupt", str(grid_dir), "--corruption", "action-flip", "--count", "1"]
    assert main([*corrupt, "--seed", "0", "--out", str(tmp_path / "out")]) == 2
    assert main([*corrupt, "--seed", "0", "--out", str(tmp_path / "o2"), "--no-checksums"]) == 2
    assert not marker.exists()
    assert not (tmp_path / "out").exists() and not (tmp_path / "o2").exists()
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 3  # one line per command


def _arrow_with_infos(root, infos: list[str]) -> None:
    """Rewrite trajectory 0's infos column (still a valid imitation directory)."""
    import datasets

    loaded = datasets.load_from_disk(str(root / "trajectories"))
    rows = loaded.to_dict()
    rows["infos"][0] = infos
    datasets.Dataset.from_dict(rows, features=loaded.features).save_to_disk(
        str(root / "trajectories.new")
    )
    shutil.rmtree(root / "trajectories")
    (root / "trajectories.new").rename(root / "trajectories")


def test_a_jsonpickle_payload_in_infos_is_refused_with_correct_checksums(
    tmp_path, grid_dir, capsys
) -> None:
    marker = tmp_path / "PWNED"
    payload = json.dumps(
        {"py/reduce": [{"py/function": "builtins.open"}, {"py/tuple": [str(marker), "w"]}]}
    )
    steps = len(demos.load(grid_dir).trajectories[0].acts)
    _arrow_with_infos(grid_dir, [payload] * steps)
    vouch_for_files(grid_dir)
    message = (
        f"{grid_dir / 'trajectories'}: trajectory 0: field 'infos': step 0 holds a jsonpickle "
        "'py/' tag; the harness reads infos as plain JSON only"
    )
    with pytest.raises(DatasetError, match=re.escape(message)):
        demos.load(grid_dir)
    assert main(["fit", "bc", "--env", "gridworld", "--demos", str(grid_dir)]) == 2
    argv = ["corrupt", str(grid_dir), "--corruption", "action-flip", "--count", "1", "--seed", "0"]
    assert main([*argv, "--out", str(tmp_path / "out")]) == 2
    assert main(["demos", "gridworld", "--from-imitation", str(grid_dir / "trajectories"),
                 "--out", str(tmp_path / "imported")]) == 2  # fmt: skip
    assert not marker.exists()
    assert capsys.readouterr().err.count("jsonpickle 'py/' tag") == 3


def test_plain_json_infos_are_read(grid_dir) -> None:
    steps = len(demos.load(grid_dir).trajectories[0].acts)
    _arrow_with_infos(grid_dir, [json.dumps({"step": s, "tags": ["a"]}) for s in range(steps)])
    vouch_for_files(grid_dir)
    infos = demos.load(grid_dir).trajectories[0].infos
    assert list(infos) == [{"step": s, "tags": ["a"]} for s in range(steps)]


def test_state_json_cannot_point_outside_the_directory(tmp_path, grid_dir) -> None:
    elsewhere = tmp_path / "elsewhere.arrow"
    shutil.copy(grid_dir / "trajectories" / "data-00000-of-00001.arrow", elsewhere)
    state = grid_dir / "trajectories" / "state.json"
    document = json.loads(state.read_text())
    document["_data_files"] = [{"filename": "../../elsewhere.arrow"}]
    state.write_text(json.dumps(document))
    vouch_for_files(grid_dir)
    with pytest.raises(DatasetError, match=re.escape("which is not a plain file name")):
        demos.load(grid_dir)


def test_checksums_are_mandatory_and_cover_every_file(grid_dir) -> None:
    meta_path = grid_dir / "meta.json"
    meta = json.loads(meta_path.read_text())
    assert sorted(meta["files"]) == [
        "trajectories/data-00000-of-00001.arrow",
        "trajectories/dataset_info.json",
        "trajectories/state.json",
    ]
    del meta["files"]["trajectories/state.json"]
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(DatasetError, match=re.escape("state.json: has no checksum in meta.json")):
        demos.load(grid_dir)
    meta["files"] = {}
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(DatasetError, match=re.escape("field 'files': lists no checksums")):
        demos.load(grid_dir)
    assert len(demos.load(grid_dir, verify=False)) == 3  # the documented opt-out


def test_a_listed_path_outside_trajectories_is_refused(grid_dir) -> None:
    meta_path = grid_dir / "meta.json"
    meta = json.loads(meta_path.read_text())
    meta["files"]["../../etc/passwd"] = "0" * 64
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(DatasetError, match=re.escape("lists '../../etc/passwd', which is not")):
        demos.load(grid_dir)


def test_from_imitation_refuses_a_pickle_file_unless_allowed(tmp_path, grid_demos, capsys) -> None:
    marker = tmp_path / "PWNED"
    hostile = tmp_path / "old.pkl"
    hostile.write_bytes(pickle.dumps([Payload(marker)]))
    argv = ["demos", "gridworld", "--from-imitation", str(hostile), "--out", str(tmp_path / "d")]
    assert main(argv) == 2
    assert not marker.exists()
    assert "pass --allow-pickle (unpickling runs code" in capsys.readouterr().err
    # The documented opt-in unpickles, with a warning, a file the user trusts.
    trusted = tmp_path / "trusted.pkl"
    trusted.write_bytes(pickle.dumps(list(grid_demos.trajectories)))
    argv = ["demos", "gridworld", "--from-imitation", str(trusted), "--out", str(tmp_path / "d")]
    assert main([*argv, "--allow-pickle"]) == 0
    assert "warning: Unpickling" in capsys.readouterr().err
    assert len(demos.load(tmp_path / "d")) == 3


def test_from_imitation_reads_the_old_npz_format_without_pickle(tmp_path, grid_demos) -> None:
    trajectories = grid_demos.trajectories
    lengths = np.cumsum([len(t.acts) for t in trajectories])[:-1]
    infos = np.empty(sum(len(t.acts) for t in trajectories), dtype=object)
    infos[:] = [{} for _ in infos]
    np.savez_compressed(
        tmp_path / "old.npz",
        obs=np.concatenate([t.obs for t in trajectories]),
        acts=np.concatenate([t.acts for t in trajectories]),
        infos=infos,  # an object array: left unread, as it needs pickle
        terminal=np.array([t.terminal for t in trajectories]),
        rews=np.concatenate([t.rews for t in trajectories]),
        indices=lengths,
    )
    imported = demos.from_imitation(tmp_path / "old.npz", plugins.get_env("gridworld"))
    for got, want in zip(imported.trajectories, trajectories, strict=True):
        np.testing.assert_array_equal(got.obs, want.obs)
        np.testing.assert_array_equal(got.acts, want.acts)
        assert got.infos is None


@pytest.mark.parametrize(
    ("field", "value", "expected"),
    [
        ("corrupted", ["false", "false", "false"], "must be a list of true/false"),
        ("seed", "0", "must be an integer or null"),
        ("n_trajectories", 3.0, "must be a positive integer"),
        ("env", ["gridworld"], "must be a non-empty string"),
        ("dtypes", {"obs": "O", "acts": "<i8"}, "must be an object with numeric NumPy"),
        ("dtypes", {"obs": "not-a-dtype", "acts": "<i8"}, "must be an object with numeric"),
        ("sources", "expert", "must be a list of non-empty strings"),
        ("info", [], "must be a JSON object"),
        ("files", {"trajectories/state.json": 1}, "must be an object of SHA-256 hex"),
    ],
)
def test_wrongly_typed_meta_fields_are_named(grid_dir, field, value, expected, capsys) -> None:
    meta_path = grid_dir / "meta.json"
    meta = json.loads(meta_path.read_text())
    meta[field] = value
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(DatasetError, match=re.escape(f"field '{field}': {expected}")):
        demos.load(grid_dir)
    assert main(["fit", "bc", "--env", "gridworld", "--demos", str(grid_dir)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"harness fit: error: {meta_path}: field '{field}'") and "\n" == err[-1]
