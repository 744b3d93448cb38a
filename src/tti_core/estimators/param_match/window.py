"""Checks a parameter-matching window before any matcher scores it (docs/design.md 9: never a crash).

A window is z of shape (20, 3) (or its 60-vector, bin-major): 10 Hz bins x 3 rings, counts.
"""
from __future__ import annotations

import numpy as np

from tti_core.estimate import Estimate
from tti_core.estimators.likelihood import window_counts
from tti_core.estimators.param_match.canonical_set import CanonicalSet, load_canonical_set


def prepare(method: str, z, cset: CanonicalSet | None) -> tuple[np.ndarray, CanonicalSet] | Estimate:
    """The checked window and the set to match it against (the default set, loaded once, if None)."""
    counts = window_counts(method, z)
    if isinstance(counts, Estimate):
        return counts
    return counts, cset or load_canonical_set()
