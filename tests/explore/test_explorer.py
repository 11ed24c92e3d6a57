"""The Explorer on a real pymunk world: goals, the stuck clock and its blacklist, turning, retries,
the retrace out of a pocket."""

import math

import numpy as np

from l2e.explore.explorer import (
    PROGRESS_AREA_M2,
    TRAIL_SPACING_M,
    Explorer,
    ExplorerConfig,
    Goal,
    GoalClocks,
    trail_back,
)
from l2e.explore.grid import OccupancyGrid
from l2e.explore.navigation import NavigationConfig
from l2e.explore.viewpoints import ViewpointConfig
from l2e.sim.floorplan import PlanBuilder
from l2e.sim.rangefinder import SENSOR_PROFILES, Rangefinder
from l2e.sim.robot import RobotConfig
from l2e.sim.simulated_robot import SimulatedRobot
from l2e.sim.world import HomeWorld
from tests.conftest import two_room_plan, u_corridor

ROBOT = RobotConfig()


class StuckWheels(SimulatedRobot):
    """The simulated robot with wheels that do not turn: every command is dropped."""

    def drive(self, v_mps: float, w_radps: float) -> None:
        super().drive(0.0, 0.0)


def _explorer(robot_class=SimulatedRobot, start=(1.0, 1.5, 0.0), deadline_s=math.inf, **config):
    plan = two_room_plan()
    world = HomeWorld(plan, ROBOT, start)
    grid = OccupancyGrid(plan.bounds_m(), 0.05, inflation_radius_m=ROBOT.radius_m + 0.08,
                         traversed_radius_m=ROBOT.radius_m + 0.05)  # fmt: skip
    robot = robot_class(world, Rangefinder(SENSOR_PROFILES["narrow"]), grid)
    robot.sense()
    config = ExplorerConfig(
        ROBOT.radius_m, ROBOT.max_speed_mps, ROBOT.max_angular_speed_radps, **config
    )
    return Explorer(grid, robot, config, deadline_s), world


def test_a_goal_that_brings_no_progress_is_blacklisted_after_the_stuck_timeout():
    explorer, world = _explorer(StuckWheels, start=(1.0, 1.5, 0.0))
    explorer.start()  # facing the door, the narrow sensor sees a frontier with a viewpoint at once
    (goal,) = [v.xy_m for v in explorer.decision.viewpoints]
    for second in (1, 2, 3):  # no new area and no nearer for 3 s: not yet stuck (timeout 4 s)
        explorer.go_to(0)
        assert explorer.goal.xy_m == goal and explorer.goal.progress_s == 0.0
        assert world.time_s == second
    explorer.go_to(0)
    # stuck at 4 s: blacklisted, so no goal; with no other viewpoint the robot tried to look
    # around (a full turn, 8 s, that its wheels did not make), then tried the blacklisted one again
    assert explorer.goal is None
    full_turn_s = 2 * math.pi / ROBOT.max_angular_speed_radps
    assert world.time_s == 4.0 + math.ceil(full_turn_s)
    assert explorer.blacklist == [] and [v.xy_m for v in explorer.decision.viewpoints] == [goal]


def test_a_moving_robot_keeps_its_goal_and_its_clock_restarts_with_progress():
    explorer, world = _explorer()
    explorer.start()
    first = explorer.decision.viewpoints[0]
    explorer.go_to(0)
    assert explorer.goal is not None and explorer.goal.xy_m == first.xy_m
    assert explorer.goal.progress_s == world.time_s  # it mapped or came nearer: progress now
    assert explorer.blacklist == [] and len(explorer.trajectory) > 1


def test_with_no_viewpoint_at_the_start_the_robot_turns_on_the_spot_until_it_sees_one():
    # in a corner, facing it: the narrow view sees only walls, no frontier with a viewpoint
    explorer, world = _explorer(start=(0.4, 0.4, 1.25 * math.pi))
    explorer.start()
    headings = {round(pose[2], 2) for pose in explorer.trajectory}
    assert len(headings) > 10 and world.time_s == 3.0  # it turned for three decision periods
    assert explorer.decision.viewpoints


