"""run_actor: the actor process, top to bottom (set up, loop, shut down), around ActorProcess.

Acts with the rule-based expert (NF unless learner.bc.expert says otherwise) until the learner
publishes its first weights, then with the latest weights it has; publishes Rollouts over zenoh;
logs every step to MCAP. A new learner (its credits carry a new epoch) is followed whatever it
serves: a fresh one in behaviour cloning gets demonstrations again, a resumed one its weights.
"""

from __future__ import annotations

import threading
import time
import traceback
from collections import deque
from pathlib import Path

import torch
import zenoh

from l2e.actors.actor import Actor, ExpertActor
from l2e.actors.rollout import EnvRunner
from l2e.actors.seeds import actor_seed
from l2e.common import scene_msgs
from l2e.common.mcaplog import McapLog, next_log_path
from l2e.common.messages import (
    MessageError,
    decode_announcement,
    decode_credits,
    decode_weights,
    encode_body,
    encode_rollout,
    policy_state,
    weights_digest,
)
from l2e.common.signing import run_key
from l2e.common.transport import Keys, close_session, open_session
from l2e.explore.observation import PATH_SAMPLE_S
from l2e.runs.run_config import RunConfig


def step_logger(log: McapLog, runner: EnvRunner, every: int, version_of):
    """on_step callback: every decision to /actor/step; every `every` decisions, what a viewer
    draws: /map, /tf (map -> base_link), /robot/pose and /scene (viewpoints, goal, path)."""
    count = {"steps": 0}

    def on_step(env, action, reward, info) -> None:
        count["steps"] += 1
        x, y, heading = env.world.robot.pose
        log.write("/actor/step", {
            "actor_id": runner.actor_id, "episode": runner.episode, "step": count["steps"],
            "sim_time_s": info["sim_time_s"], "x_m": x, "y_m": y, "heading_rad": heading, "action": int(action),
            "reward": float(reward), "explored_m2": info["explored_m2"], "num_viewpoints": info["num_viewpoints"],
            "collisions": info["collisions"], "home": info["home"], "policy_version": version_of(),
        }, schema_name="l2e.Step")  # fmt: skip
        if count["steps"] % every == 0:
            log_scene(log, env)

    return on_step


def log_scene(log: McapLog, env) -> None:
    """The env's state as Foxglove messages, stamped on the log's clock."""
    now = log.now_ns()
    x, y, heading = env.world.robot.pose
    grid = env.grid
    log.write_proto(
        "/map", scene_msgs.grid_msg(grid.data, grid.origin_xy_m, grid.cell_size_m, now), now
    )
    log.write_proto("/tf", scene_msgs.robot_transform_msg(x, y, heading, now), now)
    log.write_proto("/robot/pose", scene_msgs.robot_pose_msg(x, y, heading, now), now)
    path = env.trajectory[:: max(1, round(PATH_SAMPLE_S / env.config.control_period_s))] + [
        env.world.robot.pose
    ]
    viewpoints = [v.xy_m for v in env.decision.viewpoints]
    scene = scene_msgs.scene_msg(viewpoints, env.explorer.goal_xy_m, [p[:2] for p in path], now)
    log.write_proto("/scene", scene, now)


def log_path(run_dir: Path, actor_id: int) -> Path:
    """actor-<id>.mcap, or actor-<id>.r<n>.mcap for a restarted actor: a crash's log is kept."""
    return next_log_path(run_dir, f"actor-{actor_id}")


