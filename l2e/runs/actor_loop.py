"""run_actor: the actor process, top to bottom (set up, loop, shut down).

Acts with the rule-based expert (NF unless learner.bc.expert says otherwise) until the learner
publishes its first weights, then with the latest weights it has; publishes Rollouts over zenoh;
logs every step to MCAP.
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
from l2e.common.mcaplog import McapLog, grid_msg, pose_msg, stamp, viewpoints_msg
from l2e.common.messages import (
    MessageError,
    decode_announcement,
    decode_json,
    decode_weights,
    encode_json,
    encode_rollout,
    policy_state,
    weights_digest,
)
from l2e.runs.run_config import RunConfig
from l2e.common.transport import Keys, close_session, open_session


def step_logger(log: McapLog, runner: EnvRunner, every: int, version_of):
    """on_step callback: every decision to /actor/step, maps for Foxglove every `every` steps."""
    count = {"steps": 0}

    def on_step(env, action, reward, info) -> None:
        count["steps"] += 1
        x, y, heading = env.world.robot.pose
        t = info["sim_time_s"]
        log.write("/actor/step", {
            "actor_id": runner.actor_id, "episode": runner.episode, "step": count["steps"], "sim_time_s": t,
            "x_m": x, "y_m": y, "heading_rad": heading, "action": int(action), "reward": float(reward),
            "explored_m2": info["explored_m2"], "num_viewpoints": info["num_viewpoints"],
            "collisions": info["collisions"], "home": info["home"], "policy_version": version_of(),
        }, schema_name="l2e.Step")  # fmt: skip
        if count["steps"] % every == 0:
            log.write("/map", grid_msg(env.grid.data, env.grid.origin_xy_m, env.grid.cell_size_m, t),
                      schema_name="foxglove.Grid")  # fmt: skip
            log.write("/robot/pose", {"timestamp": stamp(t), "frame_id": "map", "pose": pose_msg(x, y, heading)},
                      schema_name="foxglove.PoseInFrame")  # fmt: skip
            log.write(
                "/viewpoints",
                viewpoints_msg(env.decision.viewpoints, t),
                schema_name="foxglove.SceneUpdate",
            )

    return on_step


def log_path(run_dir: Path, actor_id: int) -> Path:
    """actor-<id>.mcap, or actor-<id>.r<n>.mcap for a restarted actor: a crash's log is kept."""
    path = run_dir / f"actor-{actor_id}.mcap"
    restart = 0
    while path.exists():
        restart += 1
        path = run_dir / f"actor-{actor_id}.r{restart}.mcap"
    return path


def run_actor(
    config: RunConfig, actor_id: int, run_dir: Path, stop: threading.Event | None = None
) -> int:
    stop = stop or threading.Event()  # `l2e actor`/`l2e learner` set it on SIGTERM and Ctrl-C
    torch.set_num_threads(1)  # actors share the machine's cores with the learner
    keys = Keys(config.run_name)
    session = open_session(config.actor_transport)
    log = McapLog(log_path(run_dir, actor_id))
    try:
        # set up: liveliness, publisher, weights, learner presence
        token = session.liveliness().declare_token(keys.alive_actor(actor_id))
        publisher = session.declare_publisher(
            keys.transitions(actor_id), congestion_control=zenoh.CongestionControl.BLOCK
        )
        announcements = session.declare_subscriber(keys.announce, zenoh.handlers.RingChannel(8))
        credits = session.declare_subscriber(keys.credits, zenoh.handlers.RingChannel(64))
        flow = {"epoch": None, "sent": 0, "acked": 0}

        def read_credits() -> None:
            while (sample := credits.try_recv()) is not None:
                try:
                    body = decode_json(sample.payload.to_bytes(), "credits")
                    taken = int(body["consumed"].get(str(actor_id), 0))
                    if (
                        body["epoch"] != flow["epoch"]
                    ):  # a new learner: nothing of ours is in flight
                        flow.update(epoch=body["epoch"], sent=taken, acked=taken)
                    flow["acked"] = max(flow["acked"], taken)
                except (MessageError, KeyError, TypeError, ValueError, AttributeError):
                    pass

        def may_send() -> bool:
            read_credits()
            return flow["epoch"] is not None and flow["sent"] - flow["acked"] < config.actors.window

        learner_presence = session.liveliness().declare_subscriber(keys.alive_learner, zenoh.handlers.RingChannel(64),
                                                                   history=True)  # fmt: skip
        actor, expert = (
            Actor(config.learner.model, seed=config.seed * 7919 + actor_id),
            ExpertActor(config.learner.bc.expert),
        )
        runner = EnvRunner(config.sim, config.schedule.train_homes, config.seed, actor_id)
        runner.on_step = step_logger(
            log, runner, config.actors.log_maps_every, lambda: actor.version
        )
        unsent: deque[bytes] = deque(maxlen=config.actors.max_unsent_rollouts)
        learner_up, dropped, steps = False, 0, 0

        def fetch_weights() -> None:
            for reply in session.get(keys.weights, timeout=5.0):
                if reply.ok is None:
                    continue
                try:
                    weights = decode_weights(reply.ok.payload.to_bytes())
                except MessageError:
                    continue
                if weights.version > actor.version:
                    actor.load(weights)
                    # what the model holds now, not what arrived: tests compare it with the
                    # learner's /learner/weights digest of the same version
                    held = weights_digest(policy_state(actor.model))
                    log.write("/actor/weights", {"version": actor.version, "digest": held})

        while not stop.is_set():
            # learner presence and new weights
            while (sample := learner_presence.try_recv()) is not None:
                up = sample.kind == zenoh.SampleKind.PUT
                if up and not learner_up:
                    fetch_weights()  # a (re)joining learner: take its current weights at once
                learner_up = up
            while (sample := announcements.try_recv()) is not None:
                try:
                    if decode_announcement(sample.payload.to_bytes()).version > actor.version:
                        fetch_weights()
                except MessageError:
                    pass
            if not learner_up and config.actors.on_learner_lost == "wait":
                time.sleep(0.1)
                continue

            # step the env and send the rollout
            demo = actor.version == 0
            policy = expert.act if demo else (lambda obs, env: actor.act(obs))
            rollout = runner.collect(
                config.actors.steps_per_rollout, policy, actor.version, demo=demo
            )
            steps += len(rollout)
            if len(unsent) == unsent.maxlen:
                dropped += 1
            unsent.append(encode_rollout(rollout))
            for episode in rollout.finished:
                log.write("/actor/episode", episode, schema_name="l2e.Episode")
            while learner_up and unsent and not stop.is_set():
                if not may_send():
                    time.sleep(0.005)  # the learner has not taken our last rollouts yet: wait
                    while (sample := learner_presence.try_recv()) is not None:
                        learner_up = sample.kind == zenoh.SampleKind.PUT
                    continue
                publisher.put(unsent.popleft())
                flow["sent"] += 1
        log.write(
            "/actor/shutdown", {"steps": steps, "dropped_rollouts": dropped, "unsent": len(unsent)}
        )
        token.undeclare()
        return 0
    except Exception:
        # tell the learner why this actor dies, then die
        session.put(
            keys.errors(actor_id),
            encode_json("error", {"actor_id": actor_id, "traceback": traceback.format_exc()}),
        )
        raise
    finally:
        log.close()
        close_session(session)