def test_blacklisted_goals_are_tried_again_rather_than_ending_with_frontiers_left():
    explorer, world = _explorer()
    explorer.start()
    assert explorer.decision.viewpoints and explorer.decision.frontiers
    explorer.blacklist = [v.xy_m for v in explorer.decision.viewpoints]  # as if each had stalled
    explorer.deadline_s = world.time_s  # no time left for the turn on the spot, which maps more
    explorer.decide(spin_if_empty=False)
    assert explorer.decision.viewpoints and explorer.blacklist == []


def test_drives_stop_at_the_deadline():
    explorer, world = _explorer(deadline_s=2.5)
    explorer.start()
    for _ in range(5):
        if explorer.decision.viewpoints:
            explorer.go_to(0)
    assert math.isclose(world.time_s, 2.5)


def test_drive_to_plans_to_a_goal_given_from_elsewhere_and_drives_there():
    explorer, world = _explorer(start=(1.0, 1.5, 0.0))
    goal = (2.0, 1.5)
    start_distance = math.dist(world.robot.pose[:2], goal)
    for _ in range(8):
        assert explorer.drive_to(goal, math.pi / 2, seconds=1.0)
    assert math.isclose(world.time_s, 8.0)
    assert math.dist(world.robot.pose[:2], goal) < min(0.15, start_distance)
    assert abs(math.remainder(world.robot.pose[2] - math.pi / 2, math.tau)) < 0.3


def test_drive_to_a_goal_where_the_robot_stands_turns_it_on_the_spot():
    explorer, world = _explorer(start=(1.0, 1.5, 0.0))
    x, y, _ = world.robot.pose
    explorer.drive_to((x, y), 1.0, seconds=2.0)
    assert math.dist(world.robot.pose[:2], (x, y)) < 0.02
    assert abs(math.remainder(world.robot.pose[2] - 1.0, math.tau)) < 0.2


def test_drive_to_an_unreachable_goal_stands_still_and_says_so():
    explorer, world = _explorer(start=(1.0, 1.5, 0.0))
    before = world.robot.pose
    assert not explorer.drive_to((5.0, 1.5), 0.0, seconds=1.0)  # the unseen room
    assert math.isclose(world.time_s, 1.0) and world.robot.pose == before


def _u_corridor_explorer(progress_along_path: bool):
    """The robot at the left end of the U's lower corridor, facing right, its one goal through
    the wall (tests.conftest.u_corridor): the way there leads away from it for 15 s with no new
    area on the way."""
    plan, grid = u_corridor(ROBOT.radius_m + 0.08)
    world = HomeWorld(plan, ROBOT, plan.start_poses[0])
    robot = SimulatedRobot(world, Rangefinder(SENSOR_PROFILES["narrow"]), grid)
    robot.sense()
    config = ExplorerConfig(ROBOT.radius_m, ROBOT.max_speed_mps, ROBOT.max_angular_speed_radps,
                            progress_along_path=progress_along_path)  # fmt: skip
    return Explorer(grid, robot, config), world


def test_a_path_that_leads_away_from_its_goal_keeps_it_when_progress_is_measured_along_it():
    explorer, world = _u_corridor_explorer(progress_along_path=True)
    explorer.start()
    (goal,) = [v.xy_m for v in explorer.decision.viewpoints]
    straight_m = [math.dist(world.robot.pose[:2], goal)]
    for second in range(1, 13):
        explorer.go_to(0)
        straight_m.append(math.dist(world.robot.pose[:2], goal))
        # nearer along the path every second: the clock restarts, nothing is blacklisted
        assert explorer.goal.xy_m == goal and explorer.goal.progress_s == world.time_s == second
        assert explorer.blacklist == []
    assert max(straight_m) > straight_m[0] + 0.8  # while the straight line grew by a metre


