"""Pick N of `l2e-hold/N` on training homes: the N whose mean area, as a ratio to plain holding
(`l2e-hold`) in the same home, is highest, each home weighing the same.

The episodes come from `l2e bench` runs that played `l2e-hold:CK` beside `l2e-hold/N:CK` for
each N on training homes only (docs/results.md, "Re-asking a held policy"):

  l2e bench --homes "plans:../shared/maps/floorplans#train" --seeds 1 \
      --planners l2e-hold:$C,l2e-hold/3:$C,l2e-hold/5:$C,l2e-hold/10:$C \
      --set sim.progress_along_path=true --out runs/recheck/select_plans
  .venv/bin/python tools/pick_recheck.py runs/recheck/select_plans/episodes.json \
      runs/recheck/select_home/episodes.json

Prints each N's mean ratio and, last, the N picked.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

HOLDING = "l2e-hold"


def recheck_of(planner: str) -> str | None:
    """'3' for `l2e-hold/3:CK`, 'hold' for `l2e-hold:CK`, None for any other planner."""
    name = planner.split(":", 1)[0].split("@", 1)[0]
    base, _, n = name.partition("/")
    if base != HOLDING:
        return None
    return n or "hold"


def mean_ratios(episode_files: list[Path]) -> dict[str, float]:
    """N -> the mean over homes of N's mean area over holding's mean area in that home."""
    ratios: dict[str, list[float]] = defaultdict(list)
    for path in episode_files:
        areas: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
        for episode in json.loads(path.read_text()):
            n = recheck_of(episode["planner"])
            if n is not None:
                areas[episode["home"]][n].append(episode["explored_m2"])
        for home, by_n in areas.items():
            if "hold" not in by_n:
                raise ValueError(f"{path}: {home} has no {HOLDING} episode to compare with")
            base = float(np.mean(by_n["hold"]))
            for n, values in by_n.items():
                ratios[n].append(float(np.mean(values)) / base)
    return {n: float(np.mean(values)) for n, values in ratios.items()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("episodes", nargs="+", type=Path, help="episodes.json of l2e bench runs")
    args = parser.parse_args(argv)
    try:
        means = mean_ratios(args.episodes)
    except (OSError, ValueError, KeyError) as error:
        print(f"pick_recheck: {error}", file=sys.stderr)
        return 2
    candidates = [n for n in means if n != "hold"]
    if not candidates:
        print("pick_recheck: no l2e-hold/N episodes", file=sys.stderr)
        return 2
    for n in sorted(means, key=lambda n: (n != "hold", int(n) if n.isdigit() else 0)):
        print(f"{n}: {means[n]:.3f}")
    print(max(candidates, key=lambda n: means[n]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
