"""GoalExplorer: the decisions of a robot that drives itself, on maps the simulator's sensor made
(a real pymunk world) and on hand-drawn ones."""

import math
from dataclasses import replace

import numpy as np
import pytest

from l2e.explore.goals import LOOK_AROUND_RAD, GoalExplorer, GoalExplorerConfig
from l2e.explore.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from l2e.explore.planners import NearestFrontier, Planner
from l2e.explore.viewpoints import ViewpointConfig
from l2e.sim.rangefinder import SENSOR_PROFILES, Rangefinder
from l2e.sim.robot import RobotConfig
from l2e.sim.simulated_robot import SimulatedRobot
from l2e.sim.world import HomeWorld
from tests.conftest import two_room_plan, u_corridor

ROBOT = RobotConfig()
CONFIG = GoalExplorerConfig(robot_radius_m=ROBOT.radius_m, stuck_timeout_s=4.0, look_around_s=3.0)


def _sensed(start) -> tuple[OccupancyGrid, tuple]:
    plan = two_room_plan()
    world = HomeWorld(plan, ROBOT, start)
    grid = OccupancyGrid(plan.bounds_m(), 0.05, inflation_radius_m=ROBOT.radius_m + 0.08,
                         traversed_radius_m=ROBOT.radius_m + 0.05)  # fmt: skip
    SimulatedRobot(world, Rangefinder(SENSOR_PROFILES["narrow"]), grid).sense()
    return grid, world.robot.pose


class Farthest(Planner):
    name = "farthest"

    def select(self, viewpoints, observation=None, decision=None):
        return int(np.argmax([v.distance_m for v in viewpoints]))


def test_the_goal_is_the_planners_viewpoint_facing_its_frontier():
    grid, pose = _sensed((1.0, 1.5, 0.0))  # facing the door: viewpoints at once
    decision = GoalExplorer(CONFIG, NearestFrontier()).decide(grid, pose, 0.0)
    nearest = min(decision.state.viewpoints, key=lambda v: v.distance_m)
    assert decision.goal == (*nearest.xy_m, nearest.heading_to_frontier_rad)
    assert decision.index == decision.state.viewpoints.index(nearest) and not decision.done
    if len(decision.state.viewpoints) > 1:
        other = GoalExplorer(CONFIG, Farthest()).decide(grid, pose, 0.0)
        assert other.goal[:2] != decision.goal[:2]


def test_a_goal_with_no_progress_is_blacklisted_after_the_stuck_timeout():
    grid, pose = _sensed((1.0, 1.5, 0.0))
    explorer = GoalExplorer(CONFIG, NearestFrontier())
    first = explorer.decide(grid, pose, 0.0).goal
    for t in (1.0, 2.0, 3.0):  # the same map and pose: no new area, no approach
        assert explorer.decide(grid, pose, t).goal == first and explorer.blacklist == []
    later = explorer.decide(grid, pose, 4.0)
    # blacklisted at 4 s; the next decision picks another viewpoint, or (if that was the only
    # one) clears the blacklist and tries it again rather than stopping with frontiers left
    assert explorer.blacklist == [first[:2]] or (later.goal == first and explorer.blacklist == [])
    assert not later.done


def test_progress_restarts_the_stuck_clock():
    grid, pose = _sensed((1.0, 1.5, 0.0))
    explorer = GoalExplorer(CONFIG, NearestFrontier())
    goal = explorer.decide(grid, pose, 0.0).goal
    nearer = (pose[0] + 0.6 * (goal[0] - pose[0]), pose[1] + 0.6 * (goal[1] - pose[1]), pose[2])
    explorer.decide(grid, nearer, 3.0)
    assert explorer.goal.progress_s == 3.0
    explorer.decide(grid, nearer, 6.0)  # 3 s without progress since: not yet stuck
    assert explorer.blacklist == []


def _frontiers_without_viewpoints():
    """A free box in unknown space, and viewpoint rules that no cell meets: frontiers, no viewpoint."""
    grid = OccupancyGrid((0, 0, 4, 4), 0.05, inflation_radius_m=0.25)
    cells = np.full(grid.shape, UNKNOWN, dtype=np.int8)
    cells[28:52, 28:52] = FREE
    grid.set_cells(cells)
    config = replace(
        CONFIG, viewpoints=ViewpointConfig(min_frontier_distance_m=2.0, max_search_radius_m=0.5)
    )
    return grid, config


def test_with_no_viewpoint_it_turns_on_the_spot_for_a_while_then_gives_up():
    grid, config = _frontiers_without_viewpoints()
    pose = (2.0, 2.0, 0.5)
    explorer = GoalExplorer(config, NearestFrontier())
    for t in (10.0, 11.0, 12.0):  # look_around_s = 3 s from the first such decision
        decision = explorer.decide(grid, pose, t)
        assert decision.state.frontiers and not decision.state.viewpoints
        assert decision.reason == "look around" and not decision.done
        assert decision.goal == pytest.approx((2.0, 2.0, 0.5 + LOOK_AROUND_RAD))
    ended = explorer.decide(grid, pose, 13.0)
    assert ended.done and ended.goal is None
    assert ended.reason == "no reachable viewpoint (1 frontiers left)"