def test_measured_in_a_straight_line_the_same_goal_is_blacklisted_on_the_way():
    explorer, world = _u_corridor_explorer(progress_along_path=False)
    explorer.start()
    (goal,) = [v.xy_m for v in explorer.decision.viewpoints]
    lost = []
    for _ in range(12):
        explorer.go_to(0)
        lost.append(explorer.goal is None)
    # stuck after 4 s of a growing straight line: blacklisted, a look-around, the goal again
    assert lost[4] and sum(lost) >= 2  # (its first second came nearer than the path length)
    assert world.time_s > 12 + 8  # each look-around cost a full turn's time
    assert [v.xy_m for v in explorer.decision.viewpoints] == [goal]


def test_progress_is_measured_from_the_remaining_way_when_one_is_given():
    # each second 0.2 m further from the goal in a straight line and 0.3 m nearer along the path
    straight = along = Goal((0.0, 0.0), best_distance_m=5.0, progress_s=0.0)
    for second in range(1, 5):
        xy_m = (5.0 + 0.2 * second, 0.0)
        straight = straight.after(xy_m, 0.0, float(second), stuck_timeout_s=4.0)
        along = along.after(xy_m, 0.0, float(second), 4.0, remaining_m=5.0 - 0.3 * second)
        assert along.progress_s == second
        assert math.isclose(along.best_distance_m, 5.0 - 0.3 * second)
    assert straight is None  # no nearer for 4 s: the caller blacklists it


def test_the_trail_back_is_the_trajectory_reversed_thinned_and_capped():
    # 1 m east in 1 cm steps, then 1 m north
    east = [(x / 100, 0.0) for x in range(101)]
    north = [(1.0, y / 100) for y in range(1, 101)]
    trajectory = np.array(east + north)
    trail = trail_back(trajectory, limit_m=1.5)
    assert tuple(trail[0]) == (1.0, 1.0)  # from where the robot stands
    steps = np.hypot(*np.diff(trail, axis=0).T)
    assert np.all(steps >= TRAIL_SPACING_M - 1e-9) and np.all(steps < TRAIL_SPACING_M + 0.011)
    assert 1.45 <= steps.sum() <= 1.5  # capped at the limit
    assert trail[-1][1] == 0.0 and 0.45 <= trail[-1][0] <= 0.55  # half-way back along the east leg
    assert len(trail_back(trajectory[:1], limit_m=5.0)) == 1  # a robot that never moved: no trail


DOOR_X_M = 8.0


def _pocket_explorer(retrace_m: float, last_resort_radius_m: float = 0.0):
    """A robot that drove from the middle of an 8 x 3 m room straight through a 0.4 m doorway
    (0.5 m between the wall pieces' centres, less their 5 cm caps) into a 1.2 m deep closet and
    looked round there. The robot (0.34 m wide) fitted, but on the map the doorway is closed even at
    the recovery margin, and the room's unseen corners lie further than a viewpoint's search radius
    (2.5 m) from the closet: frontiers remain, and no viewpoint is reachable."""
    builder = PlanBuilder().outer(DOOR_X_M + 1.2, 3.0)
    builder.wall(DOOR_X_M, 0.0, DOOR_X_M, 3.0, (1.5, 0.5))
    builder.room(0, 0, DOOR_X_M, 3).room(DOOR_X_M, 0, DOOR_X_M + 1.2, 3)
    plan = builder.build("closet", 60.0, ((3.0, 1.5, 0.0),))
    world = HomeWorld(plan, ROBOT, plan.start_poses[0])
    grid = OccupancyGrid(plan.bounds_m(), 0.05, inflation_radius_m=ROBOT.radius_m + 0.08,
                         traversed_radius_m=ROBOT.radius_m + 0.05)  # fmt: skip
    robot = SimulatedRobot(world, Rangefinder(SENSOR_PROFILES["narrow"]), grid)
    robot.sense()
    config = ExplorerConfig(ROBOT.radius_m, ROBOT.max_speed_mps, ROBOT.max_angular_speed_radps,
                            navigation=NavigationConfig(retrace_m=retrace_m),
                            viewpoints=ViewpointConfig(last_resort_radius_m=last_resort_radius_m))  # fmt: skip
    explorer = Explorer(grid, robot, config)
    robot.drive(ROBOT.max_speed_mps, 0.0)
    while world.robot.pose[0] < DOOR_X_M + 0.7:
        robot.advance(0.1)
        explorer.trajectory.append(world.robot.pose)
    robot.drive(0.0, ROBOT.max_angular_speed_radps)
    for _ in range(90):  # a full turn and more: the closet is mapped
        robot.advance(0.1)
        explorer.trajectory.append(world.robot.pose)
    assert world.collisions == 0
    return explorer, world


