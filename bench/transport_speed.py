"""Transport speed: Rollout messages from an actor process to the learner process over zenoh.

    python bench/transport_speed.py
Compares the real message path (encode + put + receive + decode/validate) with a raw zenoh put of
the same byte size in the same run; bytes per transition; weights publish-to-use latency; and
end-to-end env steps/s of `l2e launch` with 1 and 2 actors.
Targets: framing and serialization cost <= 10 % against the raw put; <= 4 KB per transition at 128 px.
"""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import tempfile
import textwrap
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import zenoh  # noqa: E402
from common import parse_out, report  # noqa: E402

from l2e.actors.actor import ExpertActor  # noqa: E402
from l2e.actors.rollout import EnvRunner  # noqa: E402
from l2e.common.messages import (  # noqa: E402
    Weights,
    decode_rollout,
    encode_rollout,
    encode_weights,
)
from l2e.common.transport import TransportConfig, open_session  # noqa: E402
from l2e.explore.state import StateConfig  # noqa: E402
from l2e.sim.env import SimConfig  # noqa: E402

SCRATCH = tempfile.TemporaryDirectory(prefix="l2e_bench_")
"""payloads, configs and runs of this bench, removed at exit (not fixed names in /tmp)"""

STEPS = 8


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def make_payloads(count: int) -> list[bytes]:
    sim = replace(SimConfig(home="furnished_home_2"), state=StateConfig(image_size_px=128))
    runner = EnvRunner(sim, ("furnished_home_2",), seed=0)
    payloads, rollouts = [], []
    for _ in range(count):
        rollouts.append(runner.collect(STEPS, ExpertActor().act, policy_version=1))
    start = time.perf_counter()
    payloads = [encode_rollout(r) for r in rollouts]
    encode_s = (time.perf_counter() - start) / count
    return payloads, encode_s


SENDER = textwrap.dedent("""
    import sys, time, zenoh
    from l2e.common.transport import TransportConfig, open_session
    port, mode, size, count = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    payloads = [open(sys.argv[5], "rb").read()] if mode == "real" else [bytes(size)]
    session = open_session(TransportConfig(connect=(f"tcp/127.0.0.1:{port}",)))
    pub = session.declare_publisher("bench/t", congestion_control=zenoh.CongestionControl.BLOCK)
    time.sleep(1.0)
    for k in range(count):
        pub.put(payloads[0])
    time.sleep(0.5)
    session.close()
""")


def throughput(port: int, mode: str, payload: bytes, count: int, decode: bool) -> float:
    session = open_session(TransportConfig(listen=(f"tcp/127.0.0.1:{port}",)))
    subscriber = session.declare_subscriber("bench/t", zenoh.handlers.FifoChannel(256))
    path = Path(SCRATCH.name) / "payload.bin"
    path.write_bytes(payload)
    sender = subprocess.Popen(
        [sys.executable, "-c", SENDER, str(port), mode, str(len(payload)), str(count), str(path)]
    )
    received, start = 0, None
    deadline = time.monotonic() + 120
    while received < count and time.monotonic() < deadline:
        sample = subscriber.try_recv()
        if sample is None:
            time.sleep(0.0005)
            continue
        data = sample.payload.to_bytes()
        if decode:
            decode_rollout(data, 128, 32)
        received += 1
        if received == 1:
            start = time.perf_counter()
    elapsed = time.perf_counter() - start
    sender.wait(timeout=30)
    session.close()
    return (received - 1) / elapsed


