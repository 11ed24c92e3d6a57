"""The tour planner: the solver's open tours are the shortest, costs are path lengths around walls,
the goal is the tour's first viewpoint (not the nearest), and a kept goal resists small savings."""

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest

from l2e.evaluation.planners import make_planner
from l2e.explore.decision import make_decision_state
from l2e.explore.planners import NearestFrontier, NearestFrontierInformationGain
from l2e.explore.tour import (
    ROBOT,
    TourConfig,
    TourPlanner,
    _pairwise_lengths,
    solve_open_tour,
    tour_costs_m,
    tour_features,
    tour_length_m,
)
from l2e.explore.viewpoints import Viewpoint, ViewpointConfig
from tests.conftest import grid_from_ascii

# a known corridor, 6 m long at 0.1 m cells; a wall with one gap below the robot's row
CORRIDOR = "\n".join(["#" * 62, "#" + "." * 60 + "#", "#" + "." * 60 + "#", "#" * 62])
ROOMS = """
    ######################
    #..........#.........#
    #..........#.........#
    #..........#.........#
    #....................#
    #..........#.........#
    ######################
"""


def _decision_and_viewpoints(picture, robot_ij, cells):
    grid, _ = grid_from_ascii(picture, cell_size_m=0.1)
    decision = make_decision_state(grid, grid.ij_to_xy(*robot_ij), ViewpointConfig())
    viewpoints = [
        Viewpoint(
            (i, j),
            grid.ij_to_xy(i, j),
            10,
            decision.field.distance_to(i, j),
            (i, j),
            grid.ij_to_xy(i, j),
            np.zeros((0, 2), np.int64),
            0.1,
        )  # fmt: skip
        for i, j in cells
    ]
    viewpoints.sort(key=lambda v: v.distance_m)
    return decision, viewpoints


@pytest.mark.parametrize("n", [3, 5, 8])
def test_the_open_tour_is_the_shortest_of_all_orders(n):
    rng = np.random.default_rng(n)
    for _ in range(5):
        points = rng.uniform(0, 10, (n, 2))
        cost = np.hypot(*(points[:, None] - points[None]).transpose(2, 0, 1))
        order = solve_open_tour(cost)
        assert order[0] == ROBOT and sorted(order) == list(range(n))
        best = min(
            tour_length_m(cost, [ROBOT, *rest]) for rest in itertools.permutations(range(1, n))
        )
        assert tour_length_m(cost, order) == pytest.approx(best, rel=1e-3)


