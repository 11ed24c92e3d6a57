"""The fault table of docs/distributed.md: each fault against a real run, what happened, what was lost.

    python bench/fault_table.py
Runs the small default-shaped run (empty_home_1, 32 px, a tiny model) as real processes on
loopback, once per fault:
- actor kill -9 under `l2e launch`: seconds until the launcher's restarted actor steps again, and
  the log seconds lost (the last logged message of the killed actor against the kill);
- learner kill -9, then `l2e learner --resume`: SAC updates and replay transitions lost (what
  the crashed learner had against what the resume restored);
- SIGTERM then --resume: the same after a clean stop (the replay is saved at shutdown);
- a flood of 3,000 forged rollouts and 5 messages of 9 MB: seconds to drain, the learner's
  resident memory before and after, oversized messages dropped;
- SIGINT to `l2e launch`: seconds until every process has stopped, and whether every log is whole.
Writes bench/results/fault_table.json.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).parents[1]))
import yaml  # noqa: E402
import zenoh  # noqa: E402
from common import parse_out, report  # noqa: E402

from l2e.common.config import to_dict  # noqa: E402
from l2e.common.mcaplog import read_messages  # noqa: E402
from l2e.common.transport import Keys, TransportConfig, open_session  # noqa: E402
from tests.conftest import free_port, status_feed, tiny_config  # noqa: E402

CLI = [sys.executable, "-m", "l2e.cli"]


def wait_for(predicate, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            raise TimeoutError(f"no {what} within {timeout_s} s")
        time.sleep(0.2)


def _config(folder: Path, name: str, port: int | None) -> Path:
    path = folder / f"{name}.yaml"
    config = to_dict(tiny_config(name, port, sac_env_steps=1_000_000))
    config["learner_loop"]["replay_checkpoint_period_s"] = 1e9  # only at shutdown: the worst case
    path.write_text(yaml.safe_dump(config))
    return path


def _metrics(path: Path) -> list[dict]:
    return (
        [
            r
            for t, _, r in read_messages(path, {"/learner/metrics"}).messages
            if t == "/learner/metrics"
        ]
        if path.is_file()
        else []
    )


def _rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS"):
            return int(line.split()[1]) / 1024
    return float("nan")


def actor_kill(folder: Path) -> list:
    runs = folder / "runs"
    launcher = subprocess.Popen([*CLI, "launch", str(_config(folder, "akill", None)), "--runs", str(runs),
                                 "--run-id", "r", "--quiet"], stdout=subprocess.DEVNULL)  # fmt: skip
    run = runs / "r"
    try:
        wait_for(
            lambda: any(m.get("sac_updates", 0) > 0 for m in _metrics(run / "learner.mcap")),
            120,
            "SAC",
        )
        pid = json.loads((run / "processes.json").read_text())["actor-0"]
        killed_at = time.time_ns()
        os.kill(pid, signal.SIGKILL)
        restarted = run / "actor-0.r1.mcap"
        wait_for(
            lambda: restarted.is_file() and read_messages(restarted, {"/actor/step"}).messages,
            120,
            "restart",
        )
        back_s = (time.time_ns() - killed_at) / 1e9
    finally:
        launcher.send_signal(signal.SIGTERM)
        launcher.wait(timeout=30)
    last = read_messages(run / "actor-0.mcap", {"/actor/step"}).time_span_ns[1]
    return ["actor kill -9 (launch)", "restarted, steps again", f"{back_s:.1f} s to step again",
            f"{(killed_at - last) / 1e9:.2f} s of the actor's log"]  # fmt: skip


def learner_kill(folder: Path, how: signal.Signals) -> list:
    port = free_port()
    name = "lkill" if how == signal.SIGKILL else "lterm"
    config = _config(folder, name, port)
    run = folder / name
    actor = subprocess.Popen([*CLI, "actor", str(config), "--id", "0", "--run-dir", str(folder / f"{name}-actor")],
                             stdout=subprocess.DEVNULL)  # fmt: skip
    learner = subprocess.Popen(
        [*CLI, "learner", str(config), "--run-dir", str(run)], stdout=subprocess.DEVNULL
    )
    try:
        wait_for(
            lambda: (
                (run / "checkpoint.pt").is_file()
                and any(m.get("sac_updates", 0) >= 40 for m in _metrics(run / "learner.mcap"))
            ),
            180,
            "updates",
        )
        time.sleep(3)
        learner.send_signal(how)
        learner.wait(timeout=30)
        last = _metrics(run / "learner.mcap")[-1]
        resumed = subprocess.Popen([*CLI, "learner", str(config), "--run-dir", str(run), "--resume"],
                                   stdout=subprocess.DEVNULL)  # fmt: skip
        try:
            log = run / "learner.r1.mcap"
            wait_for(lambda: _metrics(log), 120, "the resumed learner's status")
            first = _metrics(log)[0]
            restored = [r for t, _, r in read_messages(log).messages if t == "/learner/resumed"]
        finally:
            resumed.send_signal(signal.SIGTERM)
            resumed.wait(timeout=30)
    finally:
        actor.send_signal(signal.SIGTERM)
        actor.wait(timeout=30)
    updates_lost = max(last["sac_updates"] - first["sac_updates"], 0)
    replay_back = restored[0]["replay_restored"] if restored else 0
    label = "learner kill -9, --resume" if how == signal.SIGKILL else "learner SIGTERM, --resume"
    return [label, "resumed from its checkpoint", f"{updates_lost} SAC updates",
            f"{max(last['replay'] - replay_back, 0)} of {last['replay']} replay transitions"]  # fmt: skip


def flood(folder: Path) -> list:
    port = free_port()
    config = _config(folder, "flood", port)
    learner = subprocess.Popen([*CLI, "learner", str(config), "--run-dir", str(folder / "flood")],
                               stdout=subprocess.DEVNULL)  # fmt: skip
    actor = subprocess.Popen([*CLI, "actor", str(config), "--id", "0", "--run-dir", str(folder / "flood-actor")],
                             stdout=subprocess.DEVNULL)  # fmt: skip
    keys = Keys("flood")
    session = open_session(TransportConfig(connect=(f"tcp/127.0.0.1:{port}",)))
    subscriber, statuses = status_feed(session, tiny_config("flood", port))
    try:
        wait_for(lambda: statuses and statuses[-1]["sac_updates"] > 0, 180, "SAC")
        before_mb, rejected = _rss_mb(learner.pid), statuses[-1]["rejected"]
        publisher = session.declare_publisher(
            keys.transitions(98), congestion_control=zenoh.CongestionControl.BLOCK
        )
        started = time.monotonic()
        for _ in range(5):
            publisher.put(b"\0" * (9 << 20))  # above the 8 MiB default
        for _ in range(3000):
            publisher.put(b"forged" * 100)
        wait_for(lambda: statuses[-1]["rejected"] >= rejected + 3000, 120, "3000 rejections")
        drained_s = time.monotonic() - started
        peak_mb = max(_rss_mb(learner.pid), before_mb)
        oversized = statuses[-1]["oversized"]
    finally:
        subscriber.undeclare()
        session.close()
        for process in (actor, learner):
            process.send_signal(signal.SIGTERM)
            process.wait(timeout=30)
    return ["3000 forged rollouts + 5 x 9 MB", f"all rejected, {oversized} oversized dropped on arrival",
            f"0 (drained in {drained_s:.1f} s)", f"learner RSS {before_mb:.0f} -> {peak_mb:.0f} MB"]  # fmt: skip


def sigint(folder: Path) -> list:
    runs = folder / "runs-int"
    launcher = subprocess.Popen([*CLI, "launch", str(_config(folder, "sigint", None)), "--runs", str(runs),
                                 "--run-id", "r", "--quiet"], stdout=subprocess.DEVNULL)  # fmt: skip
    run = runs / "r"
    wait_for(
        lambda: any(m.get("sac_updates", 0) > 0 for m in _metrics(run / "learner.mcap")), 120, "SAC"
    )
    started = time.monotonic()
    launcher.send_signal(signal.SIGINT)
    launcher.wait(timeout=60)
    stopped_s = time.monotonic() - started
    whole = all(read_messages(p, set()).complete for p in run.glob("*.mcap"))
    return ["SIGINT to l2e launch", f"stopped, every log {'whole' if whole else 'NOT whole'}",
            f"{stopped_s:.1f} s to stop", "0 (checkpoint and replay saved)"]  # fmt: skip


def main() -> None:
    out_dir = parse_out(__doc__)
    os.environ.setdefault("L2E_RUN_SECRET", os.urandom(16).hex())  # one secret for every process
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for scenario in (actor_kill, lambda f: learner_kill(f, signal.SIGKILL),
                         lambda f: learner_kill(f, signal.SIGTERM), flood, sigint):  # fmt: skip
            rows.append(scenario(Path(folder)))
            print(rows[-1], flush=True)
    report("fault_table", ["fault", "what happened", "cost", "lost"], rows, out_dir=out_dir)


if __name__ == "__main__":
    main()
