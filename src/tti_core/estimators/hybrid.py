"""The thesis's proposed hybrid (5.5, "curve_fit/hybrid"): parameter matching seeds the curve fit.

Beside the families, not in curve_fit/: it is the one estimator built of two of them.

"A hybrid algorithm might use a coarse canonical set to provide a rough TTI estimate, which
could then be used as an initial guess for a curve-fitting algorithm" (thesis 5.5). Here:

- the seed is the thesis's own parameter matcher on the ring bins of the same instant (the 20
  bins ending with the window's last frame): param_match/thesis, eq. 3.8's normalized dot
  product with the coarse-to-fine search of 3.4.1 (every 3rd entry, the 5 best refined) and the
  abort rule of 3.4.2. Its TTI (the matched entry's R / v) replaces the arbitrary c3 guess;
- c1 and c2 are then what the thesis's front end makes of any c3 guess (4.3.4.6, Scheffe): the
  closed-form two-parameter least squares of the log data at that c3. The entry's range,
  velocity and atmosphere are not used: the thesis proposes a TTI guess only;
- the Newton-Raphson fit is curve_fit/thesis unchanged (iteration, abort rules of 4.3.4.2,
  tolerance, local averaging, zeta), so only the start differs from it.

Bad window frames give the fitters' statuses (BAD_INPUT, INSUFFICIENT_DATA, NO_SIGNAL); then
no usable ring window (missing, bad or empty sums) gives an invalid estimate, STREAM_FAULT,
saying why.
"""
from __future__ import annotations

from dataclasses import replace

from tti_core.estimate import Estimate, Status, invalid
from tti_core.estimators.param_match.canonical_set import CanonicalSet
from tti_core.estimators.param_match.thesis import estimate_coarse_to_fine

from tti_core.estimators.curve_fit.thesis import fit_thesis
from tti_core.estimators.curve_fit.window import prepare_window

METHOD = "curve_fit/hybrid"


def fit_hybrid(rings, counts, t_s, cset: CanonicalSet | None = None, *, frame_period_s: float = 0.01,
               zeta: float = 1.0, **thesis_options) -> Estimate:
    """TTI (s from the end of the last frame) by fit_thesis started from the coarse-to-fine
    canonical-set estimate of the ring sums rings (20, 3) of the same frames (None: missing).

    frame_period_s, zeta and thesis_options (tolerance, max_iterations, local_average_below) are
    fit_thesis's; bad parameters raise ValueError there.
    """
    window = prepare_window(METHOD, counts, t_s, frame_period_s)
    if isinstance(window, Estimate):  # the window's own problem first: it is what is fitted
        return window
    if rings is None:
        return invalid(METHOD, Status.STREAM_FAULT, "no ring bins of this window for the hybrid's seed")
    seed = estimate_coarse_to_fine(rings, cset)
    if not seed.valid:
        return invalid(METHOD, Status.STREAM_FAULT, f"no seed from the ring bins: {seed.message}")
    # the fit's c3 is zeta times the TTI it reports (eq. 4.29), so the seed TTI is one c3 = zeta TTI
    fit = fit_thesis(counts, t_s, frame_period_s=frame_period_s, zeta=zeta, c3_guess_s=zeta * seed.tti_s,
                     **thesis_options)
    return replace(fit, method=METHOD, message=f"{fit.message}, from the {seed.method} seed {seed.tti_s:.3f} s")
