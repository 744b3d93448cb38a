"""Pair each TtiEstimate with the TtiConfidence of the same stamp, whichever arrives first.

An estimator publishes the estimate, then the confidence, on two topics. DDS orders messages
within a topic, not across topics: a subscriber in another process, on a loaded machine, can
take the confidence first (its writer's data were delivered first, or the executor polled that
subscription first). A subscriber that only looks for the estimate when the confidence arrives
then drops that pair for good, silently: the tracker published 398 of 399 estimates that way in
one `pipeline --processes` run under load (issue 25, item 7). Here either half waits for the
other; a half that waits while `keep` newer halves arrive is given up and counted (`unpaired`),
so an input lost upstream shows on /diagnostics instead of vanishing.
"""
from __future__ import annotations

from collections import OrderedDict

from tti_msgs.msg import TtiConfidence, TtiEstimate


class EstimatePairs:
    """add(stamp_ns, msg) for either half; returns (estimate, confidence) once both are there."""

    def __init__(self, keep: int = 100):
        self.keep = keep
        self._waiting: OrderedDict[tuple[type, int], object] = OrderedDict()  # (type, stamp) -> half
        self.unpaired = 0  # halves given up: their other half never came

    def add(self, stamp_ns: int, msg: TtiEstimate | TtiConfidence) -> tuple[TtiEstimate, TtiConfidence] | None:
        other = TtiConfidence if isinstance(msg, TtiEstimate) else TtiEstimate
        partner = self._waiting.pop((other, stamp_ns), None)
        if partner is not None:
            return (msg, partner) if isinstance(msg, TtiEstimate) else (partner, msg)
        if self._waiting.pop((type(msg), stamp_ns), None) is not None:
            self.unpaired += 1  # the same half twice: the older one is replaced
        self._waiting[(type(msg), stamp_ns)] = msg
        while len(self._waiting) > self.keep:
            self._waiting.popitem(last=False)
            self.unpaired += 1
        return None
