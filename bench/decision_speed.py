"""Per-decision time and episode speed: what an actor spends per env step.

    python bench/decision_speed.py [--out bench/results]

Table 1, per built-in home, NF, 3 seeds: a decision's time (frontiers, viewpoints, distance field,
NF's choice) and the episode's wall time in process. Table 2, furnished_home_1 seed 0 (300 s of
sim), NF and the shipped L2E policy: the episode in process with the sensor as it was (one pymunk
query per beam from Python, patched back in) and as it is (l2e.sim.raycast), in alternating runs,
best of two; then end to end, `l2e explore` as a user runs it (interpreter start, imports, numba's
cached code, the explorable area, the episode), best of three: with the explorable area computed
(`L2E_CACHE_DIR=none`) and read from its store (l2e.sim.explorable_store), alternating. One core, one torch thread.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from common import parse_out, report  # noqa: E402

from l2e.evaluation.episode import evaluation_env, run_episode  # noqa: E402
from l2e.evaluation.planners import make_planner  # noqa: E402
from l2e.explore import explorer as explorer_module  # noqa: E402
from l2e.sim import rangefinder as rangefinder_module  # noqa: E402
from l2e.sim.explorable_store import CACHE_ENV  # noqa: E402
from l2e.sim.homes import BUILTIN_HOMES  # noqa: E402
from l2e.sim.raycast import query_rays  # noqa: E402

SEEDS = range(3)
L2E_BIN = Path(sys.executable).with_name("l2e")


def decision_table() -> list[list]:
    decision_ms: list[float] = []
    timed = explorer_module.make_decision_state

    def timed_decision(*args, **kwargs):
        start = time.perf_counter()
        state = timed(*args, **kwargs)
        decision_ms.append((time.perf_counter() - start) * 1e3)
        return state

    explorer_module.make_decision_state = timed_decision
    try:
        rows = []
        run_episode(evaluation_env("empty_home_1", planner=make_planner("nf")), "nf", 0)  # compile
        for home in BUILTIN_HOMES:
            planner = make_planner("nf")
            env = evaluation_env(home, planner=planner)
            env.reset(seed=0)  # the explorable area, computed once per home, is not an episode's
            decision_ms.clear()
            sim_s, wall_s = 0.0, 0.0
            for seed in SEEDS:
                result = run_episode(env, planner, seed)
                sim_s += result.sim_time_s
                wall_s += result.wall_s
            times = np.array(decision_ms)
            rows.append([home, float(np.median(times)), float(np.percentile(times, 95)),
                         sim_s / len(SEEDS), wall_s / len(SEEDS), sim_s / wall_s])  # fmt: skip
            print(rows[-1], flush=True)
        return rows
    finally:
        explorer_module.make_decision_state = timed


def _pymunk_scan(self, space, pose):
    """The sensor until l2e.sim.raycast: one segment_query_first per beam from Python."""
    x, y, heading = pose
    return query_rays(space, x, y, self.beam_angles_rad + heading, self.config.max_range_m)


@contextlib.contextmanager
def pymunk_sensor():
    saved = rangefinder_module.Rangefinder.scan
    rangefinder_module.Rangefinder.scan = _pymunk_scan
    try:
        yield
    finally:
        rangefinder_module.Rangefinder.scan = saved


def episode_table() -> list[list]:
    rows = []
    for spec in ("nf", "l2e"):
        planner = make_planner(spec)
        env = evaluation_env("furnished_home_1", planner=planner)
        run_episode(env, planner, 0)  # compiles, loads, computes the explorable area
        walls: dict[str, list[float]] = {"pymunk sensor (before)": [], "numba sensor (now)": []}
        areas = set()
        for _ in range(2):
            for variant in walls:
                with pymunk_sensor() if variant.startswith("pymunk") else contextlib.nullcontext():
                    result = run_episode(env, planner, 0)
                walls[variant].append(result.wall_s)
                areas.add(round(result.explored_m2, 9))
        assert len(areas) == 1, f"{spec}: the two sensors gave different episodes {areas}"
        store = tempfile.mkdtemp(prefix="l2e_bench_store_")
        end_to_end: dict[str, list[float]] = {"store off": [], "from the store": []}
        for _ in range(3):  # alternating; the store's first run writes the mask, later ones read it
            for variant, folder in (("store off", "none"), ("from the store", store)):
                start = time.perf_counter()
                subprocess.run([str(L2E_BIN), "explore", "--planner", spec, "--home", "furnished_home_1"],
                               check=True, capture_output=True, env=os.environ | {CACHE_ENV: folder})  # fmt: skip
                end_to_end[variant].append(time.perf_counter() - start)
        shutil.rmtree(store, ignore_errors=True)
        for variant, values in walls.items():
            rows.append(
                [spec, f"in process, {variant}", min(values), result.sim_time_s / min(values)]
            )
        for variant, values in end_to_end.items():
            rows.append([spec, f"end to end (l2e explore), explorable area {variant}", min(values),
                         result.sim_time_s / min(values)])  # fmt: skip
        print(rows[-4:], flush=True)
    return rows


def main() -> None:
    out_dir = parse_out(__doc__)
    import torch

    torch.set_num_threads(1)
    decisions = decision_table()
    report("decision_speed",
           ["home", "decision median ms", "decision p95 ms", "NF episode sim s", "NF episode wall s",
            "real-time factor"],
           decisions, {"note": "NF, in process, the explorable area computed before the episodes"},
           out_dir=out_dir)  # fmt: skip
    report("episode_speed", ["planner", "how", "wall s", "real-time factor"], episode_table(),
           {"home": "furnished_home_1", "seed": 0, "sim_s": 300}, out_dir=out_dir)  # fmt: skip


if __name__ == "__main__":
    main()
