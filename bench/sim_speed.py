"""Simulator speed: scan + map update, physics step, and the real-time factor of a scripted drive.

    python bench/sim_speed.py
Target: scan + map update <= 0.2 ms median on one core (PseudoSLAM: about 0.6 ms for 90 deg / 4 m / 5 cm).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import parse_out, report  # noqa: E402

from l2e.explore.grid import OccupancyGrid  # noqa: E402
from l2e.sim.homes import make_home  # noqa: E402
from l2e.sim.rangefinder import SENSOR_PROFILES, Rangefinder, SensorConfig  # noqa: E402
from l2e.sim.robot import RobotConfig  # noqa: E402
from l2e.sim.world import HomeWorld  # noqa: E402


def scan_update_times_ms(config: SensorConfig, repeats: int = 2000) -> np.ndarray:
    plan = make_home("furnished_home_1")
    world = HomeWorld(plan, RobotConfig(), plan.start_poses[0])
    sensor = Rangefinder(config)
    angles = config.beam_angles_rad()
    rng = np.random.default_rng(0)
    times = []
    for k in range(repeats + 50):
        grid = OccupancyGrid(plan.bounds_m()) if k % 100 == 0 else grid  # noqa: F821
        pose = (
            plan.start_poses[0][0] + rng.uniform(-1, 1),
            3.0 + rng.uniform(-1, 1),
            rng.uniform(-3, 3),
        )
        t = time.perf_counter()
        ranges, hit = sensor.scan(world.space, pose)
        grid.update(pose, ranges, hit, angles, config.max_range_m)
        if k >= 50:
            times.append((time.perf_counter() - t) * 1e3)
    return np.array(times)


def physics_step_us(repeats: int = 5000) -> float:
    plan = make_home("furnished_home_1")
    world = HomeWorld(plan, RobotConfig(), plan.start_poses[0])
    world.robot.drive(0.3, 0.2)
    t = time.perf_counter()
    for _ in range(repeats):
        world.step(world.physics_dt_s)
    return (time.perf_counter() - t) / repeats * 1e6


def scripted_drive_rtf(seconds: float = 120.0) -> float:
    plan = make_home("furnished_home_1")
    world = HomeWorld(plan, RobotConfig(), plan.start_poses[0])
    config = SENSOR_PROFILES["narrow"]
    sensor = Rangefinder(config)
    grid = OccupancyGrid(plan.bounds_m())
    period = 1.0 / config.rate_hz
    t = time.perf_counter()
    while world.time_s < seconds:
        world.robot.drive(0.4, 0.8 * math.sin(0.3 * world.time_s))
        world.step(period)
        ranges, hit = sensor.scan(world.space, world.robot.pose)
        grid.update(world.robot.pose, ranges, hit, config.beam_angles_rad(), config.max_range_m)
    return seconds / (time.perf_counter() - t)


def main() -> None:
    out_dir = parse_out(__doc__)
    configs = {
        "90 deg / 4 m / 5 cm, 52 beams": SensorConfig(fov_rad=math.radians(90), beam_count=52),
        "default narrow (70 deg, 40 beams)": SENSOR_PROFILES["narrow"],
        "lidar (360 deg, 180 beams, 6 m)": SENSOR_PROFILES["lidar"],
    }
    scan_update_times_ms(SENSOR_PROFILES["narrow"], repeats=10)  # compile
    rows = []
    for name, config in configs.items():
        times = scan_update_times_ms(config)
        rows.append(
            [
                f"scan + map update, {name}",
                float(np.median(times)),
                float(np.percentile(times, 95)),
                "ms",
            ]
        )
    rows.append(["physics step (0.02 s)", physics_step_us(), "", "us"])
    rows.append(
        ["scripted drive furnished_home_1, real-time factor", scripted_drive_rtf(), "", "x"]
    )
    report("sim_speed", ["measure", "median", "p95", "unit"], rows, out_dir=out_dir)


if __name__ == "__main__":
    main()
