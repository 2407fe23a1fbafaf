"""Writes stay inside what the user named: --force, leaderboard directories, names from files."""

from __future__ import annotations

import json
import re

import pytest

from harness import demos
from harness.cli import main
from harness.leaderboard import output, report
from harness.leaderboard.rows import RowError
from harness.sweep.row import rows_csv


def _corrupt(source, out, *extra):
    argv = ["corrupt", str(source), "--corruption", "action-flip", "--count", "1", "--seed", "0"]
    return main([*argv, "--out", str(out), *extra])


def test_force_never_replaces_a_directory_that_holds_more_than_a_dataset(
    tmp_path, grid_demos, capsys
) -> None:
    project = tmp_path / "proj"
    demos.save(grid_demos, project / "grid")
    (project / "notes.txt").write_text("mine")
    assert _corrupt(project / "grid", project, "--force") == 2
    err = capsys.readouterr().err
    assert err == (
        f"harness corrupt: error: {project} holds grid, notes.txt; --force replaces only a "
        "harness dataset directory (meta.json and trajectories/, nothing else) or an empty "
        "directory. Choose another --out.\n"
    )
    assert (project / "notes.txt").read_text() == "mine"
    assert len(demos.load(project / "grid")) == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["proj"]


def test_force_onto_a_file_is_a_clean_error_and_leaves_nothing(tmp_path, grid_dir, capsys) -> None:
    target = tmp_path / "report.txt"
    target.write_text("keep me")
    assert _corrupt(grid_dir, target, "--force") == 2
    assert capsys.readouterr().err == (
        f"harness corrupt: error: {target} exists and is not a directory; a dataset is only "
        "written to a new path, or with --force over a dataset directory.\n"
    )
    assert target.read_text() == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["grid", "report.txt"]


def test_force_replaces_a_dataset_and_an_empty_directory(tmp_path, grid_dir) -> None:
    (tmp_path / "empty").mkdir()
    assert _corrupt(grid_dir, tmp_path / "empty", "--force") == 0
    assert _corrupt(grid_dir, tmp_path / "empty", "--force") == 0  # now a dataset
    assert len(demos.load(tmp_path / "empty")) == 4
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty", "grid"]  # no leftovers


def test_out_under_a_file_or_in_a_read_only_folder_is_one_line(tmp_path, grid_dir, capsys) -> None:
    (tmp_path / "file").write_text("")
    assert _corrupt(grid_dir, tmp_path / "file" / "out") == 2
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    try:
        code = _corrupt(grid_dir, locked / "out")
    finally:
        locked.chmod(0o700)
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].startswith("harness corrupt: error: ") and str(tmp_path / "file") in lines[0]
    if code == 0:  # root ignores the permission bits
        pytest.skip("running as root: a read-only folder is writable")
    assert code == 2 and len(lines) == 2 and str(locked) in lines[1]


# Leaderboards ---------------------------------------------------------------------------


def test_leaderboard_refuses_a_foreign_directory_and_never_deletes_its_files(
    rows_file, tmp_path, capsys
) -> None:
    out = tmp_path / "paper-draft"
    (out / "plots").mkdir(parents=True)
    (out / "plots" / "fig.png").write_bytes(b"my figure")
    (out / "README.md").write_text("my notes")
    argv = ["leaderboard", "--rows", str(rows_file), "--out", str(out)]
    assert main(argv) == 2
    assert "is not a leaderboard directory" in capsys.readouterr().err
    assert (out / "README.md").read_text() == "my notes"
    assert main([*argv, "--force"]) == 0
    assert (out / "plots" / "fig.png").read_bytes() == b"my figure"
    assert (out / output.MARKER_FILE).is_file()
    # From now on it is a leaderboard directory: rewriting needs no --force and
    # still leaves the foreign figure alone.
    assert main(argv) == 0
    assert (out / "plots" / "fig.png").read_bytes() == b"my figure"


def test_rewriting_deletes_only_the_files_an_earlier_write_listed(suite_rows, tmp_path) -> None:
    out = tmp_path / "board"
    all_rows, fewer = tmp_path / "all.csv", tmp_path / "fewer.csv"
    all_rows.write_text(rows_csv(suite_rows))
    fewer.write_text(rows_csv([r for r in suite_rows if r["corruption"] != "random"]))
    assert main(["leaderboard", "--rows", str(all_rows), "--out", str(out)]) == 0
    stale = out / "plots" / "mountaincar--random.png"
    assert stale.is_file()
    (out / "plots" / "mine.png").write_bytes(b"x")
    assert main(["leaderboard", "--rows", str(fewer), "--out", str(out)]) == 0
    assert not stale.exists() and not (out / "boards" / "mountaincar--random.md").exists()
    assert (out / "plots" / "mine.png").read_bytes() == b"x"


