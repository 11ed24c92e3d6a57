"""The real learner and actor loops over zenoh on loopback; every wait is bounded."""

import threading

import msgpack
import numpy as np
import torch
import zenoh

from l2e.common.config import apply_overrides
from l2e.common.mcaplog import McapLog, next_log_path, read_messages
from l2e.common.messages import encode_body
from l2e.common.signing import run_key
from l2e.common.transport import Keys, TransportConfig, open_session
from l2e.runs.actor_loop import run_actor
from l2e.runs.learner_loop import LearnerProcess, run_learner
from tests.common.test_messages import crash_messages
from tests.conftest import (
    Running,
    free_port,
    status_feed,
    stop_all,
    tiny_config,
    viewer_decode,
    wait_for,
)


def _assert_a_viewer_draws(path, result):
    """Decoded as Foxglove decodes it: every foxglove.* message valid against the official schema,
    the map a grid of the env's rows x columns, the robot's frame, viewpoints, goal and path."""
    report = viewer_decode(path)
    assert report["errors"] == [] and report["complete"]
    schemas = {topic: c["schema"] for topic, c in report["channels"].items()}
    assert schemas["/map"] == "foxglove.Grid" and schemas["/tf"] == "foxglove.FrameTransform"
    assert (
        schemas["/robot/pose"] == "foxglove.PoseInFrame"
        and schemas["/scene"] == "foxglove.SceneUpdate"
    )
    grid = [m for t, _, m in result.messages if t == "/map"][-1]
    rows = len(grid.data) // grid.column_count
    assert (
        report["grid"]["rows"] == rows > 0 and report["grid"]["cells"] == rows * grid.column_count
    )
    assert report["frames"] == ["map->base_link"]
    assert [e.split(":")[0] for e in report["channels"]["/scene"]["entities"]] == [
        "viewpoints",
        "goal",
        "path",
    ]


def test_learner_and_two_actors(tmp_path):
    config = tiny_config("two", free_port(), epoch_env_steps=80)
    learner = Running(run_learner, config, tmp_path, False)
    actors = [Running(run_actor, config, k, tmp_path) for k in (0, 1)]
    wait_for(lambda: not learner.thread.is_alive(), 90, "the learner to finish its schedule")
    for actor in actors:
        actor.join(10)  # a clean shutdown, within the deadline
    counters = learner.join(5)
    learner_log = read_messages(tmp_path / "learner.mcap")
    versions_seen = {}
    for k in (0, 1):
        result = read_messages(tmp_path / f"actor-{k}.mcap")
        assert result.complete
        steps = [r for t, _, r in result.messages if t == "/actor/step"]
        (shutdown,) = [r for t, _, r in result.messages if t == "/actor/shutdown"]
        assert len(steps) == shutdown["steps"]  # every step the actor took is in its log
        versions_seen[k] = max(s["policy_version"] for s in steps)
        assert any(t == "/map" for t, _, _ in result.messages)
        _assert_a_viewer_draws(tmp_path / f"actor-{k}.mcap", result)
    assert min(versions_seen.values()) >= 2
    # the weights were really applied: what each actor's model held after every load is what the
    # learner served under that version
    served = {
        r["version"]: r["digest"] for t, _, r in learner_log.messages if t == "/learner/weights"
    }
    assert viewer_decode(tmp_path / "learner.mcap")["errors"] == []  # its JSON channels too
    for k in (0, 1):
        held = [r for t, _, r in read_messages(tmp_path / f"actor-{k}.mcap").messages
                if t == "/actor/weights"]  # fmt: skip
        assert held and all(r["digest"] == served[r["version"]] for r in held)
    assert len(set(served.values())) == len(served)  # training changed the weights every time
    senders = {r["actor_id"] for t, _, r in learner_log.messages if t == "/learner/episode"}
    assert senders == {0, 1}  # transitions from both arrived
    assert counters["sac_env_steps"] >= 160 and counters["rejected"] == 0
    assert (tmp_path / "checkpoint.pt").is_file()
    snapshots = sorted(p.name for p in (tmp_path / "epochs").glob("*.pt"))
    assert snapshots[:2] == ["epoch-001.pt", "epoch-002.pt"]  # one acting copy per SAC epoch


def test_garbage_on_the_transitions_key_is_rejected_and_counted(tmp_path):
    port = free_port()
    config = tiny_config("garbage", port, sac_env_steps=100_000)
    learner = Running(run_learner, config, tmp_path, False)
    actor = Running(run_actor, config, 0, tmp_path)
    keys, key = Keys("garbage"), run_key("garbage", [config.transport])
    session = open_session(TransportConfig(connect=(f"tcp/127.0.0.1:{port}",)))
    status_sub, statuses = status_feed(session, config)
    try:
        wait_for(lambda: statuses and statuses[-1]["sac_updates"] > 0, 90, "SAC updates")
        publisher = session.declare_publisher(
            keys.transitions(99), congestion_control=zenoh.CongestionControl.BLOCK
        )
        rng = np.random.default_rng(0)
        for k in range(1000):
            kind = k % 3
            if kind == 0:
                payload = rng.bytes(int(rng.integers(1, 200)))
            elif kind == 1:
                payload = msgpack.packb({"schema": 1, "kind": "rollout", "actor_id": 1})[
                    : int(rng.integers(1, 30))
                ]
            else:
                payload = msgpack.packb({"schema": 0, "kind": "rollout"})
            # signed as an insider would (a peer holding the run's secret): the decoders see it
            publisher.put(key.seal(payload) if k % 2 else payload)
        # the single messages that each ended an earlier learner, and an error body of bytes
        for payload in crash_messages().values():
            publisher.put(key.seal(payload))
        session.put(
            keys.errors(99), key.seal(encode_body("error", {"actor_id": 99, "traceback": b"\xff"}))
        )
        updates_before = statuses[-1]["sac_updates"]
        wait_for(lambda: statuses[-1]["rejected"] >= 1006, 60, "1006 rejections")
        wait_for(
            lambda: statuses[-1]["sac_updates"] > updates_before,
            60,
            "more updates after the garbage",
        )
        assert statuses[-1]["rejected"] == 1006 and learner.thread.is_alive()
    finally:
        status_sub.undeclare()
        session.close()
        actor.join(20)
        learner.join(20)


