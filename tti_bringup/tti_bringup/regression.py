"""When a replayed estimate is the recorded one: equal to the estimate's own precision.

Another processor, BLAS kernel (OPENBLAS_CORETYPE) or numpy/scipy version rounds differently, and
an iterative fit on a flat window turns a last-digit difference into a visible one: a standard
error of 700 s moving by 1 %, a profile evaluated once more. What a user acts on, the estimate
against its own uncertainty, does not move. So a replayed message matches a recorded one when:

- the same messages exist (topic, stamp) and every discrete field is equal: method, valid,
  status, message, atmosphere index, frames used, window start, interval level, confidence kind;
- the TTI-scale fields (tti_s, standard_error_s, interval ends) agree within SIGMA_FRACTION of the
  recorded standard error sigma. Why 2 %: a campaign's 100 repetitions measure an rms to
  1/sqrt(200) = 7 % and a coverage to about 3 points, so 2 % of sigma is below anything an
  evaluation resolves, while a bias of a tenth of sigma (5 times the tolerance; the regression
  test perturbs an estimator by exactly that) or a 10 % change of an interval's width fails. On a
  well-conditioned window sigma is small and so is the tolerance (2 % of 10 ms is 0.2 ms);
- range, closing velocity and intensity agree to the TTI's relative tolerance (range = v TTI:
  they carry the TTI's relative precision); the fit cost (a deviance) to COST_ABS, 1/270 of the
  90 % interval's critical value 2.71; confidence, a probability P(|TTI - tti_s| <= 0.2 tti_s),
  to CONFIDENCE_ABS: for a Gaussian posterior a shift of 2 % of sigma moves it by at most
  0.4 x 0.02 = 0.008, and a 2 % change of sigma by at most 2 x 0.24 x 0.02 = 0.01;
- iterations (evaluations of an iterative search, a diagnostic) within ITERATIONS_FRACTION, at
  least ITERATIONS_MIN: a flat window's refinement may take a step or two more or fewer.

Where sigma is not finite (no interval, a one-sided one), floats must agree to ROUNDING_REL.

The continuous-atmosphere estimators (QUADRATURE_METHODS: curve_fit/continuous is the same
marginalizer as the other two, on the window stream) are reproducible only to their
quadrature's precision: which arena peaks are kept, where a ridge ends and whether the coarse
lattice resolves the posterior are discrete choices that a last-digit difference can flip.
Measured between numpy 2.x and Ubuntu 24.04's 1.26.4 / scipy 1.11.4 on the reference bags: a
standard error 19 % apart, an interval end 0.64 sigma, confidence 0.063, the fit cost 1.3e-3
relative. For them TTI-scale fields agree within QUADRATURE_SIGMA_FRACTION of sigma, confidence
within QUADRATURE_CONFIDENCE_ABS, the fit cost within QUADRATURE_COST_REL; not compared are the
message (the fitted atmosphere, in numbers), iterations (the path's evaluations), the best point's
range, velocity and intensity (the best arena peak's, which can move to another peak of nearly
the same evidence: a range 6 % and an intensity 20 % apart on the compat lane) and every number of
an invalid estimate (a MISFIT's best fit of data the model cannot give, for diagnosis only);
status, validity and every other discrete field still are.

The tracker (TRACKED_QUADRATURE_METHODS) fuses the fusion node's joint/continuous estimates, so
its numbers carry their quadrature precision: measured between the reference bag and a
fresh-clone CI replay on this machine kind, its TTI 3 % of its own sigma apart where every input
agreed within tolerance (its sigma is that of
several fused windows, smaller than each input's). Its TTI-scale fields and confidence are
compared as the quadrature methods'; its message and iterations (the windows it fused) and every
other discrete field exactly.
"""
from __future__ import annotations

import math

