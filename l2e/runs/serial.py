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
from l2e.actors.rollout import EnvRunner
from l2e.actors.seeds import actor_seed
from l2e.common.config import private_dir, to_dict, write_private
from l2e.common.mcaplog import McapLog, next_log_path
from l2e.common.messages import Rollout, decode_rollout, encode_rollout, rollout_to_batch
from l2e.common.spec import Batch
from l2e.common.terminal import human
from l2e.evaluation.episode import run_episode
from l2e.evaluation.policy_planner import PolicyPlanner
from l2e.learner.learner import SAC_STEP_METRICS, Learner, epoch_snapshot
from l2e.learner.schedule import UpdateSchedule
from l2e.runs.actor_loop import step_logger
from l2e.runs.learner_loop import BC_METRICS_TEMPLATE
from l2e.runs.run_config import RunConfig, seeded_learner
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


class SerialRun:
    """The actor and learner objects of one process, their counters and the run's files.
    `run_serial` drives it: demonstrations and cloning (unless resumed past them), then SAC."""

    def __init__(self, config: RunConfig, run_dir: Path, resume: bool) -> None:
        sim = config.sim
        self.config, self.run_dir = config, run_dir
        private_dir(run_dir)
        write_private(run_dir / "config.json", json.dumps(to_dict(config), indent=2))
        self.learner = Learner(
            seeded_learner(config),
            sim.state.image_size_px,
            sim.viewpoints.max_viewpoints,
            held_goal_steps=config.actors.recheck_decisions,
        )
        megabytes = self.learner.replay.nbytes / 1e6
        print(f"replay: {config.learner.replay_capacity} transitions, {megabytes:.0f} MB")
        self.counters = {"sac_env_steps": 0, "epoch": 0, "episodes": 0}
        if resume:
            if not (run_dir / CHECKPOINT).is_file():
                raise ValueError(f"--resume: no checkpoint at {run_dir / CHECKPOINT}")
            self.counters = self.learner.load(run_dir / CHECKPOINT)["counters"]
            print(f"resumed {run_dir / CHECKPOINT}: {self.counters}, phase {self.learner.phase}")
        # the same logs as a distributed run, so `l2e inspect` and a viewer read both alike
        self.log = McapLog(next_log_path(run_dir, "learner"))
        self.actor_log = McapLog(next_log_path(run_dir, "actor-0"))
        self.runner = EnvRunner(sim, config.schedule.train_homes, config.seed)
        self.actor = Actor(
            config.learner.model,
            actor_seed(config.seed, 0),
            config.actors.keep_goal,
            config.actors.recheck_decisions,
        )
        self.runner.on_step = step_logger(
            self.actor_log, self.runner, config.actors.log_maps_every, lambda: self.actor.version
        )
        self.updates = UpdateSchedule(config.schedule.updates_per_step, config.schedule.min_replay)
        self.summary: dict = {}

    def close(self) -> None:
        self.log.close()
        self.actor_log.close()

    def save(self) -> None:
        extra = {"counters": self.counters, "config": to_dict(self.config)}
        self.learner.save(self.run_dir / CHECKPOINT, extra)

    # --- demonstrations and behaviour cloning ----------------------------------------------
    def demonstrate(self, bar) -> None:
        bc, runner = self.config.learner.bc, self.runner
        expert = ExpertActor(bc.expert)
        task = bar.add_task(
            f"demonstrations ({bc.expert.upper()})", total=bc.demo_episodes, status=""
        )
        while runner.episode < bc.demo_episodes:
            holdout = runner.episode >= bc.first_holdout_episode()
            rollout = runner.collect(1, expert.act, demo=True)
            self.learner.add_demonstrations(
                through_the_wire(rollout, self.config.sim), holdout=holdout
            )
            for episode in rollout.finished:
                area = episode["explored_m2"]
                bar.update(task, advance=1, status=f"episode {area:.1f} m2")
                self.actor_log.write("/actor/episode", episode, "l2e.Episode")

    def clone(self, bar) -> None:
        """BC updates, the held-out agreement and an evaluation, then SAC starts."""
        bc, learner = self.config.learner.bc, self.learner
        task = bar.add_task("behaviour cloning", total=bc.updates, status="")
        for update in range(bc.updates):
            metrics = learner.bc_step()
            if update % 50 == 0 or update == bc.updates - 1:
                bar.update(task, completed=update + 1, status=f"loss {metrics['bc/loss']:.3f}")
                self.log.write("/learner/bc", {"phase": "bc", "update": update, **metrics},
                               "l2e.BCMetrics", BC_METRICS_TEMPLATE)  # fmt: skip
        agreement = learner.holdout_agreement()
        self.actor.load(learner.weights())
        bc_eval = evaluate(self.actor, self.config)
        self.summary["bc"] = {"holdout_agreement": agreement, "eval_explored_m2": bc_eval}
        self.log.write("/learner/bc", {"phase": "bc_done", "bc/holdout_agreement": agreement},
                       "l2e.BCMetrics", BC_METRICS_TEMPLATE)  # fmt: skip
        self.log.write("/learner/eval", {"phase": "bc_done", "eval_m2": bc_eval}, "l2e.Evaluation")
        held_out = (
            "no held-out demonstrations"
            if agreement is None
            else f"{agreement:.1%} on held-out demonstrations"
        )
        print(f"BC: agreement with {bc.expert.upper()} {held_out}; explored {human(bc_eval)} m2")
        learner.finish_bc()
        self.runner.episode = 0
        self.runner.observation = None
        self.save()

    # --- discrete SAC ----------------------------------------------------------------------
    def train_sac(self, bar) -> None:
        schedule, counters, learner, actor = (
            self.config.schedule,
            self.counters,
            self.learner,
            self.actor,
        )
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
            rollout = self.runner.collect(4, lambda obs, env: actor.act(obs), actor.version)
            learner.add(through_the_wire(rollout, self.config.sim))
            counters["sac_env_steps"] += len(rollout)
            for episode in rollout.finished:
                counters["episodes"] += 1
                last_episode = episode["explored_m2"]
                self.actor_log.write("/actor/episode", episode, "l2e.Episode")
            for _ in range(
                self.updates.due(
                    counters["sac_env_steps"], learner.sac_updates, len(learner.replay)
                )
            ):
                metrics = learner.sac_step()
                if learner.sac_updates % schedule.weights_every_updates == 0:
                    actor.load(learner.weights())
            rate = (learner.sac_updates - updates_at_start) / max(
                time.perf_counter() - started, 1e-9
            )
            bar.update(
                task,
                completed=counters["sac_env_steps"],
                status=(
                    f"last episode {human(last_episode, 3)} m2 | qf {human(metrics.get('losses/qf_loss'), 3)} "
                    f"| alpha {human(metrics.get('losses/alpha'), 3)} "
                    f"| entropy {human(metrics.get('losses/entropy'), 3)} | {rate:.1f} updates/s"
                ),
            )
            done = counters["sac_env_steps"] >= schedule.sac_env_steps
            if counters["sac_env_steps"] >= next_epoch or done:
                next_epoch += schedule.epoch_env_steps
                self.end_epoch(bar, metrics, rate)

    def end_epoch(self, bar, metrics: dict, rate: float) -> None:
        """Evaluate, log, checkpoint, and keep the acting copy for `l2e pick-epoch`."""
        counters, learner = self.counters, self.learner
        counters["epoch"] += 1
        self.actor.load(learner.weights())
        scores = evaluate(self.actor, self.config)
        record = {"phase": "sac", "epoch": counters["epoch"], "sac_env_steps": counters["sac_env_steps"],
                  "sac_updates": learner.sac_updates, "updates_per_s": rate, **metrics}  # fmt: skip
        template = {**record, **dict.fromkeys(SAC_STEP_METRICS, 0.0)}
        self.log.write("/learner/metrics", record, "l2e.LearnerMetrics", template)
        self.log.write(
            "/learner/eval",
            {"phase": "sac", "epoch": counters["epoch"], "eval_m2": scores},
            "l2e.Evaluation",
        )
        bar.console.print(
            f"epoch {counters['epoch']}: eval {human(scores)} m2, {learner.sac_updates} updates"
        )
        self.summary.setdefault("epochs", []).append(scores)
        self.save()
        snapshot = epoch_snapshot(self.run_dir, counters["epoch"])
        learner.save_policy(snapshot, {"config": to_dict(self.config)})


def run_serial(
    config: RunConfig, run_dir: Path, resume: bool = False, progress: bool = True
) -> dict:
    from rich.progress import Progress, TextColumn

    run = SerialRun(config, run_dir, resume)
    columns = [*Progress.get_default_columns(), TextColumn("{task.fields[status]}")]
    try:
        with Progress(*columns, disable=not progress) as bar:
            if run.learner.phase == "bc":
                run.demonstrate(bar)
                run.clone(bar)
            run.train_sac(bar)
        run.save()
    finally:
        run.close()  # the logs are finalized on a crash or Ctrl-C too
    return run.summary | {"counters": run.counters, "sac_updates": run.learner.sac_updates}
