"""The one registry of estimators (issue 22): one name of each kind per estimator, and every
place that runs estimators takes its names from it."""
import pytest

from tti_core.estimators import registry
from tti_core.evaluation.estimators import CALLS, ESTIMATORS


def test_each_estimator_has_one_method_one_key_and_at_most_one_pipeline_name():
    entries = registry.ENTRIES
    for names in ([e.method for e in entries], [e.key for e in entries],
                  [e.pipeline_name for e in entries if e.pipeline_name is not None]):
        assert len(set(names)) == len(names), names
    assert {e.family for e in entries} == {"param_match", "curve_fit", "joint"}
    assert {e.stream for e in entries} <= {"rings", "window", "both"}
    assert all(e.method == f"{e.family}/{e.variant}" for e in entries)


def test_each_family_lists_its_node_default_first():
    assert [registry.family(f)[0].method for f in ("param_match", "curve_fit", "joint")] == \
        ["param_match/continuous", "curve_fit/continuous", "joint/continuous"]


def test_an_unknown_family_is_refused_by_name():
    with pytest.raises(ValueError, match="family = 'fusion' is not accepted"):
        registry.family("fusion")


def test_campaigns_run_every_registered_estimator_under_its_key():
    assert set(CALLS) == set(registry.BY_METHOD)
    assert set(ESTIMATORS) == {e.key for e in registry.ENTRIES}
    for key, est in ESTIMATORS.items():
        entry = registry.BY_METHOD[est.method]
        assert (est.key, est.stream, est.label, est.thesis) == (key, entry.stream, entry.label, entry.thesis)
