"""run_learner: the learner process, top to bottom (set up, loop, shut down).

Rollouts arrive through a bounded queue; the learner takes the next one only when its updates
have caught up with the data (`schedule.updates_per_step`), so a slow learner fills the queue and
the actors' Block-congestion puts wait: nothing is dropped. Weights go out from a background thread.
"""

from __future__ import annotations

import os
import threading
import time
from collections import deque
from pathlib import Path

import zenoh

from l2e.common.config import to_dict
from l2e.common.mcaplog import McapLog
from l2e.common.messages import (
    MessageError,
    Weights,
    WeightsAnnouncement,
    decode_json,
    decode_rollout,
    encode_announcement,
    encode_json,
    encode_weights,
    rollout_to_batch,
    weights_digest,
)
from l2e.runs.run_config import RunConfig
from l2e.common.transport import Keys, close_session, open_session
from l2e.learner.learner import Learner, epoch_snapshot
from l2e.learner.schedule import UpdateSchedule

CHECKPOINT = "checkpoint.pt"


class WeightsPublisher:
    """Encodes and announces weights off the training thread; serves the latest to `get`s."""

    def __init__(self, session: zenoh.Session, keys: Keys) -> None:
        self._session, self._keys = session, keys
        self._lock = threading.Lock()
        self._latest = encode_weights(Weights(0, {}))
        self._pending: Weights | None = None
        self._wake = threading.Event()
        self._closed = False
        self.published_version = 0
        self.queryable = session.declare_queryable(keys.weights, self._on_query)
        self.announcer = session.declare_publisher(keys.announce)
        self._thread = threading.Thread(target=self._run, name="weights-publisher", daemon=True)
        self._thread.start()

    def _on_query(self, query: zenoh.Query) -> None:
        with self._lock:
            payload = self._latest
        query.reply(self._keys.weights, payload)

    def publish(self, weights: Weights) -> None:
        with self._lock:
            self._pending = weights
        self._wake.set()

    def _run(self) -> None:
        while not self._closed:
            self._wake.wait(0.5)
            self._wake.clear()
            with self._lock:
                weights, self._pending = self._pending, None
            if weights is None:
                continue
            payload = encode_weights(weights)  # about 1 MB: encode here, not in the update loop
            with self._lock:
                self._latest = payload
            self.published_version = weights.version
            self.announcer.put(encode_announcement(WeightsAnnouncement(weights.version, "sac")))

    def close(self) -> None:
        self._closed = True
        self._wake.set()
        self._thread.join(timeout=2.0)


