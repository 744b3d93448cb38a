"""Imager and engagement: calibration, the analytic direct term (validation (c)), flux bookkeeping,
PSF across sensor edges, Poisson noise, saturation, bad input."""
import math

import numpy as np
import pytest
from scipy.integrate import trapezoid

from tti_core.physics import imager as im
from tti_core.physics.atmosphere import preset
from tti_core.physics.engagement import Engagement
from tti_core.streams.rings import RingGeometry
from tti_core.physics.scattering_tables import table_for

ATM5 = preset(5)


@pytest.fixture(scope="module")
def imager():
    return im.Imager()


def test_calibration_gives_fifty_counts_in_the_window_at_2600_m(imager):
    # docs/design.md 4: about 50 counts per 10 ms frame in the 10 degree window, 50 mW/sr, 2600 m, ATM 5, AOA (0, 0)
    engagement = Engagement(50.0, 500.0, 2600.0, 0.0, 0.0, ATM5)
    frame = imager.expected_frame(engagement, 0.0)
    _, window = RingGeometry(imager.sensor).membership(engagement.line_of_sight)
    assert frame.reshape(-1)[window].sum() == pytest.approx(50.0, rel=0.01)


def test_direct_term_is_intensity_times_transmission_over_range_squared(imager):
    engagement = Engagement(15.0, 800.0, 1234.0, 0.4, -0.2, ATM5, reference_time_s=2.0)
    frame_end = 1.5
    direct = imager.expected_components(engagement, frame_end).direct.sum()
    optics = ATM5.optical_properties()
    t = np.linspace(frame_end - imager.frame_period_s, frame_end, 4001)
    r = engagement.range_at(t)
    per_bin = np.exp(-np.multiply.outer(r, optics.extinction_per_m)) / r[:, None] ** 2
    irradiance = trapezoid(per_bin @ optics.weights, t)  # counts-weighted, per J, per m^2 aperture
    expected = imager.aperture_efficiency_m2 * 15e-3 * irradiance
    assert direct == pytest.approx(expected, rel=1e-7)


def test_scattered_counts_conserve_the_tabulated_flux(imager):
    engagement = Engagement(50.0, 500.0, 3000.0, 2.0, 0.7, preset(20))
    renderer = imager.renderer(engagement)
    _, flux = renderer.irradiance(0.0)
    scattered = imager.expected_components(engagement, 0.0).scattered
    assert scattered.sum() == pytest.approx(renderer.scale * flux.sum(), rel=1e-10)


