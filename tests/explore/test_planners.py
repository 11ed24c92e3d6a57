import numpy as np
import pytest

from l2e.evaluation.planners import make_planner
from l2e.explore.viewpoints import Viewpoint


def _viewpoint(distance_m, frontier_size):
    return Viewpoint(
        (0, 0), (0.0, 0.0), frontier_size, distance_m, (0, 0), (0.0, 0.0), np.zeros((0, 2))
    )


VIEWPOINTS = [_viewpoint(1.0, 10), _viewpoint(3.0, 100), _viewpoint(2.0, 40)]


def test_baselines_pick_by_their_scores():
    assert make_planner("nf").select(VIEWPOINTS) == 0
    assert make_planner("ig").select(VIEWPOINTS) == 1
    # lambda in metres per metre of frontier (cells x 0.05 m)
    assert make_planner("nfig:0.1").select(VIEWPOINTS) == 0  # 0.05-1, 0.5-3, 0.2-2
    assert make_planner("nfig:2").select(VIEWPOINTS) == 1  # 1-1, 10-3, 4-2
    assert make_planner("nfig").lambda_m == 10.0  # the tuned default


def test_random_sample_is_seeded():
    planner = make_planner("rs")
    planner.reset(3)
    first = [planner.select(VIEWPOINTS) for _ in range(20)]
    planner.reset(3)
    assert [planner.select(VIEWPOINTS) for _ in range(20)] == first
    assert len(set(first)) == 3


def test_bad_planner_names():
    with pytest.raises(ValueError, match="unknown planner 'nff'; did you mean 'nf'"):
        make_planner("nff")
    with pytest.raises(ValueError, match="lambda must be a number"):
        make_planner("nfig:abc")
