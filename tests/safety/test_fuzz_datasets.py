"""Random bytes and random JSON in a dataset's files give a DatasetError, never anything else."""

from __future__ import annotations

import hashlib
import json
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from harness import demos, plugins
from harness.demos import DatasetError

ARROW = "trajectories/data-00000-of-00001.arrow"
FILES = ("meta.json", "trajectories/state.json", "trajectories/dataset_info.json", ARROW)
META_FIELDS = (
    "format", "format_version", "env", "seed", "n_trajectories", "n_transitions", "corrupted",
    "sources", "info", "dtypes", "files",
)  # fmt: skip
STATE_FIELDS = ("_data_files", "_format_type", "_format_kwargs", "_fingerprint")
COLUMNS = ("obs", "acts", "infos", "terminal", "rews")

json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(2**40), 2**40)
    | st.floats()
    | st.text(max_size=12)
    | st.sampled_from(["<f4", "<i8", "O", "gridworld", "false", "{}", '{"py/object": "os"}']),
    lambda inner: (
        st.lists(inner, max_size=5) | st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=12,
)
# One element type per list (Arrow cannot store [1, [2]] or [True, 1.5]).
numbers = st.sampled_from([st.integers(-3, 30), st.floats(), st.booleans()])
steps = numbers.flatmap(
    lambda number: (
        st.lists(number, max_size=10)
        | st.integers(1, 3).flatmap(
            lambda width: st.lists(st.lists(number, min_size=width, max_size=width), max_size=10)
        )
    )
)
#: Arrow tables with every column, of types close to the real ones: they get past the
#: reader's first checks, so the later ones (shapes, dtypes, infos, lengths) are fuzzed.
plausible_columns = st.integers(1, 3).flatmap(
    lambda n: st.fixed_dictionaries(
        {
            "obs": st.lists(steps, min_size=n, max_size=n),
            "acts": st.lists(steps, min_size=n, max_size=n),
            "infos": st.lists(
                st.lists(st.sampled_from(["{}", "[]", "1", "{\"a\": 1}", "{", '{"py/id": 1}']),
                         max_size=10),
                min_size=n, max_size=n,
            ),
            "terminal": st.lists(st.booleans(), min_size=n, max_size=n)
            | st.lists(st.integers(0, 1), min_size=n, max_size=n),
            "rews": st.lists(steps, min_size=n, max_size=n),
        }
    )
)  # fmt: skip
mutations = st.one_of(
    st.tuples(st.just("bytes"), st.sampled_from(FILES), st.binary(max_size=300)),
    st.tuples(st.just("json"), st.sampled_from(FILES), json_values),
    st.tuples(st.just("xor"), st.sampled_from(FILES), st.integers(0, 2**20), st.integers(1, 255)),
    st.tuples(st.just("truncate"), st.sampled_from(FILES), st.integers(0, 2**20)),
    st.tuples(st.just("meta"), st.sampled_from(META_FIELDS), json_values),
    st.tuples(st.just("state"), st.sampled_from(STATE_FIELDS), json_values),
    st.tuples(
        st.just("arrow"),
        st.dictionaries(st.sampled_from(COLUMNS), st.lists(json_values, min_size=1, max_size=3)),
    ),
    st.tuples(st.just("arrow"), plausible_columns),
)


@pytest.fixture(scope="module")
def template(tmp_path_factory) -> Path:
    return demos.save(
        demos.generate(plugins.get_env("gridworld"), 3, seed=0),
        tmp_path_factory.mktemp("fuzz") / "grid",
    )


def _set_field(path: Path, key: str, value) -> None:
    try:
        document = json.loads(path.read_text())
    except (ValueError, UnicodeDecodeError):
        return
    if isinstance(document, dict):
        document[key] = value
        path.write_text(json.dumps(document))


def _write_arrow(path: Path, columns: dict) -> None:
    import pyarrow as pa

    n = min((len(v) for v in columns.values()), default=0)
    try:
        table = pa.table({name: values[:n] for name, values in columns.items()})
    except (pa.ArrowException, ValueError, TypeError, OverflowError):
        assume(False)
    with pa.OSFile(str(path), "wb") as sink, pa.ipc.new_stream(sink, table.schema) as writer:
        writer.write_table(table)