def test_psf_spot_is_centred_and_split_across_sensor_edges(imager):
    for az, el in [(0.01, 0.02), (math.pi / 4, 0.0), (math.pi / 4, math.atan(1 / math.sqrt(2)))]:
        fp = imager.footprint(az, el)
        assert fp.direct_weight.sum() == pytest.approx(1.0)
        centroid = fp.direct_weight @ imager.sensor.flat_unit_vectors[fp.direct_index]
        centroid /= np.linalg.norm(centroid)
        assert np.arccos(min(1.0, centroid @ fp.aoa_unit)) < 0.1 * imager.sensor.pitch_rad
    faces = np.unique(imager.footprint(math.pi / 4, math.atan(1 / math.sqrt(2))).direct_index // 128**2)
    assert set(faces) == {0, 2, 4}  # a cube corner: +x, +y and +z share the spot


def test_noisy_frames_are_seeded_mono16_and_unbiased(imager):
    engagement = Engagement(50.0, 500.0, 2000.0, 1.0, 0.3, ATM5)
    a = imager.noisy_frame(engagement, 0.0, np.random.default_rng(5))
    b = imager.noisy_frame(engagement, 0.0, np.random.default_rng(5))
    assert a.counts.dtype == np.uint16 and a.counts.shape == (6, 128, 128)
    assert np.array_equal(a.counts, b.counts) and a.saturated_pixels == 0
    expected = imager.expected_frame(engagement, 0.0)
    rng = np.random.default_rng(6)
    total = sum(imager.noisy_frame(engagement, 0.0, rng).counts.astype(np.int64).sum() for _ in range(50))
    assert abs(total - 50 * expected.sum()) < 4 * math.sqrt(50 * expected.sum())


def test_poisson_sampler_matches_mean_and_variance_in_both_regimes():
    means = np.concatenate([np.full(50_000, 0.02), np.full(2_000, 3.0), np.zeros(100)])
    rng = np.random.default_rng(7)
    draws = np.stack([im.sample_poisson(means, rng) for _ in range(40)])
    faint, bright = draws[:, :50_000], draws[:, 50_000:52_000]
    assert abs(faint.mean() - 0.02) < 4 * math.sqrt(0.02 / faint.size)
    assert abs(bright.mean() - 3.0) < 4 * math.sqrt(3.0 / bright.size)
    assert faint.var() == pytest.approx(0.02, rel=0.05) and bright.var() == pytest.approx(3.0, rel=0.05)
    assert np.all(draws[:, 52_000:] == 0)


def test_saturation_is_clipped_and_counted():
    small = im.Imager(n_pixels=32, bit_depth=8)
    frame = small.noisy_frame(Engagement(500.0, 500.0, 150.0, 0.0, 0.0, ATM5), 0.0, np.random.default_rng(1))
    assert frame.saturated_pixels > 0 and frame.counts.max() == 255


def test_dark_counts_and_background_add_per_pixel():
    dark = im.Imager(n_pixels=16, dark_cps=300.0, background_cps_per_sr=1000.0)
    parts = dark.expected_components(Engagement(5.0, 300.0, 4000.0, 0.0, 0.0, ATM5), 0.0)
    np.testing.assert_allclose(parts.background, 0.01 * (300.0 + 1000.0 * dark.sensor.solid_angles))


def test_frames_integrate_over_the_frame_period(imager):
    fast = Engagement(50.0, 1000.0, 120.0, 0.0, 0.0, ATM5)  # range falls by 8 % within the frame
    table = table_for(ATM5)
    t = np.linspace(-imager.frame_period_s, 0.0, 20001)
    r = fast.range_at(t)
    instantaneous = table.direct_irradiance(r) * (1.0 + table.interpolate(table.ratio, r).sum(axis=1))
    expected = imager.calibration * 50.0 * trapezoid(instantaneous, t)
    assert imager.expected_frame(fast, 0.0).sum() == pytest.approx(expected, rel=1e-4)


def test_engagement_from_tti_and_kinematics():
    e = Engagement.from_tti(50.0, 400.0, 5.0, 0.0, 0.0, ATM5, reference_time_s=1.0)
    assert e.range_m == pytest.approx(2000.0) and e.intercept_time_s == pytest.approx(6.0)
    np.testing.assert_allclose(e.range_at([1.0, 2.0, 5.5]), [2000.0, 1600.0, 200.0])
    with pytest.raises(ValueError, match="time_s"):
        e.range_at(6.0)


@pytest.mark.parametrize("field, value", [("intensity_mw_sr", -1.0), ("intensity_mw_sr", math.nan),
                                          ("velocity_mps", 0.0), ("velocity_mps", math.inf),
                                          ("range_m", -5.0), ("range_m", math.nan),
                                          ("azimuth_rad", 3.5), ("elevation_rad", -2.0)])
def test_bad_engagement_values_are_refused(field, value):
    kwargs = dict(intensity_mw_sr=50.0, velocity_mps=500.0, range_m=2000.0, azimuth_rad=0.0, elevation_rad=0.0,
                  atmosphere=ATM5)
    kwargs[field] = value
    with pytest.raises(ValueError, match=field):
        Engagement(**kwargs)


@pytest.mark.parametrize("kwargs, name", [(dict(n_pixels=7), "n_pixels"), (dict(bit_depth=17), "bit_depth"),
                                          (dict(frame_period_s=0.0), "frame_period_s"), (dict(dark_cps=-1.0), "dark_cps")])
def test_bad_imager_settings_are_refused(kwargs, name):
    with pytest.raises(ValueError, match=name):
        im.Imager(**kwargs)


def test_ranges_beyond_the_table_are_refused(imager):
    far = Engagement(50.0, 500.0, table_for(ATM5).max_range_m * 1.5, 0.0, 0.0, ATM5)
    with pytest.raises(ValueError, match="range_m"):
        imager.expected_frame(far, 0.0)