def weights_latency(port: int, repeats: int = 5) -> float:
    """Time from the learner's encode+announce to the actor holding decoded weights (same process pair)."""
    from l2e.common.messages import decode_weights, policy_state
    from l2e.common.model import L2EModel

    state = policy_state(L2EModel())
    a = open_session(TransportConfig(listen=(f"tcp/127.0.0.1:{port}",)))
    b = open_session(TransportConfig(connect=(f"tcp/127.0.0.1:{port}",)))
    latest = {"payload": b""}
    queryable = a.declare_queryable("bench/w", lambda q: q.reply("bench/w", latest["payload"]))
    time.sleep(1.0)
    times = []
    for version in range(repeats):
        start = time.perf_counter()
        latest["payload"] = encode_weights(Weights(version + 1, state))
        replies = list(b.get("bench/w", timeout=5.0))
        decode_weights(replies[0].ok.payload.to_bytes())
        times.append(time.perf_counter() - start)
    queryable.undeclare()
    b.close()
    a.close()
    return sorted(times)[len(times) // 2] * 1e3, len(latest["payload"]) / 1e6


def launch_steps_per_s(actors: int, seconds: float = 60.0) -> float:
    import yaml

    config = {"run_name": f"bench{actors}", "sim": {"home": "furnished_home_2"}, "actors": {"count": actors},
              "learner": {"threads": 1, "bc": {"demo_episodes": 1, "updates": 20}},
              "schedule": {"sac_env_steps": 100000},
              "transport": {"listen": [f"tcp/127.0.0.1:{free_port()}"]}}  # fmt: skip
    config["actor_transport"] = {"connect": config["transport"]["listen"]}
    path = Path(SCRATCH.name) / f"launch_{actors}.yaml"
    path.write_text(yaml.safe_dump(config))
    out = subprocess.run([sys.executable, "-m", "l2e.cli", "launch", str(path), "--runs", str(Path(SCRATCH.name) / "runs"),
                          "--run-id", f"a{actors}-{int(time.time())}", "--quiet", "--max-seconds", str(seconds)],
                         capture_output=True, text=True, timeout=seconds + 60)  # fmt: skip
    run_dir = Path(json.loads(out.stdout.splitlines()[0])["run_dir"])
    status = json.loads((run_dir / "launch_summary.json").read_text())["status"]
    return status.get("transitions_per_s", 0.0), status.get("updates_per_s", 0.0)


def main() -> None:
    out_dir = parse_out(__doc__)
    payloads, encode_s = make_payloads(20)
    payload = payloads[0]
    start = time.perf_counter()
    for p in payloads:
        decode_rollout(p, 128, 32)
    decode_s = (time.perf_counter() - start) / len(payloads)
    count = 400
    raw = throughput(free_port(), "raw", payload, count, decode=False)
    real = throughput(free_port(), "real", payload, count, decode=True)
    latency_ms, weights_mb = weights_latency(free_port())
    rows = [
        ["bytes per transition (128 px)", len(payload) / STEPS, "B"],
        ["rollout size (8 steps)", len(payload) / 1e3, "KB"],
        ["encode per rollout", encode_s * 1e3, "ms"],
        ["decode + validate per rollout", decode_s * 1e3, "ms"],
        ["raw put, same bytes: rollouts/s", raw, "1/s"],
        ["real message (decode + validate): rollouts/s", real, "1/s"],
        ["real: transitions/s", real * STEPS, "1/s"],
        ["real: MB/s", real * len(payload) / 1e6, "MB/s"],
        ["receive-side framing + validation cost vs raw", (raw / real - 1) * 100, "%"],
        [
            "encode + decode vs one 1 Hz decision budget",
            (encode_s + decode_s) / STEPS * 1e3,
            "ms per transition",
        ],
        ["weights size", weights_mb, "MB"],
        ["weights publish-to-use latency (encode + get + decode)", latency_ms, "ms"],
    ]
    for actors in (1, 2):
        steps, updates = launch_steps_per_s(actors)
        rows.append([f"l2e launch, {actors} actor(s): env steps/s", steps, "1/s"])
        rows.append([f"l2e launch, {actors} actor(s): SAC updates/s", updates, "1/s"])
    report("transport_speed", ["measure", "value", "unit"], rows, out_dir=out_dir)


if __name__ == "__main__":
    main()
