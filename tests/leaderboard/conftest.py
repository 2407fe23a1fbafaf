from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

import pytest

# Rows are normalized against random -200 and expert -100 (as MountainCar's
# would be), so mean_return = -200 + 100 * normalized_return.
RANDOM, EXPERT = -200.0, -100.0


def row(
    *,
    env: str = "mountaincar",
    label: str = "bc",
    learner: str | None = None,
    corruption: str = "action-flip",
    n_clean: int = 4,
    n_corrupted: int = 0,
    seed: int = 0,
    normalized: float | None = 1.0,
    status: str = "ok",
    weights: list[float] | None = None,
    detection: tuple[float | None, float | None, float | None] = (None, None, None),
    fit_seconds: float = 1.0,
    env_steps: int = 0,
    suite: str = "test",
    **extra: Any,
) -> dict[str, Any]:
    """One results-store row with the values a job would record (JSON columns as text)."""
    if n_corrupted == 0:
        corruption = "none"
    ok = status == "ok"
    mean_return = None if normalized is None else RANDOM + (EXPERT - RANDOM) * normalized
    total = n_clean + n_corrupted
    values: dict[str, Any] = {
        "job_key": f"{suite}-{env}-{label}-{corruption}-{n_clean}-{n_corrupted}-{seed}",
        "suite": suite,
        "env": env,
        "learner": learner or label,
        "learner_options": json.dumps({}),
        "corruption": corruption,
        "corruption_options": json.dumps({}),
        "n_clean": n_clean,
        "n_corrupted": n_corrupted,
        "share": n_corrupted / total,
        "seed": seed,
        "status": status,
        "mean_return": mean_return if ok else None,
        "normalized_return": normalized if ok else None,
        "episode_returns": json.dumps([mean_return] * 5) if ok else None,
        "fit_seconds": fit_seconds if ok else None,
        "env_steps": env_steps if ok else None,
        "weights": None if weights is None else json.dumps(weights),
        "corrupted_labels": json.dumps([False] * n_clean + [True] * n_corrupted),
        "precision": detection[0],
        "recall": detection[1],
        "auroc": detection[2],
        "diagnostics": json.dumps({}),
        "harness_version": "0.1.0",
        "learner_distribution": "robust-il-harness",
        "learner_version": "0.1.0",
        "versions": json.dumps({"numpy": "1.26.4", "python": "3.11.2"}),
        "started_at": "2026-01-01T00:00:00.000+00:00",
        "finished_at": "2026-01-01T00:00:01.000+00:00",
        "traceback": None if ok else "Traceback ...\nRuntimeError: boom",
        "label": label,
        "eval_episodes": 5,
        "env_step_budget": 0,
        "timings": json.dumps({"cpu": 2 * fit_seconds} if ok else {}),
    }
    values.update(extra)
    return values


@pytest.fixture
def make_row() -> Callable[..., dict[str, Any]]:
    """The row factory (keyword overrides of any column or of the helper arguments)."""
    return row


def small_suite(seeds: int = 3) -> list[dict[str, Any]]:
    """Rows of a suite: two learners, one weighting, two corruptions at shares 0, 1/3, 1/2."""
    rows = []
    quality = {"rment": (1.0, -0.2), "bc": (0.9, -1.4)}
    for label, (start, slope) in quality.items():
        weighting = label == "rment"
        for seed in range(seeds):
            noise = 0.01 * (seed - 1)
            rows.append(
                row(label=label, seed=seed, normalized=start + noise, weights=[0.25] * 4)
                if weighting
                else row(label=label, seed=seed, normalized=start + noise)
            )
            for corruption in ("action-flip", "random"):
                for k in (2, 4):
                    share = k / (4 + k)
                    kwargs: dict[str, Any] = {}
                    if weighting:
                        kwargs = {
                            "weights": [0.25] * 4 + [0.0] * k,
                            "detection": (1.0, 1.0 - 0.5 * (seed == 0), 0.9),
                        }
                    rows.append(
                        row(
                            label=label,
                            corruption=corruption,
                            n_corrupted=k,
                            seed=seed,
                            normalized=start + slope * share + noise,
                            env_steps=100 * k,
                            fit_seconds=0.5 + seed,
                            **kwargs,
                        )
                    )
    return rows


@pytest.fixture
def suite_rows() -> list[dict[str, Any]]:
    """Rows of :func:`small_suite`."""
    return small_suite()
