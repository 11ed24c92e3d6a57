"""Per-decision time (frontiers + viewpoints + distance field + selection) and NF episode speed.

    python bench/decision_speed.py
Targets on one core: <= 5 ms median per decision on the furnished homes; a 300 s NF episode in
<= 3 s of wall time (real-time factor >= 100).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import parse_out, report  # noqa: E402

from l2e.evaluation.episode import run_episode  # noqa: E402
from l2e.evaluation.planners import make_planner  # noqa: E402
from l2e.explore.decision import make_decision_state  # noqa: E402
from l2e.explore.state import StateConfig  # noqa: E402
from l2e.sim import env as env_module  # noqa: E402
from l2e.sim.env import ExplorationEnv, SimConfig  # noqa: E402
from l2e.sim.homes import BUILTIN_HOMES  # noqa: E402

SEEDS = range(3)


def main() -> None:
    out_dir = parse_out(__doc__)
    decision_ms: list[float] = []
    planner = make_planner("nf")

    def timed_decision(*args, **kwargs):
        start = time.perf_counter()
        state = make_decision_state(*args, **kwargs)
        if state.viewpoints:
            planner.select(state.viewpoints)
        decision_ms.append((time.perf_counter() - start) * 1e3)
        return state

    env_module.make_decision_state = timed_decision
    rows = []
    warm = ExplorationEnv(SimConfig(home="empty_home_1", state=StateConfig(image_size_px=128)))
    run_episode(warm, "nf", 0)  # compile
    for home in BUILTIN_HOMES:
        env = ExplorationEnv(SimConfig(home=home, state=StateConfig(image_size_px=128)))
        decision_ms.clear()
        sim_s, wall_s = 0.0, 0.0
        for seed in SEEDS:
            result = run_episode(env, "nf", seed)
            sim_s += result.sim_time_s
            wall_s += result.wall_s
        times = np.array(decision_ms)
        rows.append([home, float(np.median(times)), float(np.percentile(times, 95)), sim_s / len(SEEDS),
                     wall_s / len(SEEDS), sim_s / wall_s])  # fmt: skip
    report(
        "decision_speed",
        [
            "home",
            "decision median ms",
            "decision p95 ms",
            "NF episode sim s",
            "NF episode wall s",
            "real-time factor",
        ],  # fmt: skip
        rows,
        {
            "note": "episode wall time includes physics, 10 Hz scans, mapping and a 128 px state image"
        },
        out_dir=out_dir,
    )


if __name__ == "__main__":
    main()
