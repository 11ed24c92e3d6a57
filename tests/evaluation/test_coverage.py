"""Coverage-time metrics: T90 / T99 interpolate between decisions and are None when never reached;
the AUC is the mean coverage over the budget, holding the last value after an early finish."""

import pytest

from l2e.evaluation.coverage import coverage_auc, time_to_coverage_s


def test_time_to_a_level_interpolates_between_the_decisions_around_it():
    curve = [(0.0, 0.0), (10.0, 0.5), (20.0, 0.95), (30.0, 1.0)]
    assert time_to_coverage_s(curve, 0.9) == pytest.approx(10.0 + 10.0 * 0.4 / 0.45)
    assert time_to_coverage_s(curve, 0.99) == pytest.approx(20.0 + 10.0 * 0.04 / 0.05)
    assert time_to_coverage_s(curve, 0.0) == 0.0


def test_a_level_never_reached_is_none_not_the_budget():
    assert time_to_coverage_s([(0.0, 0.1), (300.0, 0.89)], 0.9) is None
    assert time_to_coverage_s([], 0.9) is None


def test_auc_is_the_mean_coverage_over_the_budget():
    # a straight rise from 0 to 1 over the whole budget: mean 0.5
    assert coverage_auc([(0.0, 0.0), (100.0, 1.0)], 100.0) == pytest.approx(0.5)
    # done at 50 s: the last coverage holds to the budget, so finishing sooner scores higher
    early = coverage_auc([(0.0, 0.0), (50.0, 1.0)], 100.0)
    assert early == pytest.approx(0.75)
    assert early > coverage_auc([(0.0, 0.0), (100.0, 1.0)], 100.0)
    # decisions past the budget (the last one overshoots it) do not count
    assert coverage_auc([(0.0, 0.0), (100.0, 1.0), (101.0, 1.0)], 100.0) == pytest.approx(0.5)
