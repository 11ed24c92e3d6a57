import math

import numpy as np
import pymunk
import pytest

from l2e.sim.floorplan import FloorPlan, Wall
from l2e.sim.rangefinder import SENSOR_PROFILES, Rangefinder, SensorConfig
from l2e.sim.robot import RobotConfig
from l2e.sim.world import HomeWorld


def _box_world(pose):
    walls = tuple(
        Wall(a, b, 0.0)
        for a, b in [((0, 0), (4, 0)), ((4, 0), (4, 3)), ((4, 3), (0, 3)), ((0, 3), (0, 0))]
    )
    return HomeWorld(FloorPlan("box", walls), RobotConfig(), pose)


def test_ranges_in_a_box_equal_analytic_distances():
    pose = (1.0, 1.0, 0.0)
    world = _box_world(pose)
    sensor = Rangefinder(SensorConfig(fov_rad=2 * math.pi, max_range_m=10.0, beam_count=16))
    ranges, hit = sensor.scan(world.space, pose)
    assert hit.all()
    for angle, measured in zip(sensor.config.beam_angles_rad(), ranges, strict=True):
        dx, dy = math.cos(angle), math.sin(angle)
        candidates = []
        if dx > 1e-9:
            candidates.append((4 - 1) / dx)
        if dx < -1e-9:
            candidates.append(-1 / dx)
        if dy > 1e-9:
            candidates.append((3 - 1) / dy)
        if dy < -1e-9:
            candidates.append(-1 / dy)
        assert measured == pytest.approx(min(candidates), abs=1e-6)


def test_wall_at_a_known_angle():
    # a wall along x = 2 seen at 30 degrees: the range is 2 / cos(30 deg)
    space = pymunk.Space()
    space.add(pymunk.Segment(space.static_body, (2, -5), (2, 5), 0.0))
    sensor = Rangefinder(SensorConfig(fov_rad=math.radians(60), beam_count=3, max_range_m=5))
    ranges, hit = sensor.scan(space, (0.0, 0.0, 0.0))
    assert hit.all()
    np.testing.assert_allclose(
        ranges, [2 / math.cos(math.radians(30)), 2.0, 2 / math.cos(math.radians(30))]
    )


def test_no_hit_reports_max_range_and_robot_is_not_seen():
    world = _box_world((2.0, 1.5, 0.0))
    sensor = Rangefinder(SensorConfig(max_range_m=1.0, beam_count=5))
    ranges, hit = sensor.scan(world.space, world.robot.pose)
    assert not hit.any()  # the robot's own circle would be hit at 0.17 m if it were not excluded
    assert (ranges == 1.0).all()


def test_profiles_and_bad_values():
    assert math.degrees(SENSOR_PROFILES["narrow"].fov_rad) == pytest.approx(70)
    assert SENSOR_PROFILES["lidar"].fov_rad == pytest.approx(2 * math.pi)
    with pytest.raises(ValueError, match="max_range_m"):
        SensorConfig(max_range_m=0)
    with pytest.raises(ValueError, match="beam_count"):
        SensorConfig(beam_count=0)
