"""Play again, with overrides, the episodes of earlier benches that ended before their budget.

For a change that acts only where an episode would end (no viewpoint left), such as
`viewpoints.last_resort_radius_m`, every other episode is the same by construction, so replaying
the ended ones measures the whole change at a fraction of a bench's cost. Give the benches' own
`--set` overrides and the change's; each ended episode is played with its own budget and start
seed, and the table says which changed and by how much (explored m2, coverage, AUC).

  .venv/bin/python -m tools.replay_ended runs/goal_rules_path/large/episodes.json \
      --set sim.progress_along_path=true --set sim.viewpoints.last_resort_radius_m=6 --out runs/x.json
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import sys
from dataclasses import asdict, replace
from pathlib import Path

from l2e.cli.options import add_config_args, sim_config
from tools.episode_diff import changed, load

PLANS_FOLDER = "../shared/maps/floorplans"


def home_spec(name: str, plans_folder: str) -> str:
    """The spec `evaluation_env` takes for a home name as episodes.json records it."""
    if name.startswith("large_") and name[6:].isdigit():
        return f"large:{name[6:]}"
    plan = Path(plans_folder) / f"{name}.json"
    return str(plan) if plan.is_file() else name


def ended_episodes(paths: list[str]) -> list[dict]:
    """The terminated episodes of every file, once each (home, planner, seed, budget: two benches
    may play the same start at different budgets)."""
    seen, ended = set(), []
    for path in paths:
        for record in load(path).values():
            key = (record["home"], record["planner"], record["seed"], record["budget_s"])
            if record["terminated"] and key not in seen:
                seen.add(key)
                ended.append(record)
    return ended


@functools.cache
def _planner(spec: str):
    """One planner per spec for the whole replay (a learned one loads its checkpoint once)."""
    from l2e.evaluation.planners import make_planner

    planner = make_planner(spec)
    planner.name = spec
    return planner


def replay(record: dict, config, plans_folder: str) -> dict:
    from l2e.evaluation.episode import evaluation_env, run_episode

    planner = _planner(record["planner"])
    episode_config = replace(config, time_budget_s=record["budget_s"])
    env = evaluation_env(home_spec(record["home"], plans_folder), episode_config, planner)
    after = asdict(run_episode(env, planner, record["seed"]))
    fields = ("explored_m2", "coverage", "auc", "sim_time_s", "terminated", "goal_switches")
    return {
        "home": record["home"], "planner": record["planner"], "seed": record["seed"],
        "before": {f: record[f] for f in fields}, "after": {f: after[f] for f in fields},
        "changed": changed(record, after),
    }  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("episodes", nargs="+", help="episodes.json files of l2e bench")
    parser.add_argument("--plans", default=PLANS_FOLDER, help="folder of the floor plans played")
    parser.add_argument("--out", help="write the replayed episodes here (JSON)")
    add_config_args(parser, positional=False,
                    help="run config YAML whose sim section sets the episodes (as l2e bench)")  # fmt: skip
    args = parser.parse_args(argv)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    try:
        config = sim_config(args)
        records = ended_episodes(args.episodes)
    except (ValueError, KeyError, FileNotFoundError, json.JSONDecodeError) as error:
        print(f"replay_ended: {error}", file=sys.stderr)
        return 2
    rows = []
    for k, record in enumerate(records, 1):
        row = replay(record, config, args.plans)
        rows.append(row)
        b, a = row["before"], row["after"]
        print(f"[{k}/{len(records)}] {row['home']} {row['planner']} seed {row['seed']}: "
              f"{'changed' if row['changed'] else 'same'}, coverage {b['coverage']:.3f} -> "
              f"{a['coverage']:.3f}, AUC {b['auc']:.3f} -> {a['auc']:.3f}, "
              f"ended {b['sim_time_s']:.0f} -> {a['sim_time_s']:.0f} s", flush=True)  # fmt: skip
    moved = [r for r in rows if r["changed"]]
    print(f"{len(moved)} of {len(rows)} ended episodes changed")
    if args.out:
        Path(args.out).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
