"""One decision's candidates on ASCII grids: sorted by path distance, blacklist, cap, dead ends."""

import pytest

from l2e.explore.decision import make_decision_state
from l2e.explore.viewpoints import ViewpointConfig
from tests.conftest import grid_from_ascii

# a corridor with unknown space at both ends; the robot stands nearer the left end
CORRIDOR = """
    ##################################
    ?...R............................?
    ?................................?
    ?................................?
    ##################################
"""
CONFIG = ViewpointConfig(min_frontier_cells=2, min_frontier_distance_m=0.1, max_search_radius_m=1.0)


def _decision(picture=CORRIDOR, config=CONFIG, blacklist=()):
    grid, robot_ij = grid_from_ascii(picture, cell_size_m=0.1)
    return make_decision_state(grid, grid.ij_to_xy(*robot_ij), config, list(blacklist)), grid


def test_viewpoints_are_sorted_by_path_distance_and_see_their_frontier():
    decision, grid = _decision()
    assert len(decision.frontiers) == 2 and len(decision.viewpoints) == 2
    left, right = decision.viewpoints
    assert left.distance_m < right.distance_m
    robot_x = grid.ij_to_xy(1, 4)[0]
    assert left.xy_m[0] <= robot_x < right.xy_m[0]  # one towards each end
    for viewpoint in decision.viewpoints:
        assert viewpoint.frontier_size == 3  # the three cells of one end
        assert viewpoint.distance_m == pytest.approx(decision.field.distance_to(*viewpoint.ij))


def test_a_viewpoint_near_a_blacklisted_goal_is_dropped():
    decision, _ = _decision()
    left = decision.viewpoints[0]
    near = (left.xy_m[0] + 0.2, left.xy_m[1])  # within blacklist_radius_m (0.3 m)
    blacklisted, _ = _decision(blacklist=[near])
    assert [v.ij for v in blacklisted.viewpoints] == [decision.viewpoints[1].ij]
    far = (left.xy_m[0] + 0.5, left.xy_m[1])
    assert len(_decision(blacklist=[far])[0].viewpoints) == 2


def test_only_the_nearest_max_viewpoints_are_kept():
    capped = ViewpointConfig(**{**CONFIG.__dict__, "max_viewpoints": 1})
    decision, _ = _decision(config=capped)
    assert len(decision.frontiers) == 2 and len(decision.viewpoints) == 1
    assert decision.viewpoints[0].ij == _decision()[0].viewpoints[0].ij


@pytest.mark.parametrize(
    "picture",
    [
        "#####\n#R..#\n#####",  # fully known: nothing left to explore
        "?????\n??R??\n?????",  # the robot on a free cell in the unknown: nowhere to drive
    ],
)
def test_no_candidates_when_nothing_can_be_explored(picture):
    decision, _ = _decision(picture)
    assert decision.viewpoints == []


def test_a_robot_on_an_occupied_cell_plans_from_the_nearest_navigable_one():
    # a pose inside the top wall (a map cell marked after the robot went by): explore_lite's
    # "descending search in case initialized on non-free cell", not an empty decision
    grid, _ = grid_from_ascii(CORRIDOR, cell_size_m=0.1)
    decision = make_decision_state(grid, grid.ij_to_xy(0, 5), CONFIG)
    assert decision.field.source_ij == (1, 5)
    assert len(decision.viewpoints) == 2