@pytest.mark.parametrize("seed", range(4))
def test_pairwise_lengths_equal_an_independent_dijkstra(seed):
    """The two-queue Dijkstra against scipy's on the same 8-connected graph: random walls, some
    cells cut off (inf), every pair of the upper triangle."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    rng = np.random.default_rng(seed)
    navigable = rng.random((23, 31)) > 0.3
    navigable[:, 20] = False  # a closed wall: the cells right of it are cut off from the left
    rows, cols = navigable.shape
    edges = []
    for di, dj in [(0, 1), (1, 0), (1, 1), (1, -1)]:
        for i, j in np.argwhere(navigable):
            a, b = i + di, j + dj
            if 0 <= a < rows and 0 <= b < cols and navigable[a, b]:
                edges.append((i * cols + j, a * cols + b, math.hypot(di, dj)))
    u, v, w = map(np.array, zip(*edges, strict=True))
    graph = coo_matrix((w, (u, v)), shape=(rows * cols,) * 2)
    free = np.argwhere(navigable)
    left, right = free[free[:, 1] < 20], free[free[:, 1] > 20]
    cells = np.concatenate([left[rng.choice(len(left), 8, replace=False)],
                            right[rng.choice(len(right), 4, replace=False)]])  # fmt: skip
    reference = dijkstra(graph, directed=False, indices=cells[:, 0] * cols + cells[:, 1])
    reference = reference[:, cells[:, 0] * cols + cells[:, 1]]
    ours = _pairwise_lengths(navigable, cells.astype(np.int64))
    upper = np.triu(np.ones((12, 12), dtype=bool))
    assert np.isinf(reference[upper]).any()
    np.testing.assert_allclose(ours[upper], reference[upper], rtol=1e-12)


def test_an_open_tour_on_a_symmetric_matrix_starts_at_the_robot_whatever_the_ends():
    # the robot in the middle of a line of points: the shortest open path goes to one end first
    # and then back past the robot to the other; the extra node must not let it start elsewhere
    xs = np.array([0.0, -1.0, -2.0, 3.0, 4.0, 5.0, -3.5])
    cost = np.abs(xs[:, None] - xs[None])
    order = solve_open_tour(cost)
    assert order[0] == ROBOT and sorted(order) == list(range(len(xs)))
    assert tour_length_m(cost, order) == pytest.approx(3.5 + 8.5)  # left end, then right end


def test_costs_are_path_lengths_around_the_wall():
    # the two viewpoints face each other through the wall, 0.5 m apart; the path goes down to
    # the gap three rows below and back up: 1 + 5 x sqrt(2) cells of 0.1 m (8-connected)
    decision, viewpoints = _decision_and_viewpoints(ROOMS, (4, 3), [(1, 9), (1, 14)])
    cost = tour_costs_m(decision, viewpoints, coarse_cell_m=0.1)
    assert cost.shape == (3, 3) and np.allclose(cost, cost.T)
    assert cost[0, 1] == pytest.approx(viewpoints[0].distance_m)
    straight_m = 0.5
    assert cost[1, 2] > straight_m + 0.25  # not through the wall
    assert cost[1, 2] == pytest.approx(0.1 * (1 + 5 * np.sqrt(2)))


def test_the_goal_is_the_first_of_the_tour_not_the_nearest():
    # the robot at column 20: one viewpoint 0.8 m to the left, two to the right at 0.3 m and 3 m.
    # Nearest first (right, right, back left) drives 0.3 + 2.7 + 3.8 m; left first 0.8 + 3.8 m.
    decision, viewpoints = _decision_and_viewpoints(CORRIDOR, (1, 21), [(1, 13), (1, 24), (1, 51)])
    assert NearestFrontier().select(viewpoints) == 0 and viewpoints[0].ij == (1, 24)
    planner = TourPlanner(TourConfig(detour_weight=math.inf, switch_margin_m=1.0))
    index = planner.select(viewpoints, None, decision)
    assert viewpoints[index].ij == (1, 13)
    assert [viewpoints[k].ij for k in planner.order] == [(1, 13), (1, 24), (1, 51)]


def test_a_kept_goal_stays_unless_a_new_tour_saves_the_margin():
    decision, viewpoints = _decision_and_viewpoints(CORRIDOR, (1, 21), [(1, 13), (1, 24), (1, 51)])
    right = next(k for k, v in enumerate(viewpoints) if v.ij == (1, 24))
    for margin_m, keeps in [(0.0, False), (1.0, True)]:
        # keeping the right goal (0.3 + 1.1 + 3.8 = 5.2 m) costs about 0.6 m more than the best tour
        planner = TourPlanner(TourConfig(detour_weight=math.inf, switch_margin_m=margin_m))
        planner._goal_xy_m = viewpoints[right].xy_m
        chosen = planner.select(viewpoints, None, decision)
        assert (chosen == right) is keeps


def test_the_tour_planner_needs_the_decision_and_names_bad_settings():
    with pytest.raises(ValueError, match="decision state"):
        TourPlanner().select([object(), object()])
    with pytest.raises(ValueError, match="detour weight"):
        make_planner("tour:-1")
    assert make_planner("tour:2.5").config.detour_weight == 2.5
    assert make_planner("tour:inf").config.detour_weight == float("inf")
    with pytest.raises(ValueError, match="solver_runs"):
        TourConfig(solver_runs=0)


def test_tour_features_give_each_viewpoints_place_and_the_cost_of_going_first():
    decision, viewpoints = _decision_and_viewpoints(CORRIDOR, (1, 21), [(1, 13), (1, 24), (1, 51)])
    position, extra_m = tour_features(decision, viewpoints)
    by_cell = {v.ij: (p, e) for v, p, e in zip(viewpoints, position, extra_m, strict=True)}
    assert by_cell[(1, 13)] == (0, 0.0)  # the tour's first costs nothing extra
    assert by_cell[(1, 24)][0] == 1 and by_cell[(1, 51)][0] == 2
    # going right first (0.3 m) and then back: 0.3 + 1.1 + 3.8 = 5.2 m against 4.6 m, give or
    # take the 0.2 m coarse cells the viewpoint-to-viewpoint legs are measured on
    assert by_cell[(1, 24)][1] == pytest.approx(0.6, abs=0.15)
    assert by_cell[(1, 51)][1] > by_cell[(1, 24)][1]


def test_the_env_fills_the_tour_columns_only_when_asked():
    from dataclasses import replace

    from l2e.explore.state import TOUR_COLUMNS
    from l2e.sim.env import ExplorationEnv, SimConfig

    plain = SimConfig(home="furnished_home_1", time_budget_s=30.0)
    for filled in (False, True):
        env = ExplorationEnv(replace(plain, state=replace(plain.state, tour_features=filled)))
        observation, _ = env.reset(seed=1)
        for _ in range(3):  # until several viewpoints are in view
            if len(env.decision.viewpoints) > 2:
                break
            observation, *_ = env.step(0)
        n = len(env.decision.viewpoints)
        columns = observation["viewpoints"][:n, TOUR_COLUMNS]
        assert columns.any() == filled
        if filled:
            assert sorted(columns[:, 0] * 10) == pytest.approx(list(range(n)))


def test_the_detour_weight_runs_from_nfig_to_the_plain_tour():
    # the far right viewpoint has a large frontier: NF+IG goes there; the plain tour goes left;
    # a detour weight in between trades NF+IG's score against what the detour adds to the tour
    decision, viewpoints = _decision_and_viewpoints(CORRIDOR, (1, 21), [(1, 13), (1, 24), (1, 51)])
    big = next(k for k, v in enumerate(viewpoints) if v.ij == (1, 51))
    viewpoints[big] = replace(viewpoints[big], frontier_size=20)  # 2 m of frontier at 0.1 m
    chosen = {
        weight: viewpoints[
            TourPlanner(TourConfig(detour_weight=weight)).select(viewpoints, None, decision)
        ].ij
        for weight in (0.0, 1.0, 3.0, math.inf)
    }
    assert chosen[0.0] == viewpoints[NearestFrontierInformationGain().select(viewpoints)].ij
    assert chosen[0.0] == (1, 51) and chosen[math.inf] == (1, 13)
    # NF+IG scores 9.2, 9.7 and 17.0 m (left, near right, far right); going first adds 0, about
    # 0.7 and 3.4 m to the tour: weight 1 still takes the big frontier (13.6 against 9.2), weight 3
    # goes left (9.2 against 7.6 and 6.8)
    assert chosen[1.0] == (1, 51) and chosen[3.0] == (1, 13)
