"""The fusion node's AOA cells (hysteresis, wrap, bad AOAs) and its model cache (built once on a
thread, least recently used dropped, a build's error surfacing)."""
import math
import threading

import pytest

from tti_estimator.aoa_models import AoaCell, ModelCache


def test_the_cell_moves_only_when_the_aoa_strays_three_quarters_of_a_step():
    cell = AoaCell(2.0)
    assert cell.cell == (0.0, 0.0)
    assert not cell.observe(1.4, -1.4) and cell.cell == (0.0, 0.0)  # within 1.5 deg of the centre
    assert cell.observe(1.6, 0.0) and cell.cell == (2.0, 0.0)  # out: the nearest grid point
    assert not cell.observe(0.6, 0.0) and cell.cell == (2.0, 0.0)  # back over the edge: stays (no flip-flop)
    assert cell.observe(0.4, 0.0) and cell.cell == (0.0, 0.0)
    assert cell.observe(25.3, -15.2) and cell.cell == (26.0, -16.0)


def test_azimuth_wraps_at_180_deg_and_grid_0_keeps_boresight():
    cell = AoaCell(2.0)
    assert cell.observe(179.5, 0.0) and cell.cell == (-180.0, 0.0)
    assert not cell.observe(-179.5, 0.0) and not cell.observe(178.7, 0.0)
    boresight = AoaCell(0.0)
    assert not boresight.observe(30.0, -10.0) and boresight.cell == (0.0, 0.0)


@pytest.mark.parametrize("aoa", [(math.nan, 0.0), (0.0, math.inf), (181.0, 0.0), (0.0, -90.5)])
def test_an_aoa_that_is_not_finite_or_out_of_range_is_refused_and_the_cell_stays(aoa):
    cell = AoaCell(2.0)
    cell.observe(10.0, 10.0)
    with pytest.raises(ValueError, match="AOA"):
        cell.observe(*aoa)
    assert cell.cell == (10.0, 10.0)


def test_models_are_built_once_on_a_thread_and_the_least_recently_used_goes():
    built = []

    def build(az, el):
        built.append(((az, el), threading.current_thread() is threading.main_thread()))
        return {"aoa": (az, el)}

    cache = ModelCache(build, kept=2)
    try:
        cache.prepare((0.0, 0.0))
        cache.prepare((0.0, 0.0))
        first = cache.get((0.0, 0.0))
        assert first == {"aoa": (0.0, 0.0)} and cache.get((0.0, 0.0)) is first
        cache.get((2.0, 0.0))
        cache.get((0.0, 0.0))  # now the most recently used
        cache.get((4.0, 0.0))  # drops (2, 0)
        assert cache.get((0.0, 0.0)) is first
        cache.get((2.0, 0.0))  # built again
        assert [key for key, _ in built] == [(0.0, 0.0), (2.0, 0.0), (4.0, 0.0), (2.0, 0.0)]
        assert not any(on_main for _, on_main in built)
    finally:
        cache.shutdown()


def test_a_failed_build_raises_where_the_model_is_needed():
    cache = ModelCache(lambda az, el: 1 / 0)
    try:
        cache.prepare((0.0, 0.0))
        with pytest.raises(ZeroDivisionError):
            cache.get((0.0, 0.0))
    finally:
        cache.shutdown()
