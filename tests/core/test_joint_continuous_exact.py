"""joint/continuous_exact: the atmosphere as continuous parameters, beside joint/poisson's 27 presets."""
import math

import numpy as np
import pytest
from scipy.special import ndtr

from tti_core.estimate import ConfidenceKind, Status
from tti_core.estimators.joint.continuous_exact import (METHOD, OZONE_PRIOR_PPB, PRESET_PRIOR_MASS, continuous_model,
                                                  estimate_joint_continuous, log_box_mass, posterior_parts,
                                                  ridge_marginal)
from tti_core.streams.annuli import ANNULUS_RADII_DEG
from tti_core.estimators.joint.poisson import estimate_joint, stream_cells
from tti_core.evaluation.sampling import draw_fast
from tti_core.evaluation.signals import signal_model, stream_means
from tti_core.physics.atmosphere import Atmosphere, preset
from tti_core.streams.signal_model import SignalModel

#: X1 of the off-grid set: between the presets' ozone and visibility levels.
BETWEEN = Atmosphere(20.0, 12.0, "rural")


@pytest.fixture(scope="module")
def model():
    return continuous_model()


def draws(atmosphere, v, r, j, reps, seed):
    return draw_fast(stream_means(signal_model(atmosphere), j, v, r), reps, seed)


def test_with_atmosphere_gives_the_rates_of_a_new_model():
    base = SignalModel(preset(5), ring_radii_deg=ANNULUS_RADII_DEG)
    ranges = np.geomspace(60.0, 7000.0, 50)
    other = base.with_atmosphere(BETWEEN)
    fresh = SignalModel(BETWEEN, ring_radii_deg=ANNULUS_RADII_DEG)
    np.testing.assert_allclose(other.ring_rates(ranges), fresh.ring_rates(ranges), rtol=1e-12, atol=0)
    np.testing.assert_array_equal(base.ring_rates(ranges), SignalModel(preset(5), ring_radii_deg=ANNULUS_RADII_DEG)
                                  .ring_rates(ranges))  # the base is untouched


def test_off_the_presets_bright_windows_are_calibrated_where_the_preset_mixture_is_not(model):
    """Two bright X1 cells, 20 seeded windows each: joint/poisson sits on a preset's TTI (coverage
    0/40 measured); joint/continuous_exact covers 36/40 (measured; 33 with one Gaussian a peak instead of
    its ridge). Asserted: at least 28 (at the issue's lower bound p = 0.85, fewer than 28 of 40 has
    probability 0.4 %)."""
    covered, errors_c, errors_p = 0, [], []
    for v, r, j, seed in ((910.0, 537.0, 150.0, 11), (615.0, 1262.0, 50.0, 12)):
        d = draws(BETWEEN, v, r, j, 20, seed)
        for k in range(20):
            e = estimate_joint_continuous(d.rings[k], d.window[k], model)
            p = estimate_joint(d.rings[k], d.window[k], model.presets)
            assert e.method == METHOD and e.status is Status.OK, e.message
            assert e.confidence_kind is ConfidenceKind.POSTERIOR_20PCT
            covered += e.interval_lower_s <= r / v <= e.interval_upper_s
            errors_c.append(e.tti_s - r / v)
            errors_p.append(p.tti_s - r / v)
    assert covered >= 28
    assert np.sqrt(np.mean(np.square(errors_c))) < 0.5 * np.sqrt(np.mean(np.square(errors_p)))


def test_on_a_preset_the_continuous_fit_finds_it(model):
    d = draws(preset(5), 500.0, 1000.0, 150.0, 10, 21)
    estimates = [estimate_joint_continuous(d.rings[k], d.window[k], model) for k in range(10)]
    z = [(e.tti_s - 2.0) / e.standard_error_s for e in estimates]
    assert np.mean(np.square(z)) < 3.0
    assert sum(e.interval_lower_s <= 2.0 <= e.interval_upper_s for e in estimates) >= 7
    assert all("rural" in e.message or "desert" in e.message or "maritime" in e.message or "urban" in e.message
               for e in estimates)


def test_a_dim_far_window_mixes_both_prior_parts_and_a_preset_one_keeps_the_preset_precision(model):
    """Dim and far off the presets: neither part of the prior wins outright. Bright on a preset: the
    preset part does, and the estimate is joint/poisson's to within its own sd."""
    import re

    d = draws(BETWEEN, 330.0, 4180.0, 15.0, 1, 31)
    e = estimate_joint_continuous(d.rings[0], d.window[0], model)
    share = float(re.search(r"P\(a preset atmosphere\) ([0-9.e+-]+)", e.message).group(1))
    assert 0.01 < share < 0.99 and e.interval_lower_s < e.tti_s < e.interval_upper_s
    d = draws(preset(5), 500.0, 1000.0, 150.0, 1, 32)
    e = estimate_joint_continuous(d.rings[0], d.window[0], model)
    p = estimate_joint(d.rings[0], d.window[0], model.presets)
    share = float(re.search(r"P\(a preset atmosphere\) ([0-9.e+-]+)", e.message).group(1))
    assert share > 0.5 and abs(e.tti_s - p.tti_s) < 0.5 * p.standard_error_s