def test_without_the_retrace_a_robot_in_a_pocket_whose_way_in_closed_stops_there():
    explorer, world = _pocket_explorer(retrace_m=0.0)
    explorer.decide(spin_if_empty=False)
    assert explorer.decision.frontiers and not explorer.decision.viewpoints  # the episode ends
    assert world.robot.pose[0] > DOOR_X_M + 0.5


def test_the_retrace_drives_back_along_the_trail_until_a_viewpoint_is_reachable():
    explorer, world = _pocket_explorer(retrace_m=10.0)
    explorer.decide(spin_if_empty=False)
    assert explorer.decision.viewpoints  # out of the pocket, the room's frontiers have viewpoints
    x, y, _ = world.robot.pose
    assert x < DOOR_X_M + 0.1 and abs(y - 1.5) < 0.05  # through the doorway, on the trail
    assert world.collisions == 0 and explorer.follower.done


def test_the_retrace_goes_no_further_back_than_its_limit():
    retrace_m = 0.3
    explorer, world = _pocket_explorer(retrace_m)
    start = world.robot.pose
    explorer.decide(spin_if_empty=False)
    assert not explorer.decision.viewpoints
    assert math.dist(start[:2], world.robot.pose[:2]) <= retrace_m + 0.05
    assert world.robot.pose[0] > DOOR_X_M + 0.3


def test_the_retrace_starts_only_where_part_of_the_trail_is_shut_off():
    explorer, world = _pocket_explorer(retrace_m=10.0)
    trail = trail_back(np.array([pose[:2] for pose in explorer.trajectory]), 10.0)
    assert explorer._shut_off(trail)  # beyond the doorway, no path reaches the trail
    inside = trail[trail[:, 0] > DOOR_X_M + 0.3]  # where the closet's own paths reach
    assert len(inside) > 2 and not explorer._shut_off(inside)


def test_the_last_resort_looks_further_for_a_viewpoint_where_the_episode_would_end():
    # no retrace: from the closet the room's frontiers lie beyond the usual 2.5 m search radius
    explorer, world = _pocket_explorer(retrace_m=0.0, last_resort_radius_m=6.0)
    start = world.robot.pose
    explorer.decide(spin_if_empty=False)
    (viewpoint,) = explorer.decision.viewpoints
    # in the doorway, looking into the room, further from its frontier than the usual search goes
    assert abs(viewpoint.xy_m[0] - DOOR_X_M) < 0.3 and viewpoint.xy_m[0] > DOOR_X_M
    assert math.dist(viewpoint.xy_m, viewpoint.midpoint_xy_m) > 2.5
    assert math.dist(world.robot.pose[:2], start[:2]) < 1e-9  # a search, no driving
    for _ in range(5):  # it turns to the door, then drives there
        explorer.go_to(0)
    assert world.robot.pose[0] < start[0] - 0.3 and world.collisions == 0


