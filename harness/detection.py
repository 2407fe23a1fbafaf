"""How well a learner's demonstration weights find the corrupted demonstrations."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import rankdata

#: A weight at most this large counts as "dropped" (weight 0).
ZERO_WEIGHT = 1e-6


@dataclass(frozen=True)
class Detection:
    """Precision, recall and AUROC of "weight 0" against "corrupted".

    Attributes:
        precision: Share of dropped demonstrations that are corrupted (``nan``
            when none was dropped).
        recall: Share of corrupted demonstrations that were dropped (``nan``
            when none is corrupted).
        auroc: Probability that a random corrupted demonstration has a lower
            weight than a random clean one, ties counting half (``nan`` unless
            both kinds are present).

    """

    precision: float
    recall: float
    auroc: float


def detection_metrics(weights: np.ndarray, corrupted: np.ndarray) -> Detection:
    """Score ``weights`` (shape ``(D,)``) against ground-truth labels ``corrupted`` ``(D,)``."""
    weights = np.asarray(weights, dtype=np.float64)
    corrupted = np.asarray(corrupted, dtype=bool)
    if weights.shape != corrupted.shape:
        raise ValueError(f"weights {weights.shape} and labels {corrupted.shape} differ in shape.")
    dropped = weights <= ZERO_WEIGHT
    hits = int(np.sum(dropped & corrupted))
    precision = hits / dropped.sum() if dropped.any() else float("nan")
    recall = hits / corrupted.sum() if corrupted.any() else float("nan")
    n_bad, n_good = int(corrupted.sum()), int((~corrupted).sum())
    if n_bad and n_good:
        # Mann-Whitney U on the score -weight: lower weight = more suspicious.
        ranks = rankdata(-weights)
        auroc = (ranks[corrupted].sum() - n_bad * (n_bad + 1) / 2) / (n_bad * n_good)
    else:
        auroc = float("nan")
    return Detection(float(precision), float(recall), float(auroc))
