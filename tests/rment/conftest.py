"""Builders shared by the RM-ENT tests: small random instances, the paper's grid demonstrations."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from imitation.data.types import TrajectoryWithRew

from harness.envs import gridworld
from rment_plugin.data import StackedDemos


@pytest.fixture(scope="session")
def grid_random_walks() -> Callable[[int, int], list[TrajectoryWithRew]]:
    """``walks(seed, count)``: ``count`` random walks drawn from ``seed``."""

    def walks(seed: int, count: int = 3) -> list[TrajectoryWithRew]:
        rng = np.random.default_rng(seed)
        return [gridworld.random_walk(rng) for _ in range(count)]

    return walks


@pytest.fixture(scope="session")
def grid_paths() -> dict[str, TrajectoryWithRew]:
    """The paper's Fig. 1 demonstration kinds (:func:`harness.envs.gridworld.paper_paths`)."""
    return gridworld.paper_paths()


def random_instance(
    rng: np.random.Generator, n_demos: int, *, n_features: int = 4, n_actions: int = 3
) -> StackedDemos:
    """A small random problem: a majority follow one log-linear policy, the rest others."""
    lengths = rng.integers(5, 30, size=n_demos)
    demo = np.repeat(np.arange(n_demos), lengths)
    features = rng.normal(size=(int(lengths.sum()), n_features))
    n_other = int(rng.integers(0, n_demos // 2 + 1))
    common = 2.0 * rng.normal(size=(n_features, n_actions))
    policies = [common] * (n_demos - n_other)
    policies += [2.0 * rng.normal(size=(n_features, n_actions)) for _ in range(n_other)]
    logits = np.einsum("nk,nka->na", features, np.stack(policies)[demo])
    probs = np.exp(logits - logits.max(axis=1, keepdims=True))
    probs /= probs.sum(axis=1, keepdims=True)
    actions = (probs.cumsum(axis=1) < rng.random((len(probs), 1))).sum(axis=1)
    return StackedDemos(features, actions, demo, lengths, n_actions)


@pytest.fixture()
def make_instance() -> Callable[..., StackedDemos]:
    return random_instance


@pytest.fixture(autouse=True)
def _single_threaded_blas():
    """The brute-force oracles run inner fits outside the solver's own thread limit."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield


_GRID_REPORT: list[tuple[str, np.ndarray, float, float | None]] = []


@pytest.fixture()
def grid_report() -> list[tuple[str, np.ndarray, float, float | None]]:
    """Rows of the grid-world table printed at the end of the test session."""
    return _GRID_REPORT


def pytest_terminal_summary(terminalreporter) -> None:
    """Print the grid-world results next to the paper's (Appendix C, Table 1)."""
    if not _GRID_REPORT:
        return
    terminalreporter.section("RM-ENT grid world, M = 2 (paper Appendix C)")
    terminalreporter.write_line(f"{'case':26} {'weights':32} {'accuracy':>9} {'paper':>6}")
    for case, weights, accuracy, paper in _GRID_REPORT:
        shown = ", ".join(f"{w:.2f}" for w in weights)
        paper_text = "-" if paper is None else f"{paper:.0%}"
        terminalreporter.write_line(f"{case:26} {shown:32} {accuracy:9.1%} {paper_text:>6}")
