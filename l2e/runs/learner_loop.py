"""run_learner: the learner process, top to bottom (set up, loop, shut down), around LearnerProcess.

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

from l2e.common.config import private_dir, to_dict
from l2e.common.mcaplog import McapLog, next_log_path
from l2e.common.messages import (
    MessageError,
    Weights,
    WeightsAnnouncement,
    decode_error,
    decode_rollout,
    encode_announcement,
    encode_body,
    encode_weights,
    rollout_to_batch,
    weights_digest,
)
from l2e.common.signing import RunKey, run_key
from l2e.common.transport import Keys, close_session, open_session
from l2e.learner.learner import SAC_STEP_METRICS, Learner, epoch_snapshot
from l2e.learner.schedule import UpdateSchedule
from l2e.runs.edge_queue import EdgeQueue
from l2e.runs.run_config import RunConfig, seeded_learner

BC_METRICS_TEMPLATE = {"phase": "bc", "update": 0, "bc/loss": 0.0, "bc/train_agreement": 0.0,
                       "bc/holdout_agreement": 0.0}  # fmt: skip
"""every field a /learner/bc record can have (the channel's schema)"""

CHECKPOINT = "checkpoint.pt"
REPLAY = "replay.npz"
"""the replay's transitions, saved every `learner_loop.replay_checkpoint_period_s` and at shutdown"""
DEMOS, HOLDOUT = "demos.npz", "holdout.npz"
"""the demonstrations to clone and those kept out to measure agreement, saved with every checkpoint
while behaviour cloning has not finished: a run stopped before or during BC resumes it"""
VERSION_RESUME_BITS = 32


class WeightsPublisher:
    """Encodes and announces weights off the training thread; serves the latest to `get`s."""

    def __init__(self, session: zenoh.Session, keys: Keys, key: RunKey) -> None:
        self._session, self._keys, self._key = session, keys, key
        self._lock = threading.Lock()
        self._latest = key.seal(encode_weights(Weights(0, {})))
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
            payload = self._key.seal(
                encode_weights(weights)
            )  # about 1 MB: here, not in the update loop
            with self._lock:
                self._latest = payload
            self.published_version = weights.version
            self.announcer.put(
                self._key.seal(encode_announcement(WeightsAnnouncement(weights.version)))
            )

    def close(self) -> None:
        self._closed = True
        self._wake.set()
        self._thread.join(timeout=2.0)


class LearnerProcess:
    """The Learner and what the process keeps around it: counters, the run's MCAP log, the zenoh
    endpoints. `run_learner` drives it; each method is one step of that loop."""

    def __init__(self, config: RunConfig, run_dir: Path, resume: bool) -> None:
        sim = config.sim
        self.config, self.run_dir = config, run_dir
        self.keys = Keys(config.run_name)
        self.key = run_key(config.run_name, [config.transport, config.actor_transport])
        self.updates = UpdateSchedule(config.schedule.updates_per_step, config.schedule.min_replay)
        self.learner = Learner(
            seeded_learner(config),
            sim.state.image_size_px,
            sim.viewpoints.max_viewpoints,
            held_goal_steps=config.actors.recheck_decisions,
        )
        self.counters = {"sac_env_steps": 0, "epoch": 0, "demo_episodes": 0, "episodes": 0,
                         "received": 0, "rejected": 0}  # fmt: skip
        self.restored = 0
        """transitions the replay got back from its checkpoint on resume"""
        if resume and (run_dir / CHECKPOINT).is_file():
            self.counters |= self.learner.load(run_dir / CHECKPOINT).get("counters", {})
            # versions stay monotone across resumes: the weights a crashed learner published after
            # its checkpoint never share a number with the resumed one's (resume k starts at k << 32)
            self.counters["resumes"] = self.counters.get("resumes", 0) + 1
            self.learner.version = max(
                self.learner.version, self.counters["resumes"] << VERSION_RESUME_BITS
            )
            if (run_dir / REPLAY).is_file():
                self.restored = self.learner.replay.load(run_dir / REPLAY)
            if self.learner.phase == "bc":
                self._restore_demonstrations()
        self.alive: set[str] = set()
        self.versions: dict[int, int] = {}
        """the weights version each actor last acted with"""
        self.consumed: dict[int, int] = {}
        """rollouts taken per actor: the credits that open the actors' windows"""
        self.recent: deque[float] = deque(maxlen=20)
        self.epoch = int.from_bytes(os.urandom(6), "little")  # tells actors a new learner started
        self.metrics: dict = {}
        self.start = time.monotonic()
        self.received_at_start = self.counters["received"]
        self.updates_at_start = self.learner.sac_updates

    def _restore_demonstrations(self) -> None:
        """Back to BC where it stopped: the demonstrations from their files, or, when they are
        missing (a kill before the first checkpoint that had them), collected again from none."""
        learner = self.learner
        if (self.run_dir / DEMOS).is_file():
            learner.demos.load(self.run_dir / DEMOS)
            if (self.run_dir / HOLDOUT).is_file():
                learner.holdout.load(self.run_dir / HOLDOUT)
        else:
            self.counters["demo_episodes"] = 0

    def open(self, session: zenoh.Session, log: McapLog) -> None:
        """Liveliness, the bounded transitions queue, actor presence, errors, status, weights."""
        keys, loop = self.keys, self.config.learner_loop
        self.session, self.log = session, log
        self.queue = EdgeQueue(loop.queue_capacity, loop.queue_bytes, loop.max_message_bytes)
        self.queue_subscriber = session.declare_subscriber(keys.transitions_all, self.queue)
        self.presence = session.liveliness().declare_subscriber(
            keys.alive_actors, zenoh.handlers.RingChannel(256), history=True
        )
        self.errors = session.declare_subscriber(keys.errors_all, zenoh.handlers.RingChannel(16))
        self.status_pub = session.declare_publisher(keys.status)
        self.credits_pub = session.declare_publisher(keys.credits)
        self.weights = WeightsPublisher(session, keys, self.key)
        if self.learner.phase == "sac":
            self.publish_weights()
        # last: actors that see this learner appear query its weights at once
        self.token = session.liveliness().declare_token(keys.alive_learner)

    def close(self) -> None:
        self.save(replay=True)
        self.queue.close()  # frees a receive thread waiting for room, then no more arrive
        self.queue_subscriber.undeclare()  # unblocks actors waiting in a Block put before the session closes
        self.weights.close()
        self.token.undeclare()

    # --- what arrives ----------------------------------------------------------------------
    def poll_peers(self) -> None:
        """Actors coming and going, and actor errors."""
        while (sample := self.presence.try_recv()) is not None:
            (self.alive.add if sample.kind == zenoh.SampleKind.PUT else self.alive.discard)(
                str(sample.key_expr)
            )
        while (sample := self.errors.try_recv()) is not None:
            try:
                self.log.write(
                    "/learner/actor_error", decode_error(self.key.open(sample.payload.to_bytes()))
                )
            except MessageError:
                self.counters["rejected"] += 1

    def take_rollout(self) -> bool:
        """Take the next rollout when the updates have caught up with the data (a slow learner
        fills the queue and the actors wait: nothing is dropped). True if one was taken."""
        learner, counters = self.learner, self.counters
        due = self.updates.due(counters["sac_env_steps"], learner.sac_updates, len(learner.replay))
        if learner.phase != "bc" and due > 0:
            return False
        # rejections cost microseconds: drain a run of them in one pass, so a flood of garbage
        # does not stand between the real rollouts and the learner (one accepted rollout ends it)
        for _ in range(self.config.learner_loop.max_rejects_per_poll):
            sample = self.queue.try_recv()
            if sample is None:
                return False
            if self.ingest(sample):
                return True
        return True

    def ingest(self, payload: bytes) -> bool:
        """Validate one rollout and put it in replay (demonstrations also in the BC set)."""
        sim, counters, learner = self.config.sim, self.counters, self.learner
        try:
            rollout = decode_rollout(
                self.key.open(payload), sim.state.image_size_px, sim.viewpoints.max_viewpoints,
                max_steps=self.config.actors.steps_per_rollout,
            )  # fmt: skip
        except MessageError as error:
            counters["rejected"] += 1
            self.log.write("/learner/rejected", {"reason": str(error)[:200]})
            return False
        counters["received"] += len(rollout)
        self.consumed[rollout.actor_id] = self.consumed.get(rollout.actor_id, 0) + 1
        self.send_credits()
        self.versions[rollout.actor_id] = rollout.policy_version
        batch = rollout_to_batch(rollout)
        if learner.phase == "bc" and rollout.demo:
            holdout = counters["demo_episodes"] >= self.config.learner.bc.first_holdout_episode()
            learner.add_demonstrations(batch, holdout=holdout, source=rollout.actor_id)
            counters["demo_episodes"] += len(rollout.finished)
        else:
            learner.add(batch, source=rollout.actor_id)
            if learner.phase == "sac" and not rollout.demo:
                counters["sac_env_steps"] += len(rollout)
                self._snapshot_epochs()
        for episode in rollout.finished:
            counters["episodes"] += 1
            self.recent.append(float(episode.get("explored_m2", 0.0)))
            self.log.write("/learner/episode", episode)
        return True

    def _snapshot_epochs(self) -> None:
        epoch = self.counters["sac_env_steps"] // self.config.schedule.epoch_env_steps
        if epoch > self.counters["epoch"]:
            self.counters["epoch"] = epoch
            self.learner.save_policy(
                epoch_snapshot(self.run_dir, epoch), {"config": to_dict(self.config)}
            )

    # --- training --------------------------------------------------------------------------
    def demos_complete(self) -> bool:
        bc = self.config.learner.bc
        return self.learner.phase == "bc" and self.counters["demo_episodes"] >= bc.demo_episodes

    def clone(self, stop: threading.Event) -> None:
        """Behaviour cloning on the demonstrations, then SAC starts and its weights go out."""
        learner = self.learner
        # from where a resumed run stopped; a stop leaves BC unfinished (the checkpoint says "bc")
        for update in range(learner.bc_updates, self.config.learner.bc.updates):
            metrics = learner.bc_step()
            # keep draining: a full queue would stall zenoh's receive thread (and queries)
            while (sample := self.queue.try_recv()) is not None:
                self.ingest(sample)
            if update % 50 == 0:
                self.log.write("/learner/bc", {"phase": "bc", "update": update, **metrics},
                               "l2e.BCMetrics", BC_METRICS_TEMPLATE)  # fmt: skip
            if stop.is_set():
                return
        agreement = learner.holdout_agreement()
        self.log.write("/learner/bc", {"phase": "bc_done", "bc/holdout_agreement": agreement},
                       "l2e.BCMetrics", BC_METRICS_TEMPLATE)  # fmt: skip
        learner.finish_bc()
        self.publish_weights()
        self.save()

    def can_update(self) -> bool:
        return self.learner.phase == "sac" and len(self.learner.replay) >= self.updates.min_replay

    def update(self) -> None:
        """The SAC updates owed to the data, at most `max_updates_per_poll` before looking at the
        queue again, so the loop stays responsive."""
        learner, counters = self.learner, self.counters
        due = self.updates.due(counters["sac_env_steps"], learner.sac_updates, len(learner.replay))
        for _ in range(min(due, self.config.learner_loop.max_updates_per_poll)):
            self.metrics = learner.sac_step()
            if learner.sac_updates % self.config.schedule.weights_every_updates == 0:
                self.publish_weights()

    # --- what goes out ---------------------------------------------------------------------
    def publish_weights(self) -> None:
        served = self.learner.weights()
        digest = weights_digest(served.state)
        self.log.write("/learner/weights", {"version": served.version, "digest": digest})
        self.weights.publish(served)

    def send_credits(self) -> None:
        consumed = {str(k): v for k, v in self.consumed.items()}
        self.credits_pub.put(
            self.key.seal(encode_body("credits", {"epoch": self.epoch, "consumed": consumed}))
        )

    def publish_status(self) -> bool:
        """Status for `l2e launch` and the log; True once the SAC phase has its env steps."""
        learner, counters = self.learner, self.counters
        elapsed = max(time.monotonic() - self.start, 1e-9)
        status = {
            "phase": learner.phase,
            "transitions_per_s": (counters["received"] - self.received_at_start) / elapsed,
            "updates_per_s": (learner.sac_updates - self.updates_at_start) / elapsed,
            "sac_updates": learner.sac_updates, "bc_updates": learner.bc_updates,
            "replay": len(learner.replay), "weights_version": self.weights.published_version,
            "actor_versions": {str(k): v for k, v in self.versions.items()},
            "alive_actors": len(self.alive), "recent_explored_m2": list(self.recent)[-5:],
            "oversized": self.queue.oversized, "queued_bytes": self.queue.held_bytes,
            **counters, "done": counters["sac_env_steps"] >= self.config.schedule.sac_env_steps,
        }  # fmt: skip
        self.status_pub.put(self.key.seal(encode_body("status", status)))
        self.send_credits()
        template = {**status, **dict.fromkeys(SAC_STEP_METRICS, 0.0)}
        self.log.write(
            "/learner/metrics", {**status, **self.metrics}, "l2e.LearnerMetrics", template
        )
        return status["done"]

    def save(self, replay: bool = False) -> None:
        extra = {"counters": self.counters, "config": to_dict(self.config)}
        learner = self.learner
        cloning = learner.phase == "bc"
        learner.save(self.run_dir / CHECKPOINT, extra)
        # while cloning, the replay and the demonstrations go with every checkpoint (they are
        # small then), so that the counters and the buffers a resume reads agree
        if (replay or cloning) and len(learner.replay):
            learner.replay.save(self.run_dir / REPLAY)
        if cloning and len(learner.demos):
            learner.demos.save(self.run_dir / DEMOS)
            if len(learner.holdout):
                learner.holdout.save(self.run_dir / HOLDOUT)


def run_learner(
    config: RunConfig, run_dir: Path, resume: bool = False, stop: threading.Event | None = None
) -> dict:
    stop = stop or threading.Event()  # `l2e actor`/`l2e learner` set it on SIGTERM and Ctrl-C
    private_dir(run_dir)
    process = LearnerProcess(config, run_dir, resume)
    session = open_session(config.transport)
    log = McapLog(next_log_path(run_dir, "learner"))  # a resume appends learner.r1.mcap
    loop = config.learner_loop
    try:
        process.open(session, log)
        last_status = last_checkpoint = last_replay = time.monotonic()
        if process.restored:
            log.write(
                "/learner/resumed",
                {"replay_restored": process.restored, "weights_version": process.learner.version},
            )
        while not stop.is_set():
            process.poll_peers()
            took = process.take_rollout()

            # behaviour cloning once the demonstrations are in, then SAC updates
            if process.demos_complete():
                process.clone(stop)
            elif process.can_update():
                process.update()
            elif not took:
                time.sleep(0.005)

            # status, metrics and checkpoints
            now = time.monotonic()
            if now - last_status >= loop.status_period_s:
                last_status = now
                if process.publish_status():
                    stop.set()
            if now - last_checkpoint >= loop.checkpoint_period_s:
                last_checkpoint = now
                replay = now - last_replay >= loop.replay_checkpoint_period_s
                last_replay = now if replay else last_replay
                process.save(replay=replay)
        process.close()
        return process.counters
    finally:
        log.close()
        close_session(session)
