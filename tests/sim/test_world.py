"""HomeWorld: the pymunk world steps deterministically, maps grow, walls stop the robot."""

import math

import numpy as np
import pytest

from l2e.explore.grid import OccupancyGrid
from l2e.sim.homes import make_home
from l2e.sim.rangefinder import Rangefinder, SensorConfig
from l2e.sim.raster import rasterize, sample_start_pose
from l2e.sim.robot import RobotConfig
from l2e.sim.world import HomeWorld
from tests.conftest import two_room_plan


def _scripted_run(plan, seed, seconds=12.0):
    raster = rasterize(plan)
    pose = sample_start_pose(raster, np.random.default_rng(seed))
    world = HomeWorld(plan, RobotConfig(), pose)
    sensor = Rangefinder(SensorConfig())
    grid = OccupancyGrid(plan.bounds_m())
    explored, poses = [], []
    while world.time_s < seconds:
        world.robot.drive(0.3, 0.6 * np.sin(world.time_s))
        world.step(0.1)
        ranges, hit = sensor.scan(world.space, world.robot.pose)
        grid.update(world.robot.pose, ranges, hit, sensor.config.beam_angles_rad(), 4.0)
        explored.append(grid.explored_m2)
        poses.append(world.robot.pose)
    return explored, poses


def test_explored_area_never_decreases_and_same_seed_same_trajectory():
    plan = make_home("furnished_home_2")
    explored, poses = _scripted_run(plan, seed=4)
    assert explored[-1] > explored[0] > 0
    assert all(b >= a for a, b in zip(explored, explored[1:], strict=False))
    _, poses_again = _scripted_run(plan, seed=4)
    assert poses == poses_again
    _, other = _scripted_run(plan, seed=5)
    assert other != poses


def test_a_wall_stops_the_robot_and_the_contact_is_counted():
    plan = two_room_plan()
    world = HomeWorld(plan, RobotConfig(), (1.0, 1.5, math.pi))  # facing the wall at x = 0
    for _ in range(60):  # 6 s at up to 0.25 m/s: far enough to pass the wall if nothing stopped it
        world.robot.drive(0.25, 0.0)
        world.step(0.1)
    x, _, _ = world.robot.pose
    # pushed into the wall for seconds the body sinks in a little (soft contacts), never through
    assert x > 0.0
    assert world.collisions >= 1 and world.time_s == pytest.approx(6.0)


def test_steps_are_whole_physics_steps():
    world = HomeWorld(two_room_plan(), RobotConfig(), (1.0, 1.5, 0.0), physics_dt_s=0.02)
    world.step(0.1)
    world.step(0.05)  # 2.5 physics steps round to 2
    assert world.time_s == pytest.approx(0.14)
    with pytest.raises(ValueError, match="physics_dt_s must be positive"):
        HomeWorld(two_room_plan(), RobotConfig(), (1.0, 1.5, 0.0), physics_dt_s=0.0)
