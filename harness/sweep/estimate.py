"""How much CPU time a sweep's pending jobs need, from what its stored jobs took.

A job's cost depends mostly on its environment and learner: the episode length
sets the evaluation's cost and the learner its fit's. So the estimate of a
pending job is the median CPU time of the stored ``ok`` rows of its environment
and label, and a pending job whose environment and label have no stored row
is counted apart rather than guessed.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from harness.sweep.jobs import Job


@dataclass(frozen=True)
class LabelEstimate:
    """The pending jobs of one label and the CPU time they need.

    Attributes:
        label: The learner label.
        jobs: Pending jobs of the label.
        measured_jobs: Those of them whose environment and label have a stored row.
        cpu_seconds: Estimated CPU seconds of the measured ones.

    """

    label: str
    jobs: int
    measured_jobs: int
    cpu_seconds: float


def median_cpu_seconds(rows: Iterable[Mapping[str, Any]]) -> dict[tuple[str, str], float]:
    """Return the median CPU seconds of the ``ok`` rows of each ``(env, label)``.

    Args:
        rows: Decoded store rows (``timings`` a mapping or ``None``); rows that
            failed or have no ``timings["cpu"]`` are left out.

    """
    seconds: dict[tuple[str, str], list[float]] = defaultdict(list)
    for row in rows:
        cpu = (row.get("timings") or {}).get("cpu")
        if row.get("status") == "ok" and cpu is not None:
            seconds[row["env"], row["label"]].append(float(cpu))
    return {group: float(np.median(values)) for group, values in seconds.items()}


def estimate_cpu(
    pending: Sequence[Job], medians: Mapping[tuple[str, str], float]
) -> list[LabelEstimate]:
    """Return the estimate of each label's pending jobs, in the order labels first appear.

    Args:
        pending: The jobs still to run.
        medians: CPU seconds per job by ``(env, label)`` (:func:`median_cpu_seconds`).

    """
    jobs: dict[str, int] = defaultdict(int)
    measured: dict[str, int] = defaultdict(int)
    seconds: dict[str, float] = defaultdict(float)
    for job in pending:
        jobs[job.label] += 1
        median = medians.get((job.env, job.label))
        if median is not None:
            measured[job.label] += 1
            seconds[job.label] += median
    return [LabelEstimate(label, jobs[label], measured[label], seconds[label]) for label in jobs]
