"""The real actor and learner loops over zenoh on loopback; every wait is bounded."""

import json
import socket
import threading
import time

import msgpack
import numpy as np
import zenoh

from l2e.common.config import apply_overrides
from l2e.common.mcaplog import read_messages
from l2e.common.messages import decode_json, decode_weights
from l2e.common.transport import Keys, TransportConfig, open_session
from l2e.runs.actor_loop import run_actor
from l2e.runs.learner_loop import run_learner
from l2e.runs.run_config import RunConfig


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def tiny_config(run: str, port: int | None, **schedule) -> RunConfig:
    """A run small enough for a test; `port` None leaves the port to `l2e launch`."""
    transport = {} if port is None else {
        "transport": {"listen": [f"tcp/127.0.0.1:{port}"]},
        "actor_transport": {"connect": [f"tcp/127.0.0.1:{port}"]},
    }  # fmt: skip
    return apply_overrides(RunConfig(), transport | {
        "run_name": run,
        "sim": {"home": "empty_home_1", "state": {"image_size_px": 32}},
        "learner": {"model": {"cnn_channels": [8, 8, 8, 8], "image_feature_dim": 16, "robot_feature_dim": 8,
                              "hidden_dim": 16},
                    "bc": {"demo_episodes": 1, "updates": 5, "batch_size": 16}, "sac": {"batch_size": 16},
                    "replay_capacity": 2000, "threads": 1},
        "schedule": {"sac_env_steps": 160, "min_replay": 16, "weights_every_updates": 5,
                     "train_homes": ["empty_home_1"], **schedule},
        "learner_loop": {"status_period_s": 0.2, "checkpoint_period_s": 2.0},
    })  # fmt: skip


class Running:
    """A thread running a loop function, with its stop event and a bounded join."""

    def __init__(self, target, *args) -> None:
        self.stop = threading.Event()
        self.result = None
        self.error = None

        def body():
            try:
                self.result = target(*args, stop=self.stop)
            except BaseException as error:  # reported by join()
                self.error = error

        self.thread = threading.Thread(target=body, daemon=True)
        self.thread.start()

    def join(self, timeout: float = 30.0):
        self.stop.set()
        self.thread.join(timeout)
        assert not self.thread.is_alive(), "loop did not stop in time"
        if self.error:
            raise self.error
        return self.result


