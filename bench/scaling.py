"""Scaling: 1, 2 and 4 actors, each in its own network namespace (a host of its own, with its own
link), all through one `l2e router`, against a learner that does not bound them.

    sudo python bench/scaling.py [--actors 1,2,4] [--seconds 60] [--out bench/results]

Needs root (it creates network namespaces and veth links, and removes them after). The router and
the learner run in the root namespace: the router listens on every interface with a password
dictionary (non-loopback listening needs one), the learner connects to it over loopback, actor k
connects over its veth link to 10.77.k.1, with zenoh's shared memory off (namespaces of one machine
would share it, and large payloads would bypass the links). The learner skips BC and makes 0.001 SAC updates per
env step, so it only ingests: what it takes is what the actors make. Reported per actor count:
env steps/s per actor and in all (from the actors' own MCAP logs), rollouts/s and transitions/s
the learner decoded and added (from its status), and bytes/s on the actors' links (the veth
counters, so zenoh's framing and the signatures are counted).
"""

from __future__ import annotations

import argparse
import json
import os
import secrets
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).parent))
from common import add_out, report  # noqa: E402

from l2e.common.mcaplog import read_messages  # noqa: E402

SUBNET = "10.77"


def netns(k: int) -> str:
    return f"l2e-bench-a{k}"


def sh(*args: str) -> None:
    subprocess.run(args, check=True, capture_output=True, timeout=30)


def make_hosts(count: int) -> None:
    """Actor host k: namespace with a veth link to the root namespace, 10.77.k.2 <-> 10.77.k.1."""
    for k in range(count):
        remove_host(k)
        sh("ip", "netns", "add", netns(k))
        sh("ip", "link", "add", f"l2e-v{k}", "type", "veth", "peer", "name", f"l2e-p{k}")
        sh("ip", "link", "set", f"l2e-p{k}", "netns", netns(k))
        sh("ip", "addr", "add", f"{SUBNET}.{k}.1/24", "dev", f"l2e-v{k}")
        sh("ip", "link", "set", f"l2e-v{k}", "up")
        sh(
            "ip",
            "netns",
            "exec",
            netns(k),
            "ip",
            "addr",
            "add",
            f"{SUBNET}.{k}.2/24",
            "dev",
            f"l2e-p{k}",
        )
        sh("ip", "netns", "exec", netns(k), "ip", "link", "set", f"l2e-p{k}", "up")
        sh("ip", "netns", "exec", netns(k), "ip", "link", "set", "lo", "up")


def remove_host(k: int) -> None:
    subprocess.run(["ip", "netns", "del", netns(k)], capture_output=True, timeout=30)
    subprocess.run(["ip", "link", "del", f"l2e-v{k}"], capture_output=True, timeout=30)


def link_bytes(k: int) -> int:
    """Bytes the root side of actor k's link received (what the actor sent) and sent."""
    stats = Path(f"/sys/class/net/l2e-v{k}/statistics")
    return int((stats / "rx_bytes").read_text()) + int((stats / "tx_bytes").read_text())


def run_config(folder: Path, port: int, actors: int) -> Path:
    """Learner and router config (auth), and one per actor host (its own connect address) beside
    it; returns the learner's."""
    password = secrets.token_hex(16)
    (folder / "password").write_text(password)
    (folder / "users").write_text(f"l2e:{password}\n")
    for name in ("password", "users"):
        os.chmod(folder / name, 0o600)
    base = {
        "run_name": f"scaling{actors}",
        "sim": {"home": "furnished_home_2", "state": {"image_size_px": 96}},
        "learner": {"threads": 1, "pretrain": False, "replay_capacity": 20000},
        "schedule": {"sac_env_steps": 10_000_000, "updates_per_step": 0.001, "min_replay": 1_000_000,
                     "train_homes": ["furnished_home_2"]},
        "actors": {"count": actors},
        "transport": {"mode": "client", "connect": [f"tcp/127.0.0.1:{port}"], "user": "l2e",
                      "password_file": str(folder / "password"), "dictionary_file": str(folder / "users"),
                      "shared_memory": False},
    }  # fmt: skip
    learner = folder / "learner.yaml"
    learner.write_text(yaml.safe_dump(base))
    for k in range(actors):
        actor = {**base, "actor_transport": {"mode": "client", "connect": [f"tcp/{SUBNET}.{k}.1:{port}"],
                                             "user": "l2e", "password_file": str(folder / "password"),
                                             "shared_memory": False}}  # fmt: skip
        (folder / f"actor-{k}.yaml").write_text(yaml.safe_dump(actor))
    return learner


