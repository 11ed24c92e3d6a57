"""The rule-based planners: NF, IG, NF+IG and RS pick by their scores."""

import numpy as np
import pytest

from l2e.explore.planners import (
    InformationGain,
    NearestFrontier,
    NearestFrontierInformationGain,
    RandomSample,
    nfig_scores,
)
from l2e.explore.viewpoints import Viewpoint


def _viewpoint(distance_m, frontier_size, cell_size_m=0.05):
    return Viewpoint(
        (0, 0), (0.0, 0.0), frontier_size, distance_m, (0, 0), (0.0, 0.0), np.zeros((0, 2)),
        cell_size_m,
    )  # fmt: skip


VIEWPOINTS = [_viewpoint(1.0, 10), _viewpoint(3.0, 100), _viewpoint(2.0, 40)]


def test_baselines_pick_by_their_scores():
    assert NearestFrontier().select(VIEWPOINTS) == 0
    assert InformationGain().select(VIEWPOINTS) == 1
    # lambda in metres of travel per metre of frontier (cells x 0.05 m)
    assert NearestFrontierInformationGain(0.1).select(VIEWPOINTS) == 0  # 0.05-1, 0.5-3, 0.2-2
    assert NearestFrontierInformationGain(2.0).select(VIEWPOINTS) == 1  # 1-1, 10-3, 4-2
    assert NearestFrontierInformationGain().lambda_m == 10.0  # the tuned default


def test_nfig_measures_the_frontier_in_metres_of_the_grid_it_was_found_on():
    np.testing.assert_allclose(nfig_scores(VIEWPOINTS, 2.0), [0.0, 7.0, 2.0])
    coarse = [_viewpoint(1.0, 10, cell_size_m=0.1), _viewpoint(3.0, 20, cell_size_m=0.1)]
    np.testing.assert_allclose(nfig_scores(coarse, 2.0), [1.0, 1.0])  # 2 m and 4 m of frontier


@pytest.mark.parametrize("lambda_m", [-5.0, -0.5, float("nan"), float("inf")])
def test_nfig_refuses_a_weight_that_is_not_a_number_from_zero_up(lambda_m):
    with pytest.raises(ValueError, match="lambda must be a number >= 0"):
        NearestFrontierInformationGain(lambda_m)


def test_random_sample_is_seeded():
    planner = RandomSample()
    planner.reset(3)
    first = [planner.select(VIEWPOINTS) for _ in range(20)]
    planner.reset(3)
    assert [planner.select(VIEWPOINTS) for _ in range(20)] == first
    assert len(set(first)) == 3


@pytest.mark.parametrize("lambda_m", [0.0, 0.5])
def test_nfig_takes_any_weight_from_zero_up_and_at_zero_is_nf(lambda_m):
    planner = NearestFrontierInformationGain(lambda_m)
    assert planner.lambda_m == lambda_m
    if lambda_m == 0.0:
        assert planner.select(VIEWPOINTS) == NearestFrontier().select(VIEWPOINTS)


@pytest.mark.parametrize(
    "rule", [NearestFrontier, InformationGain, NearestFrontierInformationGain, RandomSample]
)
def test_the_rules_read_neither_the_state_image_nor_its_features(rule):
    # so evaluation skips computing them for a rule (l2e.evaluation.episode.evaluation_env)
    planner = rule()
    assert (planner.reads_observation, planner.path_in_image, planner.tour_in_state) == (
        False,
        False,
        False,
    )
    assert planner.image_size_px is None
