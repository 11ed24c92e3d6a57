"""observe(): the learned planners' state from the robot side's map, pose, decision and clock,
the same function the simulator's env and `l2e serve` call."""

import numpy as np

from l2e.explore.decision import make_decision_state
from l2e.explore.grid import OccupancyGrid
from l2e.explore.observation import EpisodeClock, observe
from l2e.explore.state import (
    PATH_BIT,
    ROBOT_FEATURE_NAMES,
    TOUR_COLUMNS,
    VIEWPOINT_FEATURE_NAMES,
    StateConfig,
)
from l2e.explore.viewpoints import ViewpointConfig
from l2e.sim.rangefinder import SENSOR_PROFILES, Rangefinder
from l2e.sim.robot import RobotConfig
from l2e.sim.simulated_robot import SimulatedRobot
from l2e.sim.world import HomeWorld
from tests.conftest import two_room_plan

ROBOT = RobotConfig()
K = ViewpointConfig().max_viewpoints


def _scene():
    plan = two_room_plan()
    world = HomeWorld(plan, ROBOT, (1.0, 1.5, 0.0))
    grid = OccupancyGrid(plan.bounds_m(), 0.05, inflation_radius_m=ROBOT.radius_m + 0.08)
    SimulatedRobot(world, Rangefinder(SENSOR_PROFILES["narrow"]), grid).sense()
    pose = world.robot.pose
    return grid, pose, make_decision_state(grid, pose[:2], ViewpointConfig())


def _clock(trajectory, elapsed_s=10.0):
    return EpisodeClock(elapsed_s, 100.0, trajectory, 0.1, None)


def test_the_mask_marks_the_decisions_viewpoints_and_the_shapes_are_the_envs():
    grid, pose, decision = _scene()
    obs = observe(
        grid, pose, decision, _clock([pose]), StateConfig(image_size_px=32), ROBOT.radius_m, K
    )
    n = len(decision.viewpoints)
    assert n > 0 and obs["action_mask"].tolist() == [1] * n + [0] * (K - n)
    assert obs["image"].shape == (1, 32, 32) and obs["image"].dtype == np.uint8
    assert obs["robot"].shape == (len(ROBOT_FEATURE_NAMES),)
    assert obs["viewpoints"].shape == (K, len(VIEWPOINT_FEATURE_NAMES))
    assert not obs["viewpoints"][n:].any()


def test_the_clock_reaches_the_time_features():
    grid, pose, decision = _scene()
    early = observe(
        grid, pose, decision, _clock([pose], 10.0), StateConfig(image_size_px=32), ROBOT.radius_m, K
    )
    late = observe(
        grid, pose, decision, _clock([pose], 60.0), StateConfig(image_size_px=32), ROBOT.radius_m, K
    )
    elapsed = ROBOT_FEATURE_NAMES.index("elapsed fraction")
    assert early["robot"][elapsed] < late["robot"][elapsed]


def test_the_path_is_drawn_only_where_the_config_asks_and_tour_columns_fill_on_request():
    grid, pose, decision = _scene()
    path = [(0.6 + 0.02 * k, 1.5, 0.0) for k in range(20)]
    plain = observe(
        grid, pose, decision, _clock(path), StateConfig(image_size_px=32), ROBOT.radius_m, K
    )
    marked = observe(grid, pose, decision, _clock(path),
                     StateConfig(image_size_px=32, path_in_image=True, tour_features=True), ROBOT.radius_m, K)  # fmt: skip
    assert not (plain["image"] & PATH_BIT).any() and (marked["image"] & PATH_BIT).any()
    n = len(decision.viewpoints)
    assert not plain["viewpoints"][:n, TOUR_COLUMNS].any()
    if n > 1:
        assert marked["viewpoints"][:n, TOUR_COLUMNS].any()
