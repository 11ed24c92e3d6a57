"""How decided a learned policy is where it plays: the entropy of the distribution it samples from,
per decision, in large training homes.

    python bench/policy_entropy.py [--out bench/results] [--seeds 1024-1025] [--budget-scale 6]
        [--policies SPEC,...]

A policy that thrashes between goals samples among near-equals; whether a policy trained with its
goal kept (actors.keep_goal) learned flatter preferences than one trained without is read here
(docs/results.md, "Trained with the goal kept"). Per policy, over every decision of its episodes
(each home's budget times --budget-scale, drawn per seed from `large-train`, never the evaluation
suite): the
entropy of its sampling distribution over the valid viewpoints divided by log(valid ones) (0: one
viewpoint certain, 1: uniform), the top probability, and goal switches per episode. Reading the
distribution costs one more inference per decision and draws nothing, so the episodes are the ones
`l2e bench` plays. One core, one torch thread.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import torch  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from common import add_out, report  # noqa: E402

from l2e.cli.options import parse_seeds, positive  # noqa: E402
from l2e.evaluation.episode import evaluation_env, run_episode  # noqa: E402
from l2e.evaluation.planners import make_planner  # noqa: E402
from l2e.sim.env import SimConfig  # noqa: E402

POLICIES = (
    "l2e-better@1:runs/train_mix_plans_attention/best.pt",
    "l2e-better@1:runs/train_mix_plans_attention_seed1/best.pt",
    "l2e-better@1:runs/train_mix_plans_attention_seed2/best.pt",
    "l2e@1:runs/train_mix_plans_attention_better/best.pt",
    "l2e@1:runs/train_mix_plans_attention_better_seed1/best.pt",
)
"""the attention head's three seeds played with the rule and the two trained with it, all at T 1:
the distributions they learned, not the ones their temperatures sharpen"""


def measure(spec: str, planner, seeds: list[int], budget_scale: float) -> list:
    entropies, tops = [], []
    select = planner.select

    def reading(viewpoints, observation=None, decision=None):
        probs = planner.distribution(observation)[observation["action_mask"] > 0]
        probs = probs / probs.sum()
        if len(probs) > 1:
            nonzero = probs[probs > 0]
            entropies.append(float(-(nonzero * np.log(nonzero)).sum() / np.log(len(probs))))
        tops.append(float(probs.max()))
        return select(viewpoints, observation, decision)

    planner.select = reading
    env = evaluation_env("large-train", SimConfig(time_budget_scale=budget_scale), planner)
    switches = [run_episode(env, planner, seed=seed).goal_switches for seed in seeds]
    return [spec, len(tops), float(np.mean(entropies)), float(np.mean(tops)),
            float(np.mean(switches))]  # fmt: skip


def main() -> None:
    parser = add_out(argparse.ArgumentParser(description=__doc__.split("\n\n")[0]))
    parser.add_argument("--seeds", default="1024-1025",
                        help="large-train seeds, as l2e bench's --seeds (default 1024-1025)")  # fmt: skip
    parser.add_argument("--budget-scale", type=positive, default=6.0,
                        help="times each home's budget (default 6, where the thrashing showed)")  # fmt: skip
    parser.add_argument("--policies", default=",".join(POLICIES), help="planner specs, comma list")
    args = parser.parse_args()
    torch.set_num_threads(1)
    specs = args.policies.split(",")
    try:  # every argument checked, every checkpoint loaded, before the first episode
        seeds = parse_seeds(args.seeds)
        if not seeds:
            raise ValueError(f"--seeds '{args.seeds}' is an empty range")
        planners = [make_planner(spec) for spec in specs]
    except ValueError as error:
        parser.exit(2, f"policy_entropy.py: {error}\n")
    rows = [measure(spec, planner, seeds, args.budget_scale)
            for spec, planner in zip(specs, planners, strict=True)]  # fmt: skip
    columns = ["policy", "decisions", "entropy / log(valid)", "top probability",
               "goal switches per episode"]  # fmt: skip
    extra = {"seeds": seeds, "budget_scale": args.budget_scale}
    report("policy_entropy", columns, rows, extra, args.out)


if __name__ == "__main__":
    main()
