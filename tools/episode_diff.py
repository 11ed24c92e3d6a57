"""Which episodes two benches played differently: the before-and-after check of a behaviour change.

Reads two `episodes.json` files of `l2e bench` (the same homes, planners and seeds, e.g. an option
off and on), pairs their episodes by (home, planner, seed) and prints each pair whose explored area,
sim time or decision count differ, then a count of changed and unchanged episodes, of episodes
that ended early (no viewpoint left, under `EARLY_COVERAGE` of the explorable area) in each, and
of collisions in each. An episode in only one file is counted apart. With `--by-planner`, then per
planner: how many of its episodes changed and the mean per-episode change of explored area and of
AUC, with the 95 % Student-t interval (what docs/exploration.md quotes for an option's effect).

  .venv/bin/python tools/episode_diff.py runs/retrace/large_off/episodes.json \
      runs/retrace/large_on/episodes.json --by-planner
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

from l2e.evaluation.bench import mean_interval_cell

EARLY_COVERAGE = 0.97
"""an episode that ended (terminated) below this coverage ended early, with area left"""
AREA_TOLERANCE_M2 = 1e-9


def load(path: str) -> dict[tuple[str, str, int], dict]:
    """The episodes of one bench, by (home, planner, seed)."""
    records = json.loads(Path(path).read_text())
    if not isinstance(records, list):
        raise ValueError(f"{path}: not an l2e bench episodes.json (a list of episodes)")
    try:
        return {(r["home"], r["planner"], int(r["seed"])): r for r in records}
    except (KeyError, TypeError) as error:
        raise ValueError(f"{path}: an episode lacks home, planner or seed ({error})") from None


def changed(a: dict, b: dict) -> bool:
    return (
        abs(a["explored_m2"] - b["explored_m2"]) > AREA_TOLERANCE_M2
        or a["sim_time_s"] != b["sim_time_s"]
        or a["decisions"] != b["decisions"]
    )


def ended_early(episode: dict) -> bool:
    return bool(episode["terminated"]) and episode["coverage"] < EARLY_COVERAGE


def describe(episode: dict) -> str:
    end = "ended" if episode["terminated"] else "budget"
    return (
        f"{episode['explored_m2']:.2f} m2 ({episode['coverage']:.1%}), {end} at "
        f"{episode['sim_time_s']:.0f} s, AUC {episode['auc']:.4f}, {episode['collisions']} collisions"
    )


def report(before: dict, after: dict) -> list[str]:
    lines, same, different = [], 0, 0
    for key in sorted(before.keys() & after.keys()):
        a, b = before[key], after[key]
        if changed(a, b):
            different += 1
            home, planner, seed = key
            gain = b["explored_m2"] - a["explored_m2"]
            lines.append(f"{home} / {planner} / seed {seed}: {describe(a)} -> {describe(b)} "
                         f"({gain:+.2f} m2)")  # fmt: skip
        else:
            same += 1
    lines.append(f"{different} of {same + different} episodes changed, {same} unchanged")
    only = len(before.keys() ^ after.keys())
    if only:
        lines.append(f"{only} episodes in only one of the files (not compared)")
    for name, episodes in (("before", before), ("after", after)):
        early = sum(ended_early(e) for e in episodes.values())
        collisions = sum(int(e["collisions"]) for e in episodes.values())
        lines.append(f"{name}: {early} ended early, {collisions} collisions")
    return lines


def by_planner(before: dict, after: dict) -> list[str]:
    """Per planner, over the episodes in both: changed count, mean relative change of area and AUC.

    An episode whose first value is 0 has no relative change and is left out of that mean."""
    pairs_of = defaultdict(list)
    for key in sorted(before.keys() & after.keys()):
        pairs_of[key[1]].append(key)
    lines = []
    for planner, pairs in pairs_of.items():
        cells = []
        for metric in ("explored_m2", "auc"):
            change_pct = [100 * (after[k][metric] / before[k][metric] - 1) for k in pairs if before[k][metric]]
            cells.append(f"{mean_interval_cell(change_pct)} %" if change_pct else "n/a")
        n_changed = sum(changed(before[k], after[k]) for k in pairs)
        lines.append(f"{planner}: {n_changed} of {len(pairs)} changed, area {cells[0]}, AUC {cells[1]}")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("before", help="episodes.json of the first bench")
    parser.add_argument("after", help="episodes.json of the second bench")
    parser.add_argument("--by-planner", action="store_true",
                        help="then each planner's changed count and mean change of area and AUC")  # fmt: skip
    args = parser.parse_args(argv)
    try:
        before, after = load(args.before), load(args.after)
        lines = report(before, after)
        if args.by_planner:
            lines += by_planner(before, after)
    except (ValueError, OSError) as error:
        print(error, file=sys.stderr)
        return 2
    except KeyError as error:
        print(f"an episode lacks the field {error}: not an l2e bench episodes.json", file=sys.stderr)
        return 2
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
