"""AOA estimation and ring sums over all six sensors, at sensor edges and corners too."""
import math

import numpy as np
import pytest

from tti_core.physics.atmosphere import Atmosphere
from tti_core.physics.engagement import Engagement
from tti_core.physics.imager import Imager
from tti_core.streams.rings import ANCHOR_MARGIN_PITCHES, BACKGROUND_ANNULUS_PITCHES, CENTROID_RADIUS_PITCHES, \
    RingGeometry, _median, check_radii, estimate_aoa
from tti_core.physics.sensor import SensorArray, unit_from_az_el

CLEAR = Atmosphere(10.0, 50.0, "maritime")
CORNER_EL = math.atan(1 / math.sqrt(2))


@pytest.fixture(scope="module")
def imager():
    return Imager()


def aoa_cases():
    rng = np.random.default_rng(2024)
    random = [(rng.uniform(-math.pi, math.pi), math.asin(rng.uniform(-1, 1))) for _ in range(6)]
    edges = [(math.pi / 4, 0.0), (0.0, math.pi / 4), (-3 * math.pi / 4, -0.3), (math.pi / 2, -math.pi / 4 + 1e-3)]
    corners = [(math.pi / 4, CORNER_EL), (-math.pi / 4, -CORNER_EL), (3 * math.pi / 4 + 0.002, CORNER_EL - 0.003)]
    return random + edges + corners + [(0.0, 0.0), (0.0, math.pi / 2)]


@pytest.mark.parametrize("az, el", aoa_cases())
def test_aoa_error_is_under_half_a_pixel_for_bright_sources(imager, az, el):
    engagement = Engagement(500.0, 500.0, 800.0, az, el, CLEAR)
    frame = imager.noisy_frame(engagement, 0.0, np.random.default_rng(abs(hash((az, el))) % 2**32))
    estimate = estimate_aoa(frame.counts)
    truth = unit_from_az_el(az, el)
    error = math.acos(min(1.0, float(estimate.unit @ truth)))
    assert estimate.detected
    assert error < 0.5 * float(imager.sensor.local_pitch_rad(truth))


def test_no_source_is_flagged():
    counts = np.random.default_rng(3).poisson(0.2, size=(6, 64, 64)).astype(np.uint16)
    assert not estimate_aoa(counts).detected