def run_learner(
    config: RunConfig, run_dir: Path, resume: bool = False, stop: threading.Event | None = None
) -> dict:
    stop = stop or threading.Event()  # `l2e actor`/`l2e learner` set it on SIGTERM and Ctrl-C
    schedule, sim, loop = config.schedule, config.sim, config.learner_loop
    run_dir.mkdir(parents=True, exist_ok=True)
    keys = Keys(config.run_name)
    updates = UpdateSchedule(schedule.updates_per_step, schedule.min_replay)
    learner = Learner(config.learner, sim.state.image_size_px, sim.viewpoints.max_viewpoints)
    counters = {
        "sac_env_steps": 0,
        "epoch": 0,
        "demo_episodes": 0,
        "episodes": 0,
        "received": 0,
        "rejected": 0,
    }
    if resume and (run_dir / CHECKPOINT).is_file():
        counters |= learner.load(run_dir / CHECKPOINT).get("counters", {})
    session = open_session(config.transport)
    log = McapLog(run_dir / "learner.mcap")
    try:
        # set up: liveliness, bounded transitions queue, actor presence, errors, weights
        token = session.liveliness().declare_token(keys.alive_learner)
        queue = session.declare_subscriber(
            keys.transitions_all, zenoh.handlers.FifoChannel(loop.queue_capacity)
        )
        presence = session.liveliness().declare_subscriber(keys.alive_actors, zenoh.handlers.RingChannel(256),
                                                           history=True)  # fmt: skip
        errors = session.declare_subscriber(keys.errors_all, zenoh.handlers.RingChannel(16))
        status_pub = session.declare_publisher(keys.status)
        credits_pub = session.declare_publisher(keys.credits)
        epoch = int.from_bytes(os.urandom(6), "little")  # tells actors a new learner started
        consumed: dict[int, int] = {}

        def send_credits() -> None:
            credits_pub.put(
                encode_json(
                    "credits",
                    {"epoch": epoch, "consumed": {str(k): v for k, v in consumed.items()}},
                )
            )

        weights = WeightsPublisher(session, keys)

        def publish_weights() -> None:
            served = learner.weights()
            digest = weights_digest(served.state)
            log.write("/learner/weights", {"version": served.version, "digest": digest})
            weights.publish(served)

        if learner.phase == "sac":
            publish_weights()
        alive: set[str] = set()
        versions: dict[int, int] = {}
        recent: deque[float] = deque(maxlen=20)
        bc = config.learner.bc
        holdout_from = bc.first_holdout_episode()
        start = last_status = last_checkpoint = time.monotonic()
        received_at_start, updates_at_start = counters["received"], learner.sac_updates
        metrics: dict = {}

        def save() -> None:
            learner.save(run_dir / CHECKPOINT, {"counters": counters, "config": to_dict(config)})

        def ingest(sample) -> None:
            """Validate one rollout and put it in replay (demonstrations also in the BC set)."""
            try:
                rollout = decode_rollout(
                    sample.payload.to_bytes(),
                    sim.state.image_size_px,
                    sim.viewpoints.max_viewpoints,
                )
            except MessageError as error:
                counters["rejected"] += 1
                log.write("/learner/rejected", {"reason": str(error)[:200]})
                return
            counters["received"] += len(rollout)
            consumed[rollout.actor_id] = consumed.get(rollout.actor_id, 0) + 1
            send_credits()
            versions[rollout.actor_id] = rollout.policy_version
            batch = rollout_to_batch(rollout)
            if learner.phase == "bc" and rollout.demo:
                holdout = counters["demo_episodes"] >= holdout_from
                learner.add_demonstrations(batch, holdout=holdout, source=rollout.actor_id)
                counters["demo_episodes"] += len(rollout.finished)
            else:
                learner.add(batch, source=rollout.actor_id)
                if learner.phase == "sac" and not rollout.demo:
                    counters["sac_env_steps"] += len(rollout)
                    epoch = counters["sac_env_steps"] // schedule.epoch_env_steps
                    if epoch > counters["epoch"]:
                        counters["epoch"] = epoch
                        learner.save_policy(
                            epoch_snapshot(run_dir, epoch), {"config": to_dict(config)}
                        )
            for episode in rollout.finished:
                counters["episodes"] += 1
                recent.append(float(episode.get("explored_m2", 0.0)))
                log.write("/learner/episode", episode)

        while not stop.is_set():
            # actors coming and going, and actor errors
            while (sample := presence.try_recv()) is not None:
                (alive.add if sample.kind == zenoh.SampleKind.PUT else alive.discard)(
                    str(sample.key_expr)
                )
            while (sample := errors.try_recv()) is not None:
                try:
                    body = decode_json(sample.payload.to_bytes(), "error")
                    log.write("/learner/actor_error", body)
                except MessageError:
                    counters["rejected"] += 1

            # take a rollout when the updates have caught up with the data
            due = updates.due(counters["sac_env_steps"], learner.sac_updates, len(learner.replay))
            caught_up = learner.phase == "bc" or due == 0
            sample = queue.try_recv() if caught_up else None
            if sample is not None:
                ingest(sample)

            # behaviour cloning once the demonstrations are in, then SAC updates
            if learner.phase == "bc" and counters["demo_episodes"] >= bc.demo_episodes:
                for update in range(bc.updates):
                    metrics = learner.bc_step()
                    # keep draining: a full queue would stall zenoh's receive thread (and queries)
                    while (sample := queue.try_recv()) is not None:
                        ingest(sample)
                    if update % 50 == 0:
                        log.write("/learner/metrics", {"phase": "bc", "update": update, **metrics})
                    if stop.is_set():
                        break
                agreement = learner.holdout_agreement()
                log.write(
                    "/learner/metrics", {"phase": "bc_done", "bc/holdout_agreement": agreement}
                )
                learner.finish_bc()
                publish_weights()
                save()
            elif learner.phase == "sac" and len(learner.replay) >= schedule.min_replay:
                due = updates.due(counters["sac_env_steps"], learner.sac_updates, len(learner.replay))
                for _ in range(min(due, loop.max_updates_per_poll)):
                    metrics = learner.sac_step()
                    if learner.sac_updates % schedule.weights_every_updates == 0:
                        publish_weights()
            elif sample is None:
                time.sleep(0.005)

            # status, metrics and checkpoints
            now = time.monotonic()
            if now - last_status >= loop.status_period_s:
                last_status = now
                elapsed = max(now - start, 1e-9)
                status = {
                    "phase": learner.phase, "transitions_per_s": (counters["received"] - received_at_start) / elapsed,
                    "updates_per_s": (learner.sac_updates - updates_at_start) / elapsed, "sac_updates": learner.sac_updates,
                    "bc_updates": learner.bc_updates, "replay": len(learner.replay), "weights_version": weights.published_version,
                    "actor_versions": {str(k): v for k, v in versions.items()}, "alive_actors": len(alive),
                    "recent_explored_m2": list(recent)[-5:], **counters,
                    "done": counters["sac_env_steps"] >= schedule.sac_env_steps,
                }  # fmt: skip
                status_pub.put(encode_json("status", status))
                send_credits()
                log.write(
                    "/learner/metrics", {**status, **metrics}, schema_name="l2e.LearnerMetrics"
                )
                if status["done"]:
                    stop.set()
            if now - last_checkpoint >= loop.checkpoint_period_s:
                last_checkpoint = now
                save()
        save()
        queue.undeclare()  # unblocks actors waiting in a Block put before the session closes
        weights.close()
        token.undeclare()
        return counters
    finally:
        log.close()
        close_session(session)
