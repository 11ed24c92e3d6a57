"""SimulatedRobot: the pymunk robot and its range sensor behind the explorer's `Robot` interface.

robot = SimulatedRobot(world, sensor, grid)
robot.sense()             # the first scan, before the first decision
robot.drive(v, w); robot.advance(0.1)   # the world steps, the scan goes into the grid
"""

from __future__ import annotations

from l2e.explore.grid import OccupancyGrid
from l2e.sim.rangefinder import Rangefinder
from l2e.sim.world import HomeWorld


class SimulatedRobot:
    """Steps `world` and maps what `sensor` sees into `grid`."""

    def __init__(self, world: HomeWorld, sensor: Rangefinder, grid: OccupancyGrid) -> None:
        self.world = world
        self.sensor = sensor
        self.grid = grid

    @property
    def pose(self) -> tuple[float, float, float]:
        return self.world.robot.pose

    @property
    def time_s(self) -> float:
        return self.world.time_s

    def drive(self, v_mps: float, w_radps: float) -> None:
        self.world.robot.drive(v_mps, w_radps)

    def advance(self, dt_s: float) -> None:
        self.world.step(dt_s)
        self.sense()

    def sense(self) -> None:
        """One scan into the grid; the robot's own footprint is free and traversed."""
        pose = self.world.robot.pose
        ranges, hit = self.sensor.scan(self.world.space, pose)
        config = self.sensor.config
        self.grid.update(pose, ranges, hit, self.sensor.beam_angles_rad, config.max_range_m)
        self.grid.mark_free_disk(pose[0], pose[1], self.world.robot.config.radius_m)
        self.grid.mark_traversed(pose[0], pose[1])
