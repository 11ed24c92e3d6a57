"""Simulator speed: scan + map update, physics step, and the real-time factor of a scripted drive.

    python bench/sim_speed.py [--out bench/results]

Each scan is timed two ways on the same poses, in alternating blocks: `pymunk` casts one
`segment_query_first` per beam from Python (the sensor until the numba caster), `numba` is the
sensor now (l2e.sim.raycast, the same ranges). The 90 deg / 4 m / 5 cm / 90 beam row is the setting
PseudoSLAM's `build_map` was measured at on this machine (1.03 ms, 0.73 without its dilate; issue
#27), whose target is a third of that: 0.34 ms.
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
from l2e.sim.raycast import query_rays  # noqa: E402
from l2e.sim.robot import RobotConfig  # noqa: E402
from l2e.sim.world import HomeWorld  # noqa: E402


def scan_update_times_ms(config: SensorConfig, repeats: int = 2000) -> dict[str, np.ndarray]:
    """Per variant: scan-only and scan + map update times (ms) over the same random poses."""
    plan = make_home("furnished_home_1")
    world = HomeWorld(plan, RobotConfig(), plan.start_poses[0])
    sensor = Rangefinder(config)
    angles = config.beam_angles_rad()
    rng = np.random.default_rng(0)
    poses = [(plan.start_poses[0][0] + rng.uniform(-1, 1), 3.0 + rng.uniform(-1, 1),
              rng.uniform(-3, 3)) for _ in range(repeats)]  # fmt: skip
    scanners = {
        "pymunk": lambda pose: query_rays(
            world.space, pose[0], pose[1], angles + pose[2], config.max_range_m
        ),  # fmt: skip
        "numba": lambda pose: sensor.scan(world.space, pose),
    }
    times = {f"{name} {part}": [] for name in scanners for part in ("scan", "scan + update")}
    for block in range(0, repeats, 100):  # alternating blocks: both see the same load
        for name, scan in scanners.items():
            grid = OccupancyGrid(plan.bounds_m())
            for pose in poses[block : block + 100]:
                t = time.perf_counter()
                ranges, hit = scan(pose)
                scanned = time.perf_counter()
                grid.update(pose, ranges, hit, angles, config.max_range_m)
                done = time.perf_counter()
                times[f"{name} scan"].append((scanned - t) * 1e3)
                times[f"{name} scan + update"].append((done - t) * 1e3)
    return {key: np.array(value) for key, value in times.items()}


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
        "90 deg / 4 m / 5 cm, 90 beams (PseudoSLAM's setting)": SensorConfig(
            fov_rad=math.radians(90), beam_count=90
        ),
        "default narrow (70 deg, 40 beams)": SENSOR_PROFILES["narrow"],
        "lidar (360 deg, 180 beams, 6 m)": SENSOR_PROFILES["lidar"],
    }
    scan_update_times_ms(SENSOR_PROFILES["narrow"], repeats=100)  # compile
    rows = []
    for name, config in configs.items():
        times = scan_update_times_ms(config)
        for key, values in times.items():
            rows.append([f"{key}, {name}", float(np.median(values)),
                         float(np.percentile(values, 95)), "ms"])  # fmt: skip
        speedup = np.median(times["pymunk scan + update"]) / np.median(times["numba scan + update"])
        rows.append([f"scan + update speedup, {name}", float(speedup), "", "x"])
    rows.append(["physics step (0.02 s)", physics_step_us(), "", "us"])
    rows.append(
        ["scripted drive furnished_home_1, real-time factor", scripted_drive_rtf(), "", "x"]
    )
    report("sim_speed", ["measure", "median", "p95", "unit"], rows, out_dir=out_dir)


if __name__ == "__main__":
    main()