def test_ring_sums_are_exact_integer_sums_of_member_pixels():
    sensor = SensorArray(64)
    geometry = RingGeometry(sensor)
    rng = np.random.default_rng(4)
    counts = rng.integers(0, 65535, size=sensor.shape, dtype=np.uint16)
    aoa = unit_from_az_el(math.pi / 4, CORNER_EL)  # a corner: rings span three sensors
    result = geometry.ring_sums(counts, aoa)
    angle = np.degrees(np.arccos(np.clip(sensor.flat_unit_vectors @ aoa, -1, 1)))
    flat = counts.reshape(-1).astype(np.int64)
    for i, (lo, hi) in enumerate([(0, 2.5), (2.5, 14), (14, 45)]):
        member = (angle >= lo) & (angle < hi)
        assert result.sums[i] == flat[member].sum() and result.pixels[i] == member.sum()
    assert result.window_sum == flat[angle < 10].sum()
    assert result.sums.dtype == np.int64
    faces = np.unique(np.flatnonzero(angle < 14) // 64**2)
    assert set(faces) == {0, 2, 4}


def random_directions(rng, n):
    """n uniform directions on the sphere and the sensor corners (where three sensors meet)."""
    units = rng.normal(size=(n, 3))
    corners = [unit_from_az_el(math.pi / 4, CORNER_EL), unit_from_az_el(-3 * math.pi / 4, -CORNER_EL)]
    return list(units / np.linalg.norm(units, axis=1, keepdims=True)) + corners


def edge_anchor(sensor, aoa):
    """The pixel farthest from aoa whose cached set still serves it (within its anchor margin)."""
    cosines = sensor.flat_unit_vectors @ aoa
    served = np.flatnonzero(cosines >= np.cos(ANCHOR_MARGIN_PITCHES * sensor.pitch_rad))
    return int(served[np.argmin(cosines[served])])


@pytest.mark.parametrize("n_pixels, radii_deg, window_deg", [
    (8, (2.5, 14.0, 45.0), 10.0), (13, (5.0, 30.0), 20.0), (100, (2.5, 14.0, 45.0), 10.0),
    (64, (10.0, 90.0, 170.0), 175.0)])
def test_ring_sums_from_the_pixels_in_reach_equal_those_over_every_pixel(n_pixels, radii_deg, window_deg):
    """Only pixels whose tiles are within reach are read (from the anchor pixel's cached set, or
    the AOA's own when the anchor is far): the sums are those of the rule over every pixel."""
    sensor = SensorArray(n_pixels)
    geometry = RingGeometry(sensor, radii_deg, window_deg)
    rng = np.random.default_rng(n_pixels)
    for aoa in random_directions(rng, 6):
        counts = rng.integers(0, 65535, size=sensor.shape, dtype=np.uint16)
        ring, window = geometry.membership(aoa)
        flat = counts.reshape(-1).astype(np.int64)
        expected = [flat[ring == i].sum() for i in range(geometry.n_rings)]
        pixels = [np.count_nonzero(ring == i) for i in range(geometry.n_rings)]
        near = int(sensor.flat_index(aoa))
        far = int(sensor.flat_index(-aoa))
        edge = edge_anchor(sensor, aoa)
        # no anchor, its cache filled, a far one, the cache reused, one near the edge of its margin
        for anchor in (None, near, far, near, edge):
            result = geometry.ring_sums(counts, aoa, anchor=anchor)
            assert list(result.sums) == expected and list(result.pixels) == pixels
            assert result.window_sum == flat[window].sum() and result.window_pixels == np.count_nonzero(window)


def aoa_over_every_pixel(counts, sensor):
    """estimate_aoa's rule applied to every pixel of the frame (no tiles)."""
    flat = counts.reshape(-1).astype(float)
    units = sensor.flat_unit_vectors
    peak = int(np.argmax(flat))
    cosines = units @ units[peak]
    inner, outer = np.cos(np.multiply(BACKGROUND_ANNULUS_PITCHES, sensor.pitch_rad))
    background = float(np.median(flat[(cosines <= inner) & (cosines > outer)]))
    near = np.flatnonzero(cosines > np.cos(CENTROID_RADIUS_PITCHES * sensor.pitch_rad))
    direction = np.maximum(flat[near] - background, 0.0) @ units[near]
    return peak, background, direction / np.linalg.norm(direction)


@pytest.mark.parametrize("n_pixels", [8, 13, 128])
def test_aoa_from_the_pixels_near_the_peak_equals_that_over_every_pixel(imager, n_pixels):
    sensor = SensorArray(n_pixels)
    rng = np.random.default_rng(7 + n_pixels)
    for aoa in random_directions(rng, 6):
        counts = rng.poisson(2.0, size=sensor.shape)
        counts.reshape(-1)[sensor.flat_index(aoa)] += 300
        estimate = estimate_aoa(counts)
        peak, background, unit = aoa_over_every_pixel(counts, sensor)
        assert (estimate.peak_index, estimate.background_counts) == (peak, background)
        np.testing.assert_allclose(estimate.unit, unit, rtol=0, atol=1e-14)


def test_ring_areas_match_their_solid_angles():
    sensor = SensorArray(128)
    geometry = RingGeometry(sensor)
    omega = sensor.solid_angles.reshape(-1)
    for az, el in [(0.3, 0.1), (math.pi / 4, CORNER_EL)]:
        ring, window = geometry.membership(unit_from_az_el(az, el))
        edges = np.radians([0, 2.5, 14, 45])
        for i in range(3):
            exact = 2 * math.pi * (math.cos(edges[i]) - math.cos(edges[i + 1]))
            # pixel-centre membership: the inner ring holds only ~30-110 pixels (quantisation)
            assert omega[ring == i].sum() == pytest.approx(exact, rel=0.1 if i == 0 else 0.01)
        assert omega[window].sum() == pytest.approx(2 * math.pi * (1 - math.cos(math.radians(10))), rel=0.01)


def test_saturation_flag_only_for_pixels_inside():
    sensor = SensorArray(32)
    geometry = RingGeometry(sensor)
    aoa = unit_from_az_el(0.0, 0.0)
    counts = np.zeros(sensor.shape, dtype=np.uint16)
    counts[1, 5, 5] = 65535  # the -x sensor: far outside the rings
    assert not geometry.ring_sums(counts, aoa, full_scale=65535).saturated
    counts[0, 16, 16] = 65535
    assert geometry.ring_sums(counts, aoa, full_scale=65535).saturated


@pytest.mark.parametrize("radii", [(14.0, 2.5, 45.0), (-1.0, 5.0), (2.5, 14.0, 200.0), ()])
def test_bad_radii_are_refused(radii):
    with pytest.raises(ValueError, match="radii_deg"):
        RingGeometry(SensorArray(16), radii_deg=radii)
    with pytest.raises(ValueError, match="radii_deg"):
        check_radii("radii_deg", radii)


def test_custom_radii_and_frame_shape_checks():
    geometry = RingGeometry(SensorArray(16), radii_deg=(5.0, 30.0), window_radius_deg=20.0)
    assert geometry.n_rings == 2
    with pytest.raises(ValueError, match="shape"):
        geometry.ring_sums(np.zeros((6, 8, 8)), [1, 0, 0])
    with pytest.raises(ValueError, match="shape"):
        estimate_aoa(np.zeros((5, 8, 8)))


def test_the_median_of_the_background_is_numpys():
    rng = np.random.default_rng(11)
    for k in (1, 2, 7, 8, 101, 144):
        values = rng.poisson(3.0, size=k).astype(float)
        assert _median(values) == np.median(values)