class ActorProcess:
    """The actor, its env runner and its zenoh endpoints; `run_actor` drives it."""

    def __init__(self, config: RunConfig, actor_id: int, session: zenoh.Session, log: McapLog):
        self.config, self.actor_id, self.session, self.log = config, actor_id, session, log
        keys = self.keys = Keys(config.run_name)
        self.key = run_key(config.run_name, [config.transport, config.actor_transport])
        self.token = session.liveliness().declare_token(keys.alive_actor(actor_id))
        self.publisher = session.declare_publisher(
            keys.transitions(actor_id), congestion_control=zenoh.CongestionControl.BLOCK
        )
        self.announcements = session.declare_subscriber(
            keys.announce, zenoh.handlers.RingChannel(8)
        )
        self.credits = session.declare_subscriber(keys.credits, zenoh.handlers.RingChannel(64))
        self.learner_presence = session.liveliness().declare_subscriber(
            keys.alive_learner, zenoh.handlers.RingChannel(64), history=True
        )
        self.flow = {"epoch": None, "sent": 0, "acked": 0}
        """credits: rollouts sent and taken by the learner of `epoch`"""
        self.actor = Actor(
            config.learner.model,
            actor_seed(config.seed, actor_id),
            config.actors.keep_goal,
            config.actors.recheck_decisions,
        )
        self.expert = ExpertActor(config.learner.bc.expert)
        self.runner = EnvRunner(config.sim, config.schedule.train_homes, config.seed, actor_id)
        self.runner.on_step = step_logger(
            log, self.runner, config.actors.log_maps_every, lambda: self.actor.version
        )
        self.unsent: deque[bytes] = deque(maxlen=config.actors.max_unsent_rollouts)
        self.learner_up, self.dropped, self.steps = False, 0, 0

    # --- the learner and its weights -------------------------------------------------------
    def poll_learner(self) -> None:
        """Learner presence, its announcements of new weights, and its credits."""
        while (sample := self.learner_presence.try_recv()) is not None:
            up = sample.kind == zenoh.SampleKind.PUT
            if up and not self.learner_up:
                self.fetch_weights()  # a (re)joining learner: take its current weights at once
            self.learner_up = up
        while (sample := self.announcements.try_recv()) is not None:
            try:
                if (
                    decode_announcement(self.key.open(sample.payload.to_bytes())).version
                    > self.actor.version
                ):
                    self.fetch_weights()
            except MessageError:
                pass
        self.read_credits()

    def fetch_weights(self, from_new_learner: bool = False) -> None:
        """Load the learner's current weights if newer; from a new learner, whatever it serves:
        version 0 (it is cloning, no weights yet) sends this actor back to demonstrating."""
        for reply in self.session.get(self.keys.weights, timeout=5.0):
            if reply.ok is None:
                continue
            try:
                weights = decode_weights(self.key.open(reply.ok.payload.to_bytes()))
            except MessageError:
                continue
            if weights.version == 0:
                if from_new_learner:
                    self.actor.version = 0
            elif from_new_learner or weights.version > self.actor.version:
                self.actor.load(weights)
                # what the model holds now, not what arrived: tests compare it with the
                # learner's /learner/weights digest of the same version
                held = weights_digest(policy_state(self.actor.model))
                self.log.write("/actor/weights", {"version": self.actor.version, "digest": held})

    def read_credits(self) -> None:
        flow = self.flow
        while (sample := self.credits.try_recv()) is not None:
            try:
                epoch, consumed = decode_credits(self.key.open(sample.payload.to_bytes()))
            except MessageError:
                continue
            taken = consumed.get(str(self.actor_id), 0)
            if epoch != flow["epoch"]:  # a new learner: nothing of ours is in flight
                flow.update(epoch=epoch, sent=taken, acked=taken)
                self.fetch_weights(from_new_learner=True)
            flow["acked"] = max(flow["acked"], taken)

    def may_send(self) -> bool:
        self.read_credits()
        flow = self.flow
        return (
            flow["epoch"] is not None and flow["sent"] - flow["acked"] < self.config.actors.window
        )

    # --- acting and sending ----------------------------------------------------------------
    def step(self) -> None:
        """One rollout: the expert while demonstrating (no weights yet), else the policy."""
        actor = self.actor
        demo = actor.version == 0
        policy = self.expert.act if demo else (lambda obs, env: actor.act(obs))
        rollout = self.runner.collect(
            self.config.actors.steps_per_rollout, policy, actor.version, demo=demo
        )
        self.steps += len(rollout)
        if len(self.unsent) == self.unsent.maxlen:
            self.dropped += 1
        self.unsent.append(self.key.seal(encode_rollout(rollout)))
        for episode in rollout.finished:
            self.log.write("/actor/episode", episode, schema_name="l2e.Episode")

    def send(self, stop: threading.Event) -> None:
        """Publish the buffered rollouts as the learner's credits allow."""
        while self.learner_up and self.unsent and not stop.is_set():
            if not self.may_send():
                time.sleep(0.005)  # the learner has not taken our last rollouts yet: wait
                while (sample := self.learner_presence.try_recv()) is not None:
                    self.learner_up = sample.kind == zenoh.SampleKind.PUT
                continue
            self.publisher.put(self.unsent.popleft())
            self.flow["sent"] += 1

    def close(self) -> None:
        summary = {
            "steps": self.steps,
            "dropped_rollouts": self.dropped,
            "unsent": len(self.unsent),
        }
        self.log.write("/actor/shutdown", summary)
        self.token.undeclare()


def run_actor(
    config: RunConfig, actor_id: int, run_dir: Path, stop: threading.Event | None = None
) -> int:
    stop = stop or threading.Event()  # `l2e actor`/`l2e learner` set it on SIGTERM and Ctrl-C
    torch.set_num_threads(1)  # actors share the machine's cores with the learner
    session = open_session(config.actor_transport)
    log = McapLog(log_path(run_dir, actor_id))
    try:
        process = ActorProcess(config, actor_id, session, log)
        while not stop.is_set():
            process.poll_learner()
            if not process.learner_up and config.actors.on_learner_lost == "wait":
                time.sleep(0.1)
                continue
            process.step()
            process.send(stop)
        process.close()
        return 0
    except Exception:
        # tell the learner why this actor dies, then die
        key = run_key(config.run_name, [config.transport, config.actor_transport])
        session.put(
            Keys(config.run_name).errors(actor_id),
            key.seal(
                encode_body("error", {"actor_id": actor_id, "traceback": traceback.format_exc()})
            ),
        )
        raise
    finally:
        log.close()
        close_session(session)
