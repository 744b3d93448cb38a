"""The estimators a campaign can run, by their tti-eval key: what data each takes and how to call it.

Names, streams and labels come from the one registry (tti_core.estimators.registry); this module
adds each method's campaign call. The stream an entry reads ("rings": the (20, 3) ring sums;
"window": the (200,) rho-window frames; "both": the two streams of the same frames) tells the
runner how many repetitions it gets (reps_rings, reps_window, or the larger for "both") and which
Cramer-Rao bound it is held against (crlb.STREAMS: rings, window, joint). `estimate(draws, n)`
returns the Estimate of each of the first n repetitions of a case's draws; it may batch across
them, and must not depend on anything but the data (never the truth, the worker or the wall clock).

A new estimator joins with its registry entry and its call in CALLS; the report picks up every
key found in a results file.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from tti_core.estimate import Estimate
from tti_core.estimators.curve_fit.continuous import fit_continuous
from tti_core.estimators.hybrid import fit_hybrid
from tti_core.estimators.curve_fit.profile import fit_profile
from tti_core.estimators.curve_fit.thesis import fit_thesis
from tti_core.estimators.joint.continuous import estimate_joint_continuous
from tti_core.estimators.param_match.continuous import estimate_continuous
from tti_core.estimators.param_match.canonical_set import load_canonical_set
from tti_core.estimators.param_match.poisson import estimate_poisson_batch
from tti_core.estimators.param_match.thesis import estimate_coarse_to_fine, estimate_exhaustive
from tti_core.estimators import registry
from tti_core.estimators.registry import Entry
from tti_core.streams.continuous_model import aoa_cell, continuous_stream_model
from tti_core.validation import check_choice

from .joint_eval import JOINT_CONTINUOUS_REPS, estimate_joint_continuous_draws, estimate_joint_draws
from .sampling import Draws
from .signals import FRAME_PERIOD_S

STREAM_CRLB = {"rings": "rings", "window": "window", "both": "joint"}


@dataclass(frozen=True)
class Estimator:
    """A registry entry (key, method, stream, label, thesis) with its campaign call."""

    entry: Entry
    estimate: Callable[[Draws, int], list[Estimate]]
    max_reps: int | None = None  # a slow estimator runs on at most this many of a case's repetitions

    key = property(lambda self: self.entry.key)
    method = property(lambda self: self.entry.method)
    stream = property(lambda self: self.entry.stream)
    label = property(lambda self: self.entry.label)
    thesis = property(lambda self: self.entry.thesis)

    @property
    def crlb_stream(self) -> str:
        return STREAM_CRLB[self.stream]

    def reps(self, reps_rings: int, reps_window: int) -> int:
        """How many of a case's repetitions this estimator runs on."""
        n = {"rings": reps_rings, "window": reps_window, "both": max(reps_rings, reps_window)}[self.stream]
        return n if self.max_reps is None else min(n, self.max_reps)


def _per_ring_window(match) -> Callable[[Draws, int], list[Estimate]]:
    def estimate(draws: Draws, n: int) -> list[Estimate]:
        cset = load_canonical_set()
        return [match(z, cset) for z in draws.rings[:n]]
    return estimate


def _ring_windows_at_once(match_all) -> Callable[[Draws, int], list[Estimate]]:
    def estimate(draws: Draws, n: int) -> list[Estimate]:
        return match_all(draws.rings[:n], load_canonical_set())
    return estimate


def _per_window(fit, **options) -> Callable[[Draws, int], list[Estimate]]:
    def estimate(draws: Draws, n: int) -> list[Estimate]:
        return [fit(counts, draws.t_s, frame_period_s=FRAME_PERIOD_S, **options) for counts in draws.window[:n]]
    return estimate


def _continuous_rings(draws: Draws, n: int) -> list[Estimate]:
    """param_match/continuous on the first n ring windows, with the model of the draws' AOA cell
    (the one the nodes use)."""
    model = continuous_stream_model(*aoa_cell(draws.azimuth_deg, draws.elevation_deg))
    return [estimate_continuous(z, model) for z in draws.rings[:n]]


def _continuous_window(draws: Draws, n: int) -> list[Estimate]:
    """curve_fit/continuous on the first n window repetitions, with the model of their AOA cell."""
    model = continuous_stream_model(*aoa_cell(draws.azimuth_deg, draws.elevation_deg))
    return [fit_continuous(counts, draws.t_s, frame_period_s=FRAME_PERIOD_S, model=model)
            for counts in draws.window[:n]]


def _hybrid(draws: Draws, n: int) -> list[Estimate]:
    """curve_fit/hybrid on the first n repetitions: each window fitted from the seed of its own ring bins."""
    cset = load_canonical_set()
    return [fit_hybrid(draws.rings[k], draws.window[k], draws.t_s, cset, frame_period_s=FRAME_PERIOD_S)
            for k in range(n)]


def _continuous_joint(draws: Draws, n: int) -> list[Estimate]:
    """joint/continuous on the first n repetitions of both streams, with the model of their AOA cell."""
    model = continuous_stream_model(*aoa_cell(draws.azimuth_deg, draws.elevation_deg))
    return [estimate_joint_continuous(draws.rings[k], draws.window[k], model) for k in range(n)]


#: Each method's campaign call (and its repetition cap), in the order of the report's tables.
CALLS = {
    registry.PM_THESIS: (_per_ring_window(estimate_coarse_to_fine),),
    registry.PM_POISSON: (_ring_windows_at_once(estimate_poisson_batch),),
    registry.CF_THESIS: (_per_window(fit_thesis),),
    registry.CF_PROFILE: (_per_window(fit_profile),),
    registry.PM_EXHAUSTIVE: (_per_ring_window(estimate_exhaustive),),
    registry.JOINT_POISSON: (estimate_joint_draws,),
    registry.PM_CONTINUOUS: (_continuous_rings,),
    registry.JOINT_CONTINUOUS: (_continuous_joint,),
    registry.CF_CONTINUOUS: (_continuous_window,),
    registry.CF_HYBRID: (_hybrid,),
    registry.JOINT_CONTINUOUS_EXACT: (estimate_joint_continuous_draws, JOINT_CONTINUOUS_REPS),
}
ESTIMATORS = {registry.BY_METHOD[m].key: Estimator(registry.BY_METHOD[m], *call) for m, call in CALLS.items()}
#: What `tti-eval run` runs unless told otherwise: the thesis's two methods and the improved two
#: (pm-exhaustive, the thesis's reference, and joint, which runs on the larger repetition count
#: of a case, are asked for by key).
DEFAULT_KEYS = ("pm-thesis", "pm-poisson", "cf-thesis", "cf-profile")


def estimators(keys) -> list[Estimator]:
    """The registry entries of keys, in the order given; an unknown key is a ValueError."""
    return [ESTIMATORS[check_choice("estimator", k, ESTIMATORS)] for k in keys]