def test_a_hostile_marker_cannot_make_the_leaderboard_delete_outside(rows_file, tmp_path) -> None:
    victim = tmp_path / "victim.txt"
    victim.write_text("keep")
    out = tmp_path / "board"
    out.mkdir()
    marker = {"format": output.MARKER_FORMAT, "files": ["../victim.txt", str(victim)]}
    (out / output.MARKER_FILE).write_text(json.dumps(marker))
    assert main(["leaderboard", "--rows", str(rows_file), "--out", str(out)]) == 0
    assert victim.read_text() == "keep"


@pytest.mark.parametrize(
    ("column", "value"),
    [("env", "../../outside"), ("corruption", "x/../../y"), ("suite", ".."), ("label", "a/b")],
)
def test_names_from_rows_cannot_leave_the_directory(
    suite_rows, tmp_path, column, value, capsys
) -> None:
    rows = [dict(r, **{column: value}) for r in suite_rows]
    path = tmp_path / "rows.csv"
    path.write_text(rows_csv(rows))
    assert main(["leaderboard", "--rows", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert f"column '{column}' holds {value!r}, which is not a valid name" in err
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["rows.csv"]


def test_rows_without_a_return_column_or_with_infinity_are_refused(
    suite_rows, tmp_path, capsys
) -> None:
    no_return = tmp_path / "no-return.csv"
    text = rows_csv(suite_rows).splitlines()
    header = text[0].split(",")
    index = header.index("mean_return")
    no_return.write_text(
        "\n".join(",".join(c for i, c in enumerate(line.split(",")) if i != index) for line in text)
    )
    assert main(["leaderboard", "--rows", str(no_return), "--out", str(tmp_path / "a")]) == 2
    assert "the header lacks required column(s) mean_return." in capsys.readouterr().err
    infinite = tmp_path / "inf.csv"
    infinite.write_text(rows_csv([dict(suite_rows[0], mean_return=float("inf")), *suite_rows[1:]]))
    assert main(["leaderboard", "--rows", str(infinite), "--out", str(tmp_path / "b")]) == 2
    assert "column 'mean_return' holds 'inf', which is not valid: not a finite number" in (
        capsys.readouterr().err
    )


def test_a_row_name_error_is_a_row_error() -> None:
    from harness.leaderboard.rows import parse_row

    row = {c: "1" for c in ("n_clean", "n_corrupted", "seed")}
    row.update(job_key="k", suite="s", env="../x", learner="bc", corruption="none")
    with pytest.raises(RowError, match=re.escape("row 1: column 'env' holds '../x'")):
        parse_row(row, "row 1")


@pytest.mark.parametrize("name", ["..", "../../x", "a/b", ".hidden", ""])
def test_suite_names_follow_the_name_rule(tmp_path, name, capsys, monkeypatch) -> None:
    # bench's defaults are relative: results/NAME.sqlite and leaderboards/NAME.
    here = tmp_path / "work" / "here"
    here.mkdir(parents=True)
    monkeypatch.chdir(here)
    suite = tmp_path / "s.toml"
    suite.write_text(f'name = "{name}"\nenvs = ["gridworld"]\nlearners = ["bc"]\n')
    assert main(["bench", "--suite", str(suite), "--no-progress"]) == 2
    assert f"'name' is {name!r}, which is not a valid name" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["here", "s.toml", "work"]


def test_an_interrupted_write_leaves_a_marker_listing_every_file_it_made(
    suite_rows, tmp_path, monkeypatch
) -> None:
    out = tmp_path / "board"
    files = report.render(suite_rows, reference_learner="rment")
    calls = []
    real = output._write_atomically

    def dies_on_the_fourth_file(path, content):
        calls.append(path)
        if len(calls) == 4:
            raise KeyboardInterrupt
        real(path, content)

    monkeypatch.setattr(output, "_write_atomically", dies_on_the_fourth_file)
    with pytest.raises(KeyboardInterrupt):
        output.write(files, out)
    marker = json.loads((out / output.MARKER_FILE).read_text())
    assert marker["files"] == sorted(set(files) - {output.MARKER_FILE})
    monkeypatch.setattr(output, "_write_atomically", real)
    assert output.write(files, out)[-1] == out / output.MARKER_FILE
    assert (out / output.MARKER_FILE).read_bytes() == files[output.MARKER_FILE]