def test_a_flood_and_oversized_messages_do_not_stop_training(tmp_path):
    """5 MB messages against a 1 MiB limit never reach the learner's queue; 3,000 forged ones
    are drained, rejected and counted while the real actor's rollouts keep coming."""
    import time

    from l2e.common.config import apply_overrides

    port = free_port()
    config = apply_overrides(tiny_config("flood", port, sac_env_steps=100_000),
                             {"learner_loop": {"max_message_bytes": 1 << 20}})  # fmt: skip
    learner = Running(run_learner, config, tmp_path, False)
    actor = Running(run_actor, config, 0, tmp_path)
    keys, key = Keys("flood"), run_key("flood", [config.transport])
    session = open_session(TransportConfig(connect=(f"tcp/127.0.0.1:{port}",)))
    status_sub, statuses = status_feed(session, config)
    try:
        wait_for(lambda: statuses and statuses[-1]["sac_updates"] > 0, 90, "SAC updates")
        publisher = session.declare_publisher(
            keys.transitions(98), congestion_control=zenoh.CongestionControl.BLOCK
        )
        rejected, received = statuses[-1]["rejected"], statuses[-1]["received"]
        for _ in range(5):
            publisher.put(b"\0" * (5 << 20))  # above the limit: dropped on arrival, never queued
        started = time.monotonic()
        for k in range(3000):
            publisher.put(key.seal(b"x") if k % 2 else b"forged" * 10)
        wait_for(lambda: statuses[-1]["rejected"] >= rejected + 3000, 60, "3000 rejections")
        drained_s = time.monotonic() - started
        wait_for(
            lambda: statuses[-1]["received"] > received + 40, 60, "real rollouts after the flood"
        )
        assert statuses[-1]["rejected"] == rejected + 3000  # the oversized ones never got in
        assert statuses[-1]["oversized"] == 5
        assert drained_s < 30 and learner.thread.is_alive()
    finally:
        status_sub.undeclare()
        session.close()
        stop_all([actor, learner])


class SetAfter(threading.Event):
    """A stop that reads as set from its `checks`-th question on: a Ctrl-C that arrives while BC
    runs, at a known update (clone asks once per update)."""

    def __init__(self, checks: int) -> None:
        super().__init__()
        self.left = checks

    def is_set(self) -> bool:
        self.left -= 1
        return self.left < 0 or super().is_set()


def _learner_with_demonstrations(config, run_dir, resume, actor=None):
    """A LearnerProcess on its own session; with `actor` running, fed until BC can start."""
    process = LearnerProcess(config, run_dir, resume)
    session = open_session(config.transport)
    process.open(session, McapLog(next_log_path(run_dir, "learner")))
    if actor is not None:

        def step() -> bool:  # one turn of run_learner's loop, before its training
            process.poll_peers()
            while process.take_rollout():
                pass
            process.publish_status()
            return process.demos_complete()

        wait_for(step, 60, "demonstrations")
    return process, session


def _close(process, session):
    process.close()
    process.log.close()
    session.close()


def test_a_stop_during_behaviour_cloning_resumes_it_where_it_stopped(tmp_path):
    config = tiny_config("bc-resume", free_port(), sac_env_steps=100_000)
    config = apply_overrides(config, {"learner": {"bc": {"updates": 8, "demo_episodes": 2}}})
    actor = Running(run_actor, config, 0, tmp_path / "actor")
    try:
        process, session = _learner_with_demonstrations(config, tmp_path, False, actor)
        try:
            process.clone(SetAfter(3))  # the fourth update's check sees the stop
        finally:
            _close(process, session)
        # what arrived until the stop, the demonstrations that came in during BC included
        demos, holdout = len(process.learner.demos), len(process.learner.holdout)
    finally:
        actor.join(20)
    saved = torch.load(tmp_path / "checkpoint.pt", weights_only=True)
    assert saved["phase"] == "bc" and saved["bc_updates"] == 4  # not cut to SAC after 4 of 8
    assert saved["bc_optimizer"]["state"][0]["step"] == 4
    assert demos > 0 and holdout > 0

    process, session = _learner_with_demonstrations(config, tmp_path, True)
    try:
        learner = process.learner
        assert learner.phase == "bc" and learner.bc_updates == 4
        assert (len(learner.demos), len(learner.holdout)) == (demos, holdout)
        assert process.demos_complete()  # no demonstrations to collect again
        assert learner.bc_optimizer.state_dict()["state"][0]["step"] == 4
        process.clone(threading.Event())
        assert learner.phase == "sac" and learner.bc_updates == 8
    finally:
        _close(process, session)
    assert torch.load(tmp_path / "checkpoint.pt", weights_only=True)["phase"] == "sac"


def test_a_bc_resume_without_the_demonstrations_collects_them_again(tmp_path):
    config = tiny_config("bc-lost", free_port())
    process, session = _learner_with_demonstrations(config, tmp_path, False)
    process.counters["demo_episodes"] = 1  # as if they had come in, but their file is lost
    _close(process, session)
    assert not (tmp_path / "demos.npz").exists()
    process, session = _learner_with_demonstrations(config, tmp_path, True)
    try:
        assert process.counters["demo_episodes"] == 0 and not process.demos_complete()
    finally:
        _close(process, session)
