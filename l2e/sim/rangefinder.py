"""A field-of-view range sensor: the beams cast against the world's static shapes (walls and
furniture, never the robot) in one numba call, with pymunk's answers (l2e.sim.raycast)."""

from __future__ import annotations

import math

import numpy as np
import pymunk

from l2e.sim.raycast import cast_rays, static_obstacles
from l2e.sim.sensor_profiles import SENSOR_PROFILES, SensorConfig

__all__ = ["SENSOR_PROFILES", "Rangefinder", "SensorConfig"]


class Rangefinder:
    """Casts the configured beams from a pose.

    ranges_m, hit = sensor.scan(space, pose)   # hit[k] is False where beam k saw nothing
    """

    def __init__(self, config: SensorConfig, seed: int = 0) -> None:
        self.config = config
        self._angles = config.beam_angles_rad()
        self._angles.flags.writeable = False
        self._rng = np.random.default_rng(seed)

    @property
    def beam_angles_rad(self) -> np.ndarray:
        """the beams' directions relative to the heading (computed once; read-only)"""
        return self._angles

    def scan(self, space: pymunk.Space, pose: tuple[float, float, float]):
        x, y, heading = pose
        ranges, hit = cast_rays(
            static_obstacles(space), x, y, self._angles + heading, self.config.max_range_m
        )
        if self.config.noise_std_m > 0:
            noisy = ranges + self._rng.normal(0.0, self.config.noise_std_m, len(ranges))
            ranges = np.where(hit, np.clip(noisy, 0.0, self.config.max_range_m), ranges)
        return ranges, hit


def main() -> None:
    """Draw one scan in furnished_home_1: `python -m l2e.sim.rangefinder`."""
    import matplotlib.pyplot as plt

    from l2e.sim.homes import make_home
    from l2e.sim.robot import RobotConfig
    from l2e.sim.world import HomeWorld

    plan = make_home("furnished_home_1")
    world = HomeWorld(plan, RobotConfig(), plan.start_poses[0])
    sensor = Rangefinder(SensorConfig())
    ranges, hit = sensor.scan(world.space, world.robot.pose)
    x, y, heading = world.robot.pose
    for wall in plan.walls:
        plt.plot(*zip(wall.start_xy_m, wall.end_xy_m, strict=True), "k-")
    for angle, r, h in zip(sensor._angles + heading, ranges, hit, strict=True):
        plt.plot([x, x + r * math.cos(angle)], [y, y + r * math.sin(angle)], "r-" if h else "g-")
    plt.gca().set_aspect("equal")
    plt.savefig("rangefinder_scan.png")
    print("wrote rangefinder_scan.png")


if __name__ == "__main__":
    main()