def test_bad_input_uses_the_other_stream_or_says_why(model):
    d = draws(preset(5), 500.0, 1000.0, 50.0, 1, 41)
    rings_only = estimate_joint_continuous(d.rings[0], None, model)
    assert rings_only.status is Status.STREAM_FAULT and "window stream unusable (missing)" in rings_only.message
    assert abs(rings_only.tti_s - 2.0) < 0.5
    window_nan = d.window[0].astype(float)
    window_nan[3] = np.nan
    assert estimate_joint_continuous(d.rings[0], window_nan, model).status is Status.STREAM_FAULT
    neither = estimate_joint_continuous(None, None, model)
    assert neither.status is Status.BAD_INPUT and "ring stream: missing" in neither.message
    zeros = estimate_joint_continuous(np.zeros((20, 3)), np.zeros(200), model)
    assert zeros.status is Status.NO_SIGNAL


def test_the_preset_prior_mass_moves_the_posterior_between_the_parts(model):
    """One fit, mixed at several masses: P(a preset atmosphere) rises with the mass; near mass 1 the
    estimate is joint/poisson's; at the mass in use it is estimate_joint_continuous's; a mass
    outside (0, 1) is refused."""
    import re

    d = draws(BETWEEN, 330.0, 4180.0, 15.0, 1, 31)
    parts = posterior_parts(d.rings[0], d.window[0], model)
    shares = [float(re.search(r"P\(a preset atmosphere\) ([0-9.e+-]+)", parts.estimate(m).message).group(1))
              for m in (0.1, 0.5, 0.9, 0.999)]
    assert shares == sorted(shares) and shares[0] < shares[-1]
    p = estimate_joint(d.rings[0], d.window[0], model.presets)
    assert abs(parts.estimate(1 - 1e-9).tti_s - p.tti_s) < 1e-3 * p.standard_error_s
    assert parts.estimate(PRESET_PRIOR_MASS).tti_s == estimate_joint_continuous(d.rings[0], d.window[0], model).tti_s
    for bad in (0.0, 1.0, float("nan")):
        with pytest.raises(ValueError, match="preset_prior_mass"):
            parts.estimate(bad)


def test_the_ridge_quadrature_converges_and_is_near_laplace_on_a_bright_window(model, monkeypatch):
    """A bright window (nearly Gaussian posterior): the ridge's ln T marginal at its own steps and at
    a third of them agree (measured: 0.00002 nats, 0.003 sd in the median, 0.7 % in the sd), and both
    are near the Laplace peak (measured: +0.053 nats, median 0.078 sd above the mode, sd 2.8 % wider:
    the posterior's own skew). Asserted: 0.01 nats, 0.01 sd, 2 %; and 0.1 nats, 0.15 sd, 5 %."""
    import tti_core.estimators.joint.continuous_exact as jc

    d = draws(preset(5), 500.0, 1000.0, 150.0, 1, 51)
    mode, counts, _ = stream_cells(d.rings[0], d.window[0], model.presets.n_bins)
    peak = posterior_parts(d.rings[0], d.window[0], model).best
    laplace_sd = math.sqrt(peak.cov[1, 1])

    def marginal():
        grid, cdf, log_evidence = ridge_marginal(model, mode, counts, [peak])
        sd = (np.interp(ndtr(1.0), cdf, grid) - np.interp(ndtr(-1.0), cdf, grid)) / 2
        return log_evidence, np.interp(0.5, cdf, grid), sd

    coarse = marginal()
    monkeypatch.setattr(jc, "RIDGE_STEP_SD", jc.RIDGE_STEP_SD / 3)
    monkeypatch.setattr(jc, "RIDGE_TOLERANCE_SD", jc.RIDGE_TOLERANCE_SD / 10)
    fine = marginal()
    assert abs(coarse[0] - fine[0]) < 0.01 and abs(coarse[1] - fine[1]) < 0.01 * laplace_sd
    assert abs(coarse[2] / fine[2] - 1) < 0.02
    assert abs(coarse[0] - peak.log_evidence) < 0.1 and abs(coarse[1] - peak.params[1]) < 0.15 * laplace_sd
    assert abs(coarse[2] / laplace_sd - 1) < 0.05


def test_a_ridge_point_at_the_box_edge_keeps_only_the_mass_inside(model):
    """The Laplace term is cut by the prior box: about nothing in the box's middle; half at the top
    of the ozone range; a quarter at the top of ozone and visibility at once; half at the box's top
    velocity (1100 m/s, inside the range limit at a TTI of 4 s)."""
    sd = np.array([0.05, 5.0, 0.1])
    middle = np.array([4.0, math.log(4.0), math.log(500.0), 60.0, math.log(20.0)])
    assert log_box_mass(model, middle, sd) == pytest.approx(0.0, abs=1e-6)
    at_ozone = middle.copy()
    at_ozone[3] = OZONE_PRIOR_PPB[1]
    assert log_box_mass(model, at_ozone, sd) == pytest.approx(math.log(0.5), abs=1e-6)
    at_both = at_ozone.copy()
    at_both[4] = model.log_vis_box[1]
    assert log_box_mass(model, at_both, sd) == pytest.approx(math.log(0.25), abs=1e-6)
    at_velocity = middle.copy()
    at_velocity[2] = model.presets.log_velocity_bounds[1]
    assert log_box_mass(model, at_velocity, sd) == pytest.approx(math.log(0.5), abs=1e-6)
