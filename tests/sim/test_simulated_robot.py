"""SimulatedRobot: time passes in the world, and the scan lands in the explorer's grid."""

import math

import pytest

from l2e.explore.grid import FREE, UNKNOWN, OccupancyGrid
from l2e.sim.rangefinder import SENSOR_PROFILES, Rangefinder
from l2e.sim.robot import RobotConfig
from l2e.sim.simulated_robot import SimulatedRobot
from l2e.sim.world import HomeWorld
from tests.conftest import two_room_plan


def _robot():
    plan = two_room_plan()
    grid = OccupancyGrid(plan.bounds_m(), 0.05, inflation_radius_m=0.25)
    world = HomeWorld(plan, RobotConfig(), (1.0, 1.5, 0.0))
    return SimulatedRobot(world, Rangefinder(SENSOR_PROFILES["narrow"]), grid), grid


def test_sensing_maps_the_view_and_the_footprint():
    robot, grid = _robot()
    assert (grid.data == UNKNOWN).all()
    robot.sense()
    here = grid.xy_to_ij(1.0, 1.5)
    assert grid.data[here] == FREE and grid.traversed[here]
    ahead, behind = grid.xy_to_ij(2.0, 1.5), grid.xy_to_ij(0.5, 1.5)
    assert grid.data[ahead] == FREE and grid.data[behind] == UNKNOWN  # a 70 degree view, facing +x


def test_advancing_moves_the_robot_and_keeps_mapping():
    robot, grid = _robot()
    robot.sense()
    before = grid.explored_m2
    robot.drive(0.0, RobotConfig().max_angular_speed_radps)
    for _ in range(20):
        robot.advance(0.1)
    assert robot.time_s == pytest.approx(2.0)
    assert robot.pose[2] > 0.5 and math.isclose(
        robot.pose[0], 1.0, abs_tol=1e-6
    )  # turned on the spot
    assert grid.explored_m2 > before