SIGMA_FRACTION = 0.02
CONFIDENCE_ABS = 0.02
COST_ABS = 0.01
ITERATIONS_FRACTION = 0.2
ITERATIONS_MIN = 2
ROUNDING_REL = 1e-6
#: Not compared: CPU time differs on every run.
IGNORED = frozenset({"compute_time_s"})
QUADRATURE_METHODS = frozenset({"param_match/continuous", "joint/continuous", "curve_fit/continuous"})
TRACKED_QUADRATURE_METHODS = frozenset({"tracker"})
QUADRATURE_SIGMA_FRACTION = 1.0
QUADRATURE_CONFIDENCE_ABS = 0.1
QUADRATURE_COST_REL = 0.005
QUADRATURE_IGNORED = IGNORED | {"message", "iterations", "range_m", "closing_velocity_mps", "intensity_mw_sr"}
SIGMA_SCALED = frozenset({"tti_s", "standard_error_s", "interval_lower_s", "interval_upper_s"})
TTI_RELATIVE = frozenset({"range_m", "closing_velocity_mps", "intensity_mw_sr"})


def sigma_of(messages: dict, key) -> float:
    """The recorded standard error of the estimate at key = (topic, stamp_ns), from its confidence."""
    topic, stamp = key
    family = topic.rsplit("/", 1)[0]
    confidence = messages.get((family + "/confidence", stamp))
    sigma = getattr(confidence, "standard_error_s", math.nan)
    return sigma if math.isfinite(sigma) and sigma > 0 else math.nan


def _floats_match(name: str, a: float, b: float, sigma: float, tti_s: float, quadrature: bool = False) -> bool:
    if a == b or (math.isnan(a) and math.isnan(b)):
        return True
    if not (math.isfinite(a) and math.isfinite(b)):
        return False
    rounding = ROUNDING_REL * max(abs(a), abs(b)) + 1e-12
    fraction = QUADRATURE_SIGMA_FRACTION if quadrature else SIGMA_FRACTION
    if name == "confidence":
        return abs(a - b) <= (QUADRATURE_CONFIDENCE_ABS if quadrature else CONFIDENCE_ABS)
    if name == "fit_cost":
        return abs(a - b) <= (QUADRATURE_COST_REL * max(abs(a), abs(b)) if quadrature else COST_ABS) + rounding
    if math.isnan(sigma):
        return abs(a - b) <= rounding
    if name in SIGMA_SCALED:
        return abs(a - b) <= fraction * sigma + rounding
    if name in TTI_RELATIVE and math.isfinite(tti_s) and tti_s > 0:
        return abs(a - b) <= fraction * sigma / tti_s * max(abs(a), abs(b)) + rounding
    return abs(a - b) <= rounding


def _iterations_match(a: int, b: int) -> bool:
    return abs(a - b) <= max(ITERATIONS_MIN, ITERATIONS_FRACTION * max(a, b))


def differences(want: dict, got: dict) -> list[str]:
    """Every field of got that does not match want, as 'topic @stamp: field recorded -> replayed'.

    want and got map (topic, stamp_ns) -> TtiEstimate or TtiConfidence message.
    """
    out = [f"{t} @{s}: missing on replay" for t, s in sorted(set(want) - set(got))]
    out += [f"{t} @{s}: not in the bag" for t, s in sorted(set(got) - set(want))]
    for key in sorted(set(want) & set(got)):
        sigma = sigma_of(want, key)
        estimate = want.get((key[0].rsplit("/", 1)[0] + "/estimate", key[1]))
        tti_s = getattr(estimate, "tti_s", math.nan)
        method = getattr(estimate, "method", "")
        quadrature = method in QUADRATURE_METHODS
        quadrature_floats = quadrature or method in TRACKED_QUADRATURE_METHODS
        for name in want[key].get_fields_and_field_types():
            a, b = getattr(want[key], name), getattr(got[key], name)
            if name in (QUADRATURE_IGNORED if quadrature else IGNORED) or a == b:
                continue
            if name == "iterations" and _iterations_match(a, b):
                continue
            if isinstance(a, float) and ((quadrature and not getattr(estimate, "valid", True))
                                         or _floats_match(name, a, b, sigma, tti_s, quadrature_floats)):
                continue
            out.append(f"{key[0]} @{key[1]}: {name} {a!r} -> {b!r}")
    return out
