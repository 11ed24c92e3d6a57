"""`l2e train --serial`: the actor and learner objects taking turns in one process (no network).

Demonstrations from the expert (NF by default), behaviour cloning, then discrete SAC with an
evaluation every epoch.
"""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from l2e.actors.actor import Actor, ExpertActor
from l2e.evaluation.policy_planner import PolicyPlanner
from l2e.actors.rollout import EnvRunner
from l2e.common.config import to_dict
from l2e.common.messages import Rollout, decode_rollout, encode_rollout, rollout_to_batch
from l2e.common.spec import Batch
from l2e.runs.run_config import RunConfig
from l2e.evaluation.episode import run_episode
from l2e.learner.learner import Learner, epoch_snapshot
from l2e.learner.schedule import UpdateSchedule
from l2e.sim.env import ExplorationEnv

CHECKPOINT = "checkpoint.pt"


def through_the_wire(rollout: Rollout, sim) -> Batch:
    """The rollout encoded, decoded and validated as the learner process does it (well under a
    millisecond), so serial training runs the wire format and its checks too."""
    payload = encode_rollout(rollout)
    return rollout_to_batch(
        decode_rollout(payload, sim.state.image_size_px, sim.viewpoints.max_viewpoints)
    )


def evaluate(actor: Actor, config: RunConfig) -> dict[str, float]:
    """Greedy episodes on the eval homes and seeds: mean explored m2 per home."""
    planner = PolicyPlanner(actor)
    out = {}
    for home in config.schedule.eval_homes:
        env = ExplorationEnv(replace(config.sim, home=home))
        areas = [run_episode(env, planner, seed).explored_m2 for seed in config.schedule.eval_seeds]
        out[home] = float(np.mean(areas))
    return out


class MetricsLog:
    """One JSON object per line in runs/<name>/metrics.jsonl (flushed: a crash loses nothing)."""

    def __init__(self, path: Path) -> None:
        self.handle = path.open("a")

    def write(self, record: dict) -> None:
        self.handle.write(json.dumps(record) + "\n")
        self.handle.flush()

    def close(self) -> None:
        self.handle.close()