def test_a_last_resort_radius_not_above_the_usual_one_changes_nothing():
    explorer, _ = _pocket_explorer(retrace_m=0.0, last_resort_radius_m=2.5)
    explorer.decide(spin_if_empty=False)
    assert explorer.decision.frontiers and not explorer.decision.viewpoints


def test_goal_clocks_start_fresh_unless_a_goal_is_returned_to_before_the_map_grows():
    a, b, c = (0.0, 0.0), (3.0, 0.0), (0.0, 3.0)
    fresh = GoalClocks()
    assert fresh.choose(Goal(a, 1.0, 2.0), b, 2.0, 5.0, 0.3).progress_s == 5.0
    assert fresh.choose(Goal(b, 1.0, 5.0), (0.1, 0.0), 2.0, 6.0, 0.3).progress_s == 6.0
    clocks = GoalClocks(keep_returned=True)
    at_b = clocks.choose(Goal(a, 1.0, 2.0), b, 2.0, 5.0, 0.3)  # a new goal: a fresh clock
    assert at_b == Goal(b, 2.0, 5.0)
    # back to a (within the blacklist radius of where it was): its clock, the distance from here
    back = clocks.choose(at_b, (0.1, 0.0), 2.5, 6.0, 0.3)
    assert back == Goal((0.1, 0.0), 2.5, 2.0)
    assert clocks.choose(back, c, 1.0, 7.0, 0.3).progress_s == 7.0  # never chosen before
    clocks.after_decision(PROGRESS_AREA_M2)  # not more than the progress area: still remembered
    assert clocks.choose(Goal(c, 1.0, 7.0), b, 2.0, 8.0, 0.3).progress_s == 5.0
    clocks.after_decision(2 * PROGRESS_AREA_M2)  # the map grew: every goal starts afresh
    assert clocks.left == [] and clocks.choose(None, a, 2.0, 9.0, 0.3).progress_s == 9.0


def _alternate(keep_returned_goal_clocks: bool, decisions: int):
    """A robot whose wheels do not turn, told to alternate between two goals every decision."""
    explorer, world = _explorer(StuckWheels, start=(1.0, 1.0, 0.0),
                                keep_returned_goal_clocks=keep_returned_goal_clocks)  # fmt: skip
    explorer.start()
    goals = [v.xy_m for v in explorer.decision.viewpoints]
    assert len(goals) == 2 and math.dist(*goals) > explorer.config.viewpoints.blacklist_radius_m
    blacklists = []  # (time, blacklist) after each decision
    for k in range(decisions):
        here = [v.xy_m for v in explorer.decision.viewpoints]
        if goals[k % 2] not in here:
            break
        explorer.go_to(here.index(goals[k % 2]))
        blacklists.append((world.time_s, list(explorer.blacklist)))
    return blacklists, goals


def test_alternating_between_two_goals_resets_fresh_stuck_clocks_forever():
    blacklists, _ = _alternate(keep_returned_goal_clocks=False, decisions=12)
    assert blacklists == [(float(t), []) for t in range(1, 13)]  # neither goal is ever stuck


def test_goals_returned_to_keep_their_clocks_so_alternating_goals_are_blacklisted():
    blacklists, goals = _alternate(keep_returned_goal_clocks=True, decisions=12)
    # the first goal, chosen at 0 s and again at 2 s and 4 s, is stuck at 5 s, when only the second
    # is left to choose
    assert blacklists[:5] == [(1.0, []), (2.0, []), (3.0, []), (4.0, []), (5.0, [goals[0]])]
    # the second, first chosen at 1 s, is stuck at 6 s; with both blacklisted the robot looks
    # around for a full turn that its wheels do not make, then both are tried again afresh
    full_turn_s = 2 * math.pi / ROBOT.max_angular_speed_radps
    assert blacklists[5] == (6.0 + math.ceil(full_turn_s), [])
