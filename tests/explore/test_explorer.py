"""The Explorer on a real pymunk world: goals, the stuck clock and its blacklist, turning, retries."""

import math

from l2e.explore.explorer import Explorer, ExplorerConfig
from l2e.explore.grid import OccupancyGrid
from l2e.sim.rangefinder import SENSOR_PROFILES, Rangefinder
from l2e.sim.robot import RobotConfig
from l2e.sim.simulated_robot import SimulatedRobot
from l2e.sim.world import HomeWorld
from tests.conftest import two_room_plan

ROBOT = RobotConfig()


class StuckWheels(SimulatedRobot):
    """The simulated robot with wheels that do not turn: every command is dropped."""

    def drive(self, v_mps: float, w_radps: float) -> None:
        super().drive(0.0, 0.0)


def _explorer(robot_class=SimulatedRobot, start=(1.0, 1.5, 0.0), deadline_s=math.inf):
    plan = two_room_plan()
    world = HomeWorld(plan, ROBOT, start)
    grid = OccupancyGrid(plan.bounds_m(), 0.05, inflation_radius_m=ROBOT.radius_m + 0.08,
                         traversed_radius_m=ROBOT.radius_m + 0.05)  # fmt: skip
    robot = robot_class(world, Rangefinder(SENSOR_PROFILES["narrow"]), grid)
    robot.sense()
    config = ExplorerConfig(ROBOT.radius_m, ROBOT.max_speed_mps, ROBOT.max_angular_speed_radps)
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
