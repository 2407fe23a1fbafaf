from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

import pytest

from harness import plugins
from harness.learner import validate_learner
from harness.registry import LEARNERS_GROUP, Registry

FAKES = Path(__file__).parent / "fakes" / "sweep_fakes.py"


@pytest.fixture(scope="package", autouse=True)
def fake_plugins(tmp_path_factory):
    """Install the fake learners as a distribution every process of the tests discovers.

    The folder goes on sys.path (this process and spawned workers) and on
    PYTHONPATH (subprocesses and Ray workers); the registries are rebuilt so
    discovery sees it. Everything is undone after the sweep tests.
    """
    root = tmp_path_factory.mktemp("site")
    shutil.copy(FAKES, root / FAKES.name)
    info = root / "sweep_fakes-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: sweep-fakes\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(
        "[harness.learners]\nsweep-fake = sweep_fakes:FakeLearner\n"
    )
    saved_path, saved_env = list(sys.path), os.environ.get("PYTHONPATH")
    saved_registry = plugins.learners
    sys.path.insert(0, str(root))
    os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [str(root), saved_env]))
    plugins.learners = Registry("learner", LEARNERS_GROUP, validate_learner)
    yield root
    sys.path[:] = saved_path
    if saved_env is None:
        os.environ.pop("PYTHONPATH", None)
    else:
        os.environ["PYTHONPATH"] = saved_env
    plugins.learners = saved_registry


def grid_suite(**changes):
    """A grid-world suite of the fake learner (the mapping form of a suite file)."""
    suite = {
        "name": "t",
        "envs": ["gridworld"],
        "corruptions": ["action-flip"],
        "n_clean": 3,
        "n_corrupted": [0, 2],
        "seeds": [0, 1],
        "eval_episodes": 2,
        "learners": {"fake": {"learner": "sweep-fake"}},
    }
    suite.update(changes)
    return suite


@pytest.fixture
def suite():
    return grid_suite