def measure(actors: int, seconds: float, port: int) -> list:
    with tempfile.TemporaryDirectory(prefix="l2e_scaling_") as scratch:
        folder = Path(scratch)
        learner_config = run_config(folder, port, actors)
        env = {**os.environ, "L2E_RUN_SECRET": secrets.token_hex(32), "OMP_NUM_THREADS": "1"}
        run_dir = folder / "run"
        cli = [sys.executable, "-m", "l2e.cli"]
        processes = [subprocess.Popen([*cli, "router", str(learner_config), "--listen", f"tcp/0.0.0.0:{port}"],
                                      env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]  # fmt: skip
        time.sleep(3)
        processes.append(subprocess.Popen([*cli, "learner", str(learner_config), "--run-dir", str(run_dir)],
                                          env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))  # fmt: skip
        time.sleep(3)
        for k in range(actors):
            processes.append(subprocess.Popen(
                ["ip", "netns", "exec", netns(k), *cli, "actor", str(folder / f"actor-{k}.yaml"), "--id", str(k),
                 "--run-dir", str(run_dir)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))  # fmt: skip
        warmup_s = 20.0  # imports, numba, the first weights
        time.sleep(warmup_s)
        bytes_start = sum(link_bytes(k) for k in range(actors))
        time.sleep(seconds)
        bytes_end = sum(link_bytes(k) for k in range(actors))
        if os.environ.get("L2E_SCALING_DEBUG"):
            print("link bytes", bytes_start, bytes_end, flush=True)
            import shutil

            shutil.copytree(run_dir, "/tmp/sc_run", dirs_exist_ok=True)
        for process in reversed(processes):
            process.send_signal(signal.SIGTERM)
        for process in reversed(processes):
            try:
                process.wait(timeout=60)
            except subprocess.TimeoutExpired:
                process.kill()
        steps = []
        for k in range(actors):
            result = read_messages(run_dir / f"actor-{k}.mcap", {"/actor/step"})
            times = sorted(t for topic, t, _ in result.messages if topic == "/actor/step")
            window = [t for t in times if times[0] + warmup_s * 1e9 <= t]
            span_s = (window[-1] - window[0]) / 1e9 if len(window) > 1 else float("nan")
            steps.append((len(window) - 1) / span_s if len(window) > 1 else 0.0)
        metrics = [m for topic, _, m in read_messages(run_dir / "learner.mcap", {"/learner/metrics"}).messages
                   if topic == "/learner/metrics"]  # fmt: skip
        last = metrics[-1] if metrics else {}
        return [actors, sum(steps) / actors, sum(steps), float(last.get("transitions_per_s", 0.0)),
                (bytes_end - bytes_start) / seconds / 1e6, int(last.get("rejected", 0))]  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--actors", default="1,2,4")
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--port", type=int, default=17447)
    args = add_out(parser).parse_args()
    if os.geteuid() != 0:
        raise SystemExit("bench/scaling.py needs root: it creates network namespaces")
    counts = [int(n) for n in args.actors.split(",")]
    make_hosts(max(counts))
    try:
        rows = []
        for n in counts:
            rows.append(measure(n, args.seconds, args.port))
            print(rows[-1], flush=True)
    finally:
        for k in range(max(counts)):
            remove_host(k)
    report("scaling", ["actors", "env steps/s per actor", "env steps/s, all", "learner transitions/s",
                       "MB/s on the links", "rejected"], rows,
           {"seconds": args.seconds, "cores": os.cpu_count(), "note": json.dumps("actors share this machine's cores")},
           out_dir=args.out)  # fmt: skip


if __name__ == "__main__":
    main()
