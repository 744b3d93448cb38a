"""The canonical-set matchers by method name, for the param_match node (its names and the other
estimators' are in tti_core.estimators.registry)."""
from __future__ import annotations

from tti_core.estimate import Estimate
from tti_core.estimators.param_match.canonical_set import CanonicalSet
from tti_core.estimators.param_match.poisson import METHOD as POISSON
from tti_core.estimators.param_match.poisson import estimate_poisson
from tti_core.estimators.param_match.thesis import METHOD as THESIS
from tti_core.estimators.param_match.thesis import METHOD_EXHAUSTIVE as THESIS_EXHAUSTIVE
from tti_core.estimators.param_match.thesis import estimate_coarse_to_fine, estimate_exhaustive
from tti_core.validation import check_choice

MATCHERS = {THESIS: estimate_coarse_to_fine, THESIS_EXHAUSTIVE: estimate_exhaustive, POISSON: estimate_poisson}


def estimate(z, method: str = POISSON, cset: CanonicalSet | None = None) -> Estimate:
    """TTI estimate of one (20, 3) window by the named method; an unknown name is a ValueError."""
    return MATCHERS[check_choice("method", method, MATCHERS)](z, cset)
