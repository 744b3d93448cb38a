"""Every estimator of the suite, once: the one table of their names.

An estimator's name is its method, `<family>/<variant>` (what its estimates carry in
Estimate.method and on the wire). The table gives each method its tti-eval key (short, for
the command line and the results files), the pipeline name it runs under live (which is also
its topic family, tti/<pipeline_name>/estimate; None: campaigns only), the stream it reads,
its label in figures, and whether it is the thesis's own. The nodes take their `method`
parameter's choices from it, the pipeline, demo and reference bags their --estimators, and
tti-eval its keys: adding an estimator is one Entry here, plus its call where it runs (its node's
method, and `tti_core.evaluation.estimators.CALLS` for campaigns).
"""
from __future__ import annotations

from dataclasses import dataclass

from tti_core.estimators.curve_fit.continuous import METHOD as CF_CONTINUOUS
from tti_core.estimators.curve_fit.profile import METHOD as CF_PROFILE
from tti_core.estimators.curve_fit.thesis import METHOD as CF_THESIS
from tti_core.estimators.hybrid import METHOD as CF_HYBRID
from tti_core.estimators.joint.continuous import METHOD as JOINT_CONTINUOUS
from tti_core.estimators.joint.continuous_exact import METHOD as JOINT_CONTINUOUS_EXACT
from tti_core.estimators.joint.poisson import METHOD as JOINT_POISSON
from tti_core.estimators.param_match.continuous import METHOD as PM_CONTINUOUS
from tti_core.estimators.param_match.poisson import METHOD as PM_POISSON
from tti_core.estimators.param_match.thesis import METHOD as PM_THESIS
from tti_core.estimators.param_match.thesis import METHOD_EXHAUSTIVE as PM_EXHAUSTIVE
from tti_core.validation import check_choice

@dataclass(frozen=True)
class Entry:
    """method: `<family>/<variant>`; key: tti-eval's name; stream: rings | window | both; label:
    the name in figures; thesis: the thesis's own method (the report pairs each improved estimator
    with the thesis one of its stream); pipeline_name: its name in the pipeline's --estimators
    and its topic family (None: campaigns only); optional: run live only when asked for (too slow
    for a --fast run or a replay, or replaced as its node's default)."""

    method: str
    key: str
    stream: str
    label: str
    thesis: bool
    pipeline_name: str | None = None
    optional: bool = False

    @property
    def family(self) -> str:
        """param_match, curve_fit or joint: the node that runs it (joint: the fusion node)."""
        return self.method.split("/", 1)[0]

    @property
    def variant(self) -> str:
        return self.method.split("/", 1)[1]


#: In family order, each family's node default first (the pipeline and the demo run them in this order).
ENTRIES = (
    Entry(PM_CONTINUOUS, "pm-cont", "rings", "PM, continuous atmosphere", False, "param_match"),
    Entry(PM_POISSON, "pm-poisson", "rings", "PM Poisson posterior", False, "param_match_presets"),
    Entry(PM_THESIS, "pm-thesis", "rings", "PM thesis (coarse-to-fine)", True, "param_match_thesis"),
    Entry(PM_EXHAUSTIVE, "pm-exhaustive", "rings", "PM thesis (exhaustive)", True),
    Entry(CF_CONTINUOUS, "cf-cont", "window", "CF, continuous atmosphere", False, "curve_fit"),
    Entry(CF_THESIS, "cf-thesis", "window", "CF thesis (Newton-Raphson)", True, "curve_fit_thesis"),
    Entry(CF_HYBRID, "cf-hybrid", "both", "CF thesis seeded by PM thesis (hybrid)", True, "curve_fit_hybrid"),
    Entry(CF_PROFILE, "cf-profile", "window", "CF profile likelihood", False, "curve_fit_profile", optional=True),
    Entry(JOINT_CONTINUOUS, "joint-cont", "both", "Joint, continuous atmosphere", False, "fusion"),
    Entry(JOINT_POISSON, "joint", "both", "Joint rings + window", False, "fusion_presets"),
    Entry(JOINT_CONTINUOUS_EXACT, "joint-cont-exact", "both", "Joint, continuous atmosphere (exact physics)", False,
          "fusion_exact", optional=True),
)
BY_METHOD = {e.method: e for e in ENTRIES}
BY_PIPELINE_NAME = {e.pipeline_name: e for e in ENTRIES if e.pipeline_name is not None}


def family(name: str) -> tuple[Entry, ...]:
    """The entries of a family (param_match, curve_fit, joint), its node's default first; an
    unknown family is a ValueError."""
    check_choice("family", name, {e.family for e in ENTRIES})
    return tuple(e for e in ENTRIES if e.family == name)