def test_at_the_start_it_looks_around_even_with_no_frontier_in_view():
    grid, pose = _sensed((0.4, 0.4, 1.25 * math.pi))  # in a corner, facing it: nothing to plan on
    explorer = GoalExplorer(CONFIG, NearestFrontier())
    first = explorer.decide(grid, pose, 0.0)
    assert first.reason == "look around" and not first.state.frontiers
    assert explorer.decide(grid, pose, 1.0).done  # later, with still nothing, it stops


def test_a_map_with_no_frontier_left_is_done():
    grid = OccupancyGrid((0, 0, 2, 2), 0.05)
    cells = np.full(grid.shape, FREE, dtype=np.int8)
    cells[[0, -1], :] = OCCUPIED
    cells[:, [0, -1]] = OCCUPIED
    grid.set_cells(cells)
    explorer = GoalExplorer(CONFIG, NearestFrontier())
    # the first decision looks around whatever the map (Explorer.start does), the next one ends
    assert explorer.decide(grid, (1.0, 1.0, 0.0), 0.0).reason == "look around"
    decision = explorer.decide(grid, (1.0, 1.0, 0.0), 1.0)
    assert decision.done and decision.goal is None
    assert decision.reason == "exploration complete: no frontier left"


class Reader(Planner):
    name = "reader"
    reads_observation = True

    def __init__(self):
        self.seen = []

    def select(self, viewpoints, observation=None, decision=None):
        self.seen.append(observation)
        return 0


def test_only_planners_that_read_the_state_get_it_built():
    grid, pose = _sensed((1.0, 1.5, 0.0))
    built = []

    def observe(grid, pose, state, goal_xy_m):
        built.append(goal_xy_m)
        return {"marker": len(built)}

    reader = Reader()
    explorer = GoalExplorer(CONFIG, reader, observe)
    explorer.decide(grid, pose, 0.0)
    first_goal = explorer.goal_xy_m
    explorer.decide(grid, pose, 1.0)
    assert reader.seen == [{"marker": 1}, {"marker": 2}]
    assert built == [None, first_goal]  # the goal being driven to, once there is one
    GoalExplorer(CONFIG, NearestFrontier(), observe).decide(grid, pose, 0.0)
    assert len(built) == 2


def test_invalid_configs_are_refused():
    with pytest.raises(ValueError):
        GoalExplorerConfig(robot_radius_m=0.0)
    with pytest.raises(ValueError):
        GoalExplorerConfig(robot_radius_m=0.2, stuck_timeout_s=-1)


@pytest.mark.parametrize("along", [True, False])
def test_a_goal_round_a_wall_is_kept_while_the_way_to_it_shrinks_if_measured_along_it(along):
    _, grid = u_corridor(ROBOT.radius_m + 0.08)
    explorer = GoalExplorer(replace(CONFIG, progress_along_path=along), NearestFrontier())
    first = explorer.decide(grid, (0.6, 0.75, 0.0), 0.0).goal
    lost = []
    for second in range(1, 9):  # driving right along the lower corridor: away from the goal
        decision = explorer.decide(grid, (0.6 + 0.25 * second, 0.75, 0.0), float(second))
        lost.append(
            decision.goal is None or decision.goal[:2] != first[:2] or explorer.goal is None
        )
    if along:  # nearer along the way every second: kept, its clock restarted each time
        assert not any(lost) and explorer.blacklist == [] and explorer.goal.progress_s == 8.0
    else:  # the straight line grew: blacklisted on the way (then a look around)
        assert any(lost)


class Alternating(Planner):
    """Each decision the viewpoint of the other of two goals (the first two it is offered)."""

    name = "alternating"

    def __init__(self) -> None:
        self.goals: list[tuple[float, float]] = []

    def select(self, viewpoints, observation=None, decision=None):
        here = [v.xy_m for v in viewpoints]
        if not self.goals:
            self.goals = here[:2]
        self.goals.reverse()
        return here.index(self.goals[0]) if self.goals[0] in here else 0


@pytest.mark.parametrize("keep", [False, True])
def test_goals_returned_to_keep_their_stuck_clocks_only_when_asked(keep):
    grid, pose = _sensed((1.0, 1.0, 0.0))  # two viewpoints in view; the map and pose never change
    config = replace(CONFIG, keep_returned_goal_clocks=keep)
    explorer = GoalExplorer(config, Alternating())
    blacklisted_at = None
    for t in range(8):
        explorer.decide(grid, pose, float(t))
        if explorer.blacklist and blacklisted_at is None:
            blacklisted_at = t
    # fresh clocks: each goal's clock restarts every other decision and neither is ever stuck;
    # kept clocks: the goal first chosen at 0 s is stuck at its first check after 4 s, at 5 s
    assert blacklisted_at == (5 if keep else None)