def run_serial(
    config: RunConfig, run_dir: Path, resume: bool = False, progress: bool = True
) -> dict:
    from rich.progress import Progress, TextColumn

    schedule, sim = config.schedule, config.sim
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "config.json").write_text(json.dumps(to_dict(config), indent=2))
    learner = Learner(config.learner, sim.state.image_size_px, sim.viewpoints.max_viewpoints)
    print(
        f"replay: {config.learner.replay_capacity} transitions, {learner.replay.nbytes / 1e6:.0f} MB"
    )
    counters = {"sac_env_steps": 0, "epoch": 0, "episodes": 0}
    if resume:
        if not (run_dir / CHECKPOINT).is_file():
            raise ValueError(f"--resume: no checkpoint at {run_dir / CHECKPOINT}")
        counters = learner.load(run_dir / CHECKPOINT)["counters"]
        print(f"resumed {run_dir / CHECKPOINT}: {counters}, phase {learner.phase}")
    log = MetricsLog(run_dir / "metrics.jsonl")
    runner = EnvRunner(sim, schedule.train_homes, config.seed)
    actor = Actor(config.learner.model, config.seed)
    summary: dict = {}
    updates = UpdateSchedule(schedule.updates_per_step, schedule.min_replay)

    def save() -> None:
        learner.save(run_dir / CHECKPOINT, {"counters": counters, "config": to_dict(config)})

    columns = [*Progress.get_default_columns(), TextColumn("{task.fields[status]}")]
    with Progress(*columns, disable=not progress) as bar:
        # demonstrations and behaviour cloning
        if learner.phase == "bc":
            expert = ExpertActor(config.learner.bc.expert)
            episodes = config.learner.bc.demo_episodes
            holdout_from = config.learner.bc.first_holdout_episode()
            label = f"demonstrations ({config.learner.bc.expert.upper()})"
            task = bar.add_task(label, total=episodes, status="")
            while runner.episode < episodes:
                holdout = runner.episode >= holdout_from
                rollout = runner.collect(1, expert.act, demo=True)
                learner.add_demonstrations(through_the_wire(rollout, sim), holdout=holdout)
                for episode in rollout.finished:
                    area = episode["explored_m2"]
                    bar.update(task, advance=1, status=f"episode {area:.1f} m2")
                    log.write({"phase": "demo", "actor/explored_m2": area, "home": episode["home"]})
            task = bar.add_task("behaviour cloning", total=config.learner.bc.updates, status="")
            for update in range(config.learner.bc.updates):
                metrics = learner.bc_step()
                if update % 50 == 0 or update == config.learner.bc.updates - 1:
                    bar.update(task, completed=update + 1, status=f"loss {metrics['bc/loss']:.3f}")
                    log.write({"phase": "bc", "update": update, **metrics})
            agreement = learner.holdout_agreement()
            actor.load(learner.weights())
            bc_eval = evaluate(actor, config)
            summary["bc"] = {"holdout_agreement": agreement, "eval_explored_m2": bc_eval}
            log.write({"phase": "bc_done", "bc/holdout_agreement": agreement, "eval": bc_eval})
            expert_name = config.learner.bc.expert.upper()
            print(
                f"BC: agreement with {expert_name} on held-out demonstrations {agreement}, "
                f"explored {bc_eval}"
            )
            learner.finish_bc()
            runner.episode = 0
            runner.observation = None
            save()

        # discrete SAC
        actor.load(learner.weights())
        task = bar.add_task(
            "SAC", total=schedule.sac_env_steps, completed=counters["sac_env_steps"], status=""
        )
        started, updates_at_start = time.perf_counter(), learner.sac_updates
        metrics: dict = {}
        last_episode = float("nan")
        next_epoch = (
            counters["sac_env_steps"] // schedule.epoch_env_steps + 1
        ) * schedule.epoch_env_steps
        while counters["sac_env_steps"] < schedule.sac_env_steps:
            rollout = runner.collect(4, lambda obs, env: actor.act(obs), actor.version)
            learner.add(through_the_wire(rollout, sim))
            counters["sac_env_steps"] += len(rollout)
            for episode in rollout.finished:
                counters["episodes"] += 1
                last_episode = episode["explored_m2"]
                log.write({"phase": "sac", "actor/explored_m2": last_episode, "home": episode["home"],
                           "policy_version": episode["policy_version"], "env_steps": counters["sac_env_steps"]})  # fmt: skip
            for _ in range(updates.due(counters["sac_env_steps"], learner.sac_updates, len(learner.replay))):
                metrics = learner.sac_step()
                if learner.sac_updates % schedule.weights_every_updates == 0:
                    actor.load(learner.weights())
            rate = (learner.sac_updates - updates_at_start) / max(
                time.perf_counter() - started, 1e-9
            )
            bar.update(task, completed=counters["sac_env_steps"], status=(
                f"episode {last_episode:.1f} m2 | qf {metrics.get('losses/qf_loss', float('nan')):.3f} "
                f"| alpha {metrics.get('losses/alpha', float('nan')):.3f} "
                f"| entropy {metrics.get('losses/entropy', float('nan')):.2f} | {rate:.1f} updates/s"))  # fmt: skip
            if (
                counters["sac_env_steps"] >= next_epoch
                or counters["sac_env_steps"] >= schedule.sac_env_steps
            ):
                counters["epoch"] += 1
                next_epoch += schedule.epoch_env_steps
                actor.load(learner.weights())
                scores = evaluate(actor, config)
                log.write({"phase": "epoch", "epoch": counters["epoch"], "env_steps": counters["sac_env_steps"],
                           "sac_updates": learner.sac_updates, "eval": scores, "updates_per_s": rate, **metrics})  # fmt: skip
                bar.console.print(
                    f"epoch {counters['epoch']}: eval {scores}, {learner.sac_updates} updates"
                )
                summary.setdefault("epochs", []).append(scores)
                save()
                learner.save_policy(
                    epoch_snapshot(run_dir, counters["epoch"]), {"config": to_dict(config)}
                )
    save()
    log.close()
    summary["counters"] = counters
    summary["sac_updates"] = learner.sac_updates
    return summary
