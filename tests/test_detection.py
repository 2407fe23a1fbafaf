"""Detection metrics of demonstration weights against ground truth."""

from __future__ import annotations

import math

import numpy as np
import pytest

from harness.detection import detection_metrics


def test_perfect_detection() -> None:
    d = detection_metrics(np.array([0.5, 0.5, 0.0, 0.0]), np.array([False, False, True, True]))
    assert (d.precision, d.recall, d.auroc) == (1.0, 1.0, 1.0)


def test_partial_detection_counts_exactly() -> None:
    # Drops one corrupted and one clean demonstration; misses one corrupted.
    weights = np.array([0.0, 0.3, 0.0, 0.2, 0.5])
    labels = np.array([True, True, False, False, False])
    d = detection_metrics(weights, labels)
    assert d.precision == 0.5
    assert d.recall == 0.5
    # Pairs (corrupted, clean) where corrupted is lower: 0.0 vs {0.0 tie, 0.2, 0.5} -> 2.5;
    # 0.3 vs {0.0, 0.2, 0.5} -> 1. AUROC = 3.5 / 6.
    assert d.auroc == pytest.approx(3.5 / 6)


def test_undefined_metrics_are_nan() -> None:
    d = detection_metrics(np.array([0.5, 0.5]), np.array([False, False]))
    assert math.isnan(d.precision) and math.isnan(d.recall) and math.isnan(d.auroc)


def test_shape_mismatch_is_rejected() -> None:
    with pytest.raises(ValueError, match="differ in shape"):
        detection_metrics(np.zeros(3), np.zeros(2, dtype=bool))
