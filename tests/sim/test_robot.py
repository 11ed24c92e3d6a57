"""The robot's body: commands clipped to its limits, speeds that follow within the accelerations."""

import math

import pytest

from l2e.sim.robot import Robot, RobotConfig


def test_commands_are_clipped_and_speeds_follow_within_the_acceleration_limits():
    config = RobotConfig()
    robot = Robot(config, (0.0, 0.0, 0.0))
    robot.drive(5.0, -9.0)
    assert (robot.command_v_mps, robot.command_w_radps) == (
        config.max_speed_mps,
        -config.max_angular_speed_radps,
    )
    robot.apply_command(0.1)
    assert robot.v_mps == pytest.approx(config.max_accel_mps2 * 0.1)  # 0.05 m/s after 0.1 s
    assert robot.w_radps == pytest.approx(-config.max_angular_accel_radps2 * 0.1)
    for _ in range(10):
        robot.apply_command(0.1)
    assert robot.v_mps == pytest.approx(config.max_speed_mps)


def test_set_pose_places_the_body_at_rest():
    robot = Robot(RobotConfig(), (1.0, 2.0, 0.5))
    robot.drive(0.2, 0.0)
    robot.apply_command(0.1)
    robot.set_pose((3.0, -1.0, math.pi / 2))
    assert robot.pose == pytest.approx((3.0, -1.0, math.pi / 2))
    assert robot.v_mps == 0.0 and robot.command_v_mps == 0.0


@pytest.mark.parametrize(
    "field", ["radius_m", "max_speed_mps", "max_angular_speed_radps", "max_accel_mps2"]
)
def test_limits_must_be_positive(field):
    with pytest.raises(ValueError, match=f"robot {field} must be positive, got 0"):
        RobotConfig(**{field: 0})
