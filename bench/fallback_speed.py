"""What the diagonal fallback of the viewpoint search costs per decision.

    python bench/fallback_speed.py [--out bench/results]

`viewpoints.diagonal_fallback` (on by default since 2026-12-24) searches a second time, to all 8
neighbours, for every frontier whose 4-connected search found no viewpoint. Its cost is the time of
`find_frontiers` at a decision, measured here on the same maps both ways: NF plays each built-in
home (seed 0, fallback on), every decision's grid, robot cell and reachable mask are kept, and
`find_frontiers` is then timed on each of them with the fallback off and on, alternating, best of
three. Also counted: the frontiers that got a viewpoint only from the fallback. One core.
"""

from __future__ import annotations

import copy
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from common import parse_out, report  # noqa: E402

from l2e.evaluation.episode import evaluation_env, run_episode  # noqa: E402
from l2e.evaluation.planners import make_planner  # noqa: E402
from l2e.explore import decision as decision_module  # noqa: E402
from l2e.explore.frontiers import find_frontiers  # noqa: E402
from l2e.explore.viewpoints import ViewpointConfig  # noqa: E402
from l2e.sim.homes import BUILTIN_HOMES  # noqa: E402

REPEATS = 3


def recorded_decisions(home: str) -> list[tuple]:
    """(grid, robot cell, reachable, navigable) of every decision of one NF episode."""
    kept: list[tuple] = []
    original = decision_module.find_frontiers

    def keep(grid, robot_ij, config, reachable=None, navigable=None, **kwargs):
        kept.append((copy.deepcopy(grid), robot_ij, reachable.copy(), navigable.copy()))
        return original(grid, robot_ij, config, reachable, navigable=navigable, **kwargs)

    decision_module.find_frontiers = keep
    try:
        planner = make_planner("nf")
        run_episode(evaluation_env(home, planner=planner), planner, 0)
    finally:
        decision_module.find_frontiers = original
    return kept


def time_ms(decisions, config) -> float:
    start = time.perf_counter()
    for grid, robot_ij, reachable, navigable in decisions:
        find_frontiers(grid, robot_ij, config, reachable, navigable=navigable)
    return (time.perf_counter() - start) * 1e3 / len(decisions)


def rescued_frontiers(decision, off, on) -> int:
    """Frontiers of one decision with a viewpoint only thanks to the fallback."""
    grid, robot_ij, reachable, navigable = decision
    without = find_frontiers(grid, robot_ij, off, reachable, navigable=navigable)
    with_it = find_frontiers(grid, robot_ij, on, reachable, navigable=navigable)
    return sum(
        a.viewpoint_ij is None and b.viewpoint_ij is not None
        for a, b in zip(without, with_it, strict=True)
    )


def main() -> None:
    out = parse_out(__doc__)
    on = ViewpointConfig()
    off = replace(on, diagonal_fallback=False)
    rows = []
    for home in BUILTIN_HOMES:
        decisions = recorded_decisions(home)
        time_ms(decisions[:2], off), time_ms(decisions[:2], on)  # numba's code loaded
        best = {"off": np.inf, "on": np.inf}
        for _ in range(REPEATS):
            best["off"] = min(best["off"], time_ms(decisions, off))
            best["on"] = min(best["on"], time_ms(decisions, on))
        rescued = sum(rescued_frontiers(decision, off, on) for decision in decisions)
        rows.append([home, len(decisions), best["off"], best["on"], best["on"] / best["off"],
                     rescued])  # fmt: skip
        print(rows[-1], flush=True)
    report(
        "fallback_speed",
        [
            "home",
            "decisions",
            "find_frontiers ms, off",
            "find_frontiers ms, on",
            "x off",
            "frontiers rescued",
        ],
        rows,
        out_dir=out,
    )


if __name__ == "__main__":
    main()
