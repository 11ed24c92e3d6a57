"""observe(): the learned planners' state from the robot side's map, pose, decision and clock,
the same function the simulator's env and `l2e serve` call."""

import numpy as np
import pytest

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
from l2e.sim.home_source import LARGE_SUITE, resolve_home
from l2e.sim.homes import BUILTIN_HOMES
from l2e.sim.houseexpo import MAX_BUDGET_S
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


def _clock(trajectory, elapsed_s=10.0, budget_s=100.0):
    return EpisodeClock(elapsed_s, budget_s, trajectory, 0.1, None)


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


def test_the_state_configs_time_horizon_reaches_the_time_features():
    grid, pose, decision = _scene()
    left = ROBOT_FEATURE_NAMES.index("remaining s / 100")

    def remaining(horizon_s):
        state = StateConfig(image_size_px=32, time_horizon_s=horizon_s)
        return observe(grid, pose, decision, _clock([pose], 10.0, 1800.0), state, ROBOT.radius_m, K)

    assert remaining(300.0)["robot"][left] == pytest.approx(3.0)
    assert remaining(None)["robot"][left] == pytest.approx(10.0)  # 17.9, clipped at FEATURE_LIMIT


def test_the_default_time_horizon_is_the_longest_training_budget():
    """Every home a policy trains in (plans, generated and large homes) has a budget of at most
    MAX_BUDGET_S, so the default changes no trained episode."""
    assert StateConfig().time_horizon_s == MAX_BUDGET_S
    homes = [
        *BUILTIN_HOMES,
        "generated:0",
        "generated:1",
        "large:0",
        "large-seed:1000000",
        *LARGE_SUITE,
    ]
    for spec in homes:
        assert resolve_home(spec).time_budget_s <= MAX_BUDGET_S, spec


@pytest.mark.parametrize("horizon_s", [0.0, -1.0])
def test_a_time_horizon_that_is_not_positive_is_refused(horizon_s):
    with pytest.raises(ValueError, match="time_horizon_s"):
        StateConfig(time_horizon_s=horizon_s)