def _mutate(root: Path, mutation: tuple) -> None:
    kind = mutation[0]
    if kind == "meta":
        _set_field(root / "meta.json", mutation[1], mutation[2])
    elif kind == "state":
        _set_field(root / "trajectories" / "state.json", mutation[1], mutation[2])
    elif kind == "arrow":
        _write_arrow(root / ARROW, mutation[1])
    else:
        path = root / mutation[1]
        data = path.read_bytes()
        if kind == "bytes":
            path.write_bytes(mutation[2])
        elif kind == "json":
            path.write_text(json.dumps(mutation[2]))
        elif kind == "xor" and data:
            at = mutation[2] % len(data)
            path.write_bytes(data[:at] + bytes([data[at] ^ mutation[3]]) + data[at + 1 :])
        elif kind == "truncate":
            path.write_bytes(data[: mutation[2] % (len(data) + 1)])


def _rehash(root: Path) -> None:
    """Make meta.json vouch for the mutated files, as whoever mutated them can."""
    try:
        meta = json.loads((root / "meta.json").read_text())
    except (ValueError, UnicodeDecodeError):
        return
    if isinstance(meta, dict):
        meta["files"] = {
            f"trajectories/{p.name}": hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted((root / "trajectories").iterdir())
        }
        (root / "meta.json").write_text(json.dumps(meta))


@settings(
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(changes=st.lists(mutations, min_size=1, max_size=3), rehash=st.booleans())
def test_any_damage_is_a_dataset_error_or_a_valid_dataset(template, changes, rehash) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "grid"
        shutil.copytree(template, root)
        for change in changes:
            _mutate(root, change)
        if rehash:
            _rehash(root)
        try:
            loaded = demos.load(root)
            # A dataset of a registered environment is then opened for it, as `harness
            # fit` does, which also checks its steps against the environment's spaces.
            spec = plugins.get_env(loaded.env) if loaded.env in plugins.envs.names() else None
            if spec is not None:
                loaded = demos.load(root, spec)
        except DatasetError:
            return
        # Whatever loads is a dataset that passes every check.
        demos.validate(loaded.trajectories, root, spec)
        assert loaded.corrupted.dtype == bool and loaded.corrupted.shape == (len(loaded),)
        assert len(loaded.sources) == len(loaded) and all(
            isinstance(s, str) for s in loaded.sources
        )
        assert isinstance(loaded.info, dict)


def _load_or_error(root: Path) -> None:
    try:
        loaded = demos.load(root)
    except DatasetError:
        return
    demos.validate(loaded.trajectories, root, plugins.get_env("gridworld"))


@settings(
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(columns=plausible_columns)
def test_random_trajectory_columns_behind_matching_meta(template, columns) -> None:
    """Checksums and counts that match, so every check of the trajectories themselves runs."""
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "grid"
        shutil.copytree(template, root)
        _write_arrow(root / ARROW, columns)
        n = len(columns["obs"])
        meta = json.loads((root / "meta.json").read_text())
        meta.update(corrupted=[False] * n, sources=["expert"] * n, n_trajectories=n)
        meta.pop("n_transitions")
        (root / "meta.json").write_text(json.dumps(meta))
        _rehash(root)
        _load_or_error(root)


def test_errors_name_the_place_once(template, tmp_path) -> None:
    root = tmp_path / "grid"
    shutil.copytree(template, root)
    _write_arrow(
        root / ARROW,
        {"obs": [[0, 1]], "acts": [[0]], "infos": [["{"]], "terminal": [True], "rews": [[0.0]]},
    )
    meta = json.loads((root / "meta.json").read_text())
    meta.update(corrupted=[False], sources=["expert"], n_trajectories=1, n_transitions=1)
    (root / "meta.json").write_text(json.dumps(meta))
    _rehash(root)
    with pytest.raises(DatasetError) as error:
        demos.load(root)
    assert str(error.value).startswith(
        f"{root / 'trajectories'}: trajectory 0: field 'infos': step 0 is not valid JSON ("
    )
