"""HomeWorld: a pymunk Space built from a FloorPlan, with the robot in it and a sim clock."""

from __future__ import annotations

import pymunk

from l2e.sim.floorplan import FloorPlan
from l2e.sim.robot import OBSTACLE_COLLISION_TYPE, ROBOT_COLLISION_TYPE, Robot, RobotConfig

PHYSICS_DT_S = 0.02


class HomeWorld:
    """Static walls and furniture, one dynamic robot, fixed physics steps.

    world = HomeWorld(plan, RobotConfig(), start_pose)
    world.robot.drive(0.3, 0.0)
    world.step(0.1)            # 5 physics steps of 0.02 s
    world.time_s, world.collisions
    """

    def __init__(
        self,
        plan: FloorPlan,
        robot_config: RobotConfig,
        start_pose: tuple[float, float, float],
        physics_dt_s: float = PHYSICS_DT_S,
    ) -> None:
        if physics_dt_s <= 0:
            raise ValueError(f"physics_dt_s must be positive, got {physics_dt_s}")
        self.plan = plan
        self.physics_dt_s = physics_dt_s
        self.space = pymunk.Space()
        self.space.iterations = 10
        static = self.space.static_body
        shapes: list[pymunk.Shape] = [
            pymunk.Segment(static, w.start_xy_m, w.end_xy_m, w.thickness_m / 2) for w in plan.walls
        ]
        shapes += [pymunk.Poly(static, polygon) for polygon in plan.furniture]
        for shape in shapes:
            shape.collision_type = OBSTACLE_COLLISION_TYPE
            shape.friction = 0.0
        self.space.add(*shapes)
        self.robot = Robot(robot_config, start_pose)
        self.space.add(self.robot.body, self.robot.shape)
        self.collisions = 0
        self.time_s = 0.0
        self._steps = 0
        self.space.on_collision(
            ROBOT_COLLISION_TYPE, OBSTACLE_COLLISION_TYPE, begin=self._on_contact
        )

    def _on_contact(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data) -> None:
        self.collisions += 1

    def step(self, dt_s: float) -> None:
        """Advance the sim clock by `dt_s`, rounded to whole physics steps."""
        for _ in range(max(1, round(dt_s / self.physics_dt_s))):
            self.robot.apply_command(self.physics_dt_s)
            self.space.step(self.physics_dt_s)
            self._steps += 1
        self.time_s = self._steps * self.physics_dt_s
