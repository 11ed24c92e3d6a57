"""Robot: a circular differential-drive body driven by (v, w) commands under speed and accel limits."""

from __future__ import annotations

import math
from dataclasses import dataclass

import pymunk

ROBOT_COLLISION_TYPE = 1
OBSTACLE_COLLISION_TYPE = 2
ROBOT_FILTER = pymunk.ShapeFilter(group=1)
"""the robot's shape filter: a query made with it skips the robot (shapes of one group never meet)"""


@dataclass(frozen=True)
class RobotConfig:
    """A consumer home robot (Astro-sized footprint, walking-pace speeds)."""

    radius_m: float = 0.17
    """footprint radius"""
    max_speed_mps: float = 0.25
    max_angular_speed_radps: float = 0.8
    max_accel_mps2: float = 0.5
    max_angular_accel_radps2: float = 4.0
    mass_kg: float = 10.0

    def __post_init__(self) -> None:
        for name in ("radius_m", "max_speed_mps", "max_angular_speed_radps", "max_accel_mps2"):
            if getattr(self, name) <= 0:
                raise ValueError(f"robot {name} must be positive, got {getattr(self, name)}")


class Robot:
    """The robot's pymunk body; `drive` sets the commanded (v, w), `apply_command` tracks it.

    robot.drive(v_mps=0.3, w_radps=0.0)
    world.step(0.1)          # calls robot.apply_command(dt_s) each physics step
    x_m, y_m, heading_rad = robot.pose
    """

    def __init__(self, config: RobotConfig, pose: tuple[float, float, float]) -> None:
        self.config = config
        # Infinite moment: the wheels, not contacts, decide the heading.
        self.body = pymunk.Body(config.mass_kg, math.inf)
        self.shape = pymunk.Circle(self.body, config.radius_m)
        self.shape.collision_type = ROBOT_COLLISION_TYPE
        self.shape.friction = 0.0
        self.shape.filter = ROBOT_FILTER
        self.v_mps = 0.0
        self.w_radps = 0.0
        self.set_pose(pose)

    def set_pose(self, pose: tuple[float, float, float]) -> None:
        self.body.position = pose[0], pose[1]
        self.body.angle = pose[2]
        self.body.velocity = 0.0, 0.0
        self.v_mps = self.w_radps = 0.0
        self.command_v_mps = self.command_w_radps = 0.0

    def drive(self, v_mps: float, w_radps: float) -> None:
        """Command linear and angular speed; they are clipped to the limits."""
        c = self.config
        self.command_v_mps = max(-c.max_speed_mps, min(c.max_speed_mps, v_mps))
        self.command_w_radps = max(
            -c.max_angular_speed_radps, min(c.max_angular_speed_radps, w_radps)
        )

    def apply_command(self, dt_s: float) -> None:
        """Move the actual speeds toward the command within the acceleration limits."""
        c = self.config
        dv = c.max_accel_mps2 * dt_s
        dw = c.max_angular_accel_radps2 * dt_s
        self.v_mps += max(-dv, min(dv, self.command_v_mps - self.v_mps))
        self.w_radps += max(-dw, min(dw, self.command_w_radps - self.w_radps))
        heading = self.body.angle
        self.body.velocity = self.v_mps * math.cos(heading), self.v_mps * math.sin(heading)
        self.body.angular_velocity = self.w_radps

    @property
    def pose(self) -> tuple[float, float, float]:
        x, y = self.body.position
        return float(x), float(y), float(self.body.angle)
