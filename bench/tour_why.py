"""Why the tour planner is level with NF+IG: how often it picks NF+IG's viewpoint, how long a
viewpoint lives, how many there are per decision.

    python bench/tour_why.py [--out bench/results]

Seed 0 of three large homes and two furnished ones, driven by the tour planner; at every decision
the tour (detour weight 0.25), the plain tour (inf) and NF+IG each pick; a viewpoint is the same one
from decision to decision while one stays within 0.75 m of it (the current-goal radius).
"""

import itertools
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import parse_out, report  # noqa: E402

from l2e.evaluation.episode import evaluation_env  # noqa: E402
from l2e.explore.planners import NearestFrontierInformationGain  # noqa: E402
from l2e.explore.tour import TourConfig, TourPlanner  # noqa: E402

HOMES = ["large:0", "large:5", "large:10", "furnished_home_1", "furnished_home_3"]
SAME_RADIUS_M = 0.75


def main() -> None:
    out_dir = parse_out(__doc__)
    agree, agree_plain, lifetimes, counts = [], [], [], []
    for home in HOMES:
        env = evaluation_env(home)
        observation, info = env.reset(seed=0)
        tour, plain = TourPlanner(), TourPlanner(TourConfig(detour_weight=math.inf))
        nfig = NearestFrontierInformationGain()
        ids = itertools.count()
        alive: dict[int, tuple[tuple[float, float], float]] = {}  # id -> (where, first seen s)
        done = False
        while not done:
            viewpoints, now = env.decision.viewpoints, info["sim_time_s"]
            counts.append(len(viewpoints))
            chosen = tour.select(viewpoints, observation, env.decision)
            agree.append(chosen == nfig.select(viewpoints))
            agree_plain.append(
                plain.select(viewpoints, observation, env.decision) == nfig.select(viewpoints)
            )
            seen: dict[int, tuple[tuple[float, float], float]] = {}
            for v in viewpoints:
                same = [k for k, (xy, _) in alive.items() if math.dist(xy, v.xy_m) <= SAME_RADIUS_M]
                key = same[0] if same else next(ids)
                seen[key] = (v.xy_m, alive[key][1] if same else now)
            lifetimes += [now - born for k, (_, born) in alive.items() if k not in seen]
            alive = seen
            observation, _, terminated, truncated, info = env.step(chosen)
            done = terminated or truncated
    rows = [
        ["decisions", len(agree)],
        ["tour (0.25) picks NF+IG's viewpoint, share", float(np.mean(agree))],
        ["plain tour picks NF+IG's viewpoint, share", float(np.mean(agree_plain))],
        ["viewpoint lifetime s, median", float(np.median(lifetimes))],
        ["viewpoint lifetime s, 75th percentile", float(np.percentile(lifetimes, 75))],
        ["viewpoint lifetime s, 90th percentile", float(np.percentile(lifetimes, 90))],
        ["viewpoints per decision, median", float(np.median(counts))],
        ["viewpoints per decision, 90th percentile", float(np.percentile(counts, 90))],
        ["decisions at the cap of 32, share", float(np.mean(np.array(counts) >= 32))],
    ]
    report("tour_why", ["measure", "value"], rows, {"homes": HOMES}, out_dir=out_dir)


if __name__ == "__main__":
    main()