def wait_for(predicate, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


def test_learner_and_two_actors(tmp_path):
    config = tiny_config("two", free_port(), epoch_env_steps=80)
    learner = Running(run_learner, config, tmp_path, False)
    actors = [Running(run_actor, config, k, tmp_path) for k in (0, 1)]
    wait_for(lambda: not learner.thread.is_alive(), 240, "the learner to finish its schedule")
    started = time.monotonic()
    for actor in actors:
        actor.join(20)
    counters = learner.join(5)
    assert time.monotonic() - started < 10  # clean shutdown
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
    assert min(versions_seen.values()) >= 2
    # the weights were really applied: what each actor's model held after every load is what the
    # learner served under that version
    served = {
        r["version"]: r["digest"] for t, _, r in learner_log.messages if t == "/learner/weights"
    }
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
    keys = Keys("garbage")
    session = open_session(TransportConfig(connect=(f"tcp/127.0.0.1:{port}",)))
    statuses = []
    status_sub = session.declare_subscriber(
        keys.status, lambda s: statuses.append(decode_json(s.payload.to_bytes(), "status"))
    )
    try:
        wait_for(lambda: statuses and statuses[-1]["sac_updates"] > 0, 120, "SAC updates")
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
            publisher.put(payload)
        updates_before = statuses[-1]["sac_updates"]
        wait_for(lambda: statuses[-1]["rejected"] >= 1000, 60, "1000 rejections")
        wait_for(
            lambda: statuses[-1]["sac_updates"] > updates_before,
            60,
            "more updates after the garbage",
        )
        assert statuses[-1]["rejected"] == 1000
    finally:
        status_sub.undeclare()
        session.close()
        actor.join(20)
        learner.join(20)


def test_late_actor_gets_current_weights_at_once(tmp_path):
    port = free_port()
    config = tiny_config("late", port, sac_env_steps=100_000)
    learner = Running(run_learner, config, tmp_path, False)
    first = Running(run_actor, config, 0, tmp_path)
    keys = Keys("late")
    session = open_session(TransportConfig(connect=(f"tcp/127.0.0.1:{port}",)))
    try:

        def current_version():
            replies = list(session.get(keys.weights, timeout=2.0))
            return (
                decode_weights(replies[0].ok.payload.to_bytes()).version
                if replies and replies[0].ok
                else 0
            )

        wait_for(lambda: current_version() >= 3, 120, "weights version 3")
        late = Running(run_actor, config, 1, tmp_path / "late")
        time.sleep(4.0)
        late.join(20)
        steps = [
            r
            for t, _, r in read_messages(tmp_path / "late" / "actor-1.mcap").messages
            if t == "/actor/step"
        ]
        assert (
            steps and steps[0]["policy_version"] >= 3
        )  # acted with learned weights from its first step
    finally:
        session.close()
        first.join(20)
        learner.join(20)


def _served(run_dir) -> dict[int, str]:
    log = read_messages(run_dir / "learner.mcap").messages
    return {r["version"]: r["digest"] for t, _, r in log if t == "/learner/weights"}


def test_a_fresh_learner_gets_demonstrations_from_an_actor_that_kept_running(tmp_path):
    """The actor holds weights of the first learner; a second learner without --resume starts in
    behaviour cloning: the actor must demonstrate again, and then act with the new weights."""
    port = free_port()
    config = tiny_config("fresh", port, sac_env_steps=100_000)
    first = Running(run_learner, config, tmp_path / "first", False)
    actor = Running(run_actor, config, 0, tmp_path / "actor")
    try:
        wait_for(lambda: (tmp_path / "first" / "learner.mcap").is_file() and len(_served(tmp_path / "first")) >= 3,
                 120, "the first learner's weights")  # fmt: skip
        first.join(20)
        second = Running(run_learner, config, tmp_path / "second", False)  # fresh: BC again
        wait_for(lambda: (tmp_path / "second" / "learner.mcap").is_file() and len(_served(tmp_path / "second")) >= 2,
                 120, "the second learner to clone and train")  # fmt: skip
        second.join(20)
    finally:
        actor.join(20)
    held = [r for t, _, r in read_messages(tmp_path / "actor" / "actor-0.mcap").messages
            if t == "/actor/weights"]  # fmt: skip
    first_digests, second_digests = _served(tmp_path / "first"), _served(tmp_path / "second")
    # the actor's last weights are the second learner's, version for version
    assert held[-1]["digest"] == second_digests[held[-1]["version"]]
    assert held[-1]["digest"] not in first_digests.values()


def test_through_a_router_in_client_mode(tmp_path):
    import subprocess
    import sys

    port = free_port()
    router = subprocess.Popen(
        [sys.executable, "-m", "l2e.cli", "router", "--listen", f"tcp/127.0.0.1:{port}"]
    )

    def listening() -> bool:
        with socket.socket() as probe:
            return probe.connect_ex(("127.0.0.1", port)) == 0

    try:
        wait_for(listening, 30, "the router to listen")
        config = apply_overrides(tiny_config("routed", port, sac_env_steps=80), {
            "transport": {"mode": "client", "listen": [], "connect": [f"tcp/127.0.0.1:{port}"]},
            "actor_transport": {"mode": "client", "connect": [f"tcp/127.0.0.1:{port}"]},
        })  # fmt: skip
        learner = Running(run_learner, config, tmp_path, False)
        actor = Running(run_actor, config, 0, tmp_path)
        wait_for(lambda: not learner.thread.is_alive(), 180, "the routed run to finish")
        actor.join(20)
        assert learner.join(5)["sac_env_steps"] >= 80
    finally:
        router.terminate()
        router.wait(timeout=20)


def test_inspect_summarizes_a_run(tmp_path, capsys):
    from l2e.cli import main

    config = tiny_config("inspect", free_port(), sac_env_steps=40)
    learner = Running(run_learner, config, tmp_path, False)
    actor = Running(run_actor, config, 0, tmp_path)
    wait_for(lambda: not learner.thread.is_alive(), 180, "the run to finish")
    actor.join(20)
    learner.join(5)
    assert (
        main(["inspect", str(tmp_path), "--export", "csv", "--plot", str(tmp_path / "curve.png")])
        == 0
    )
    out = capsys.readouterr().out
    assert "/actor/step" in out and "/learner/metrics" in out and "episodes" in out
    assert (tmp_path / "steps.csv").read_text().count("\n") > 40 and (
        tmp_path / "curve.png"
    ).stat().st_size > 0
    assert main(["inspect", str(tmp_path), "--episode", "0"]) == 0
    assert "episode 0: actor 0" in capsys.readouterr().out
    assert main(["inspect", str(tmp_path / "missing")]) == 2


def test_fig4_baseline_lines_are_the_baselines_on_the_training_home(tmp_path):
    from l2e.runs.inspect import _baseline_lines

    rows = [
        {"home": "furnished_home_2", "planner": "nf", "explored_m2": 80.0},
        {"home": "furnished_home_2", "planner": "nf", "explored_m2": 90.0},
        {"home": "furnished_home_2", "planner": "l2e:best.pt", "explored_m2": 99.0},
        {"home": "empty_home_1", "planner": "ig", "explored_m2": 40.0},
    ]
    path = tmp_path / "episodes.json"
    path.write_text(json.dumps(rows))
    lines = _baseline_lines(str(path), [{"home": "furnished_home_2"}])
    assert lines == {"nf": 85.0}  # other homes and learned planners are not baselines
