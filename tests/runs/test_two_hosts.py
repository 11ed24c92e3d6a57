"""A two-host run: the learner and an actor in separate network namespaces joined by a veth pair."""

import os
import shutil
import subprocess
import sys
import uuid

import pytest
import yaml

from l2e.common.config import apply_overrides, to_dict
from l2e.common.mcaplog import read_messages
from tests.conftest import tiny_config


def _namespaces_unavailable() -> str | None:
    if shutil.which("ip") is None:
        return "the ip command (iproute2) is not installed"
    if os.geteuid() != 0:
        return "network namespaces need root"
    probe = subprocess.run(["ip", "netns", "add", "l2e_probe"], capture_output=True, text=True)
    if probe.returncode != 0:
        return f"ip netns add failed: {probe.stderr.strip()}"
    subprocess.run(["ip", "netns", "del", "l2e_probe"], capture_output=True)
    return None


def _sh(*args: str) -> None:
    subprocess.run(args, check=True, capture_output=True)


@pytest.fixture
def two_hosts():
    reason = _namespaces_unavailable()
    if reason:
        print(f"two-host test skipped: {reason}")
        pytest.skip(reason)
    tag = uuid.uuid4().hex[:6]
    a, b = f"l2e_a_{tag}", f"l2e_b_{tag}"
    _sh("ip", "netns", "add", a)
    _sh("ip", "netns", "add", b)
    try:
        _sh("ip", "link", "add", f"va{tag}", "type", "veth", "peer", "name", f"vb{tag}")
        _sh("ip", "link", "set", f"va{tag}", "netns", a)
        _sh("ip", "link", "set", f"vb{tag}", "netns", b)
        for ns, dev, address in (
            (a, f"va{tag}", "10.203.0.1/24"),
            (b, f"vb{tag}", "10.203.0.2/24"),
        ):
            _sh("ip", "-n", ns, "addr", "add", address, "dev", dev)
            _sh("ip", "-n", ns, "link", "set", dev, "up")
            _sh("ip", "-n", ns, "link", "set", "lo", "up")
        yield a, b
    finally:
        subprocess.run(["ip", "netns", "del", a], capture_output=True)
        subprocess.run(["ip", "netns", "del", b], capture_output=True)


def test_learner_and_actor_on_two_hosts(two_hosts, tmp_path):
    host_a, host_b = two_hosts
    # a real deployment across the link: the learner admits only the actor's user:password, and
    # both sign their messages with the run secret of a file (deploy/multihost.yaml's layout)
    secrets = {
        "users": "actor:pw-0123456789\n",
        "password": "pw-0123456789\n",
        "secret": "s" * 64 + "\n",
    }
    for name, text in secrets.items():
        (tmp_path / name).write_text(text)
        (tmp_path / name).chmod(0o600)
    config = apply_overrides(tiny_config("twohosts", 7447, sac_env_steps=120), {
        "transport": {"listen": ["tcp/10.203.0.1:7447"], "dictionary_file": str(tmp_path / "users"),
                      "secret_file": str(tmp_path / "secret")},
        "actor_transport": {"connect": ["tcp/10.203.0.1:7447"], "user": "actor",
                            "password_file": str(tmp_path / "password"), "secret_file": str(tmp_path / "secret")},
    })  # fmt: skip
    path = tmp_path / "twohosts.yaml"
    path.write_text(yaml.safe_dump(to_dict(config)))
    cli = [sys.executable, "-m", "l2e.cli"]
    learner = subprocess.Popen(
        [
            "ip",
            "netns",
            "exec",
            host_a,
            *cli,
            "learner",
            str(path),
            "--run-dir",
            str(tmp_path / "a"),
        ]
    )
    actor = subprocess.Popen(["ip", "netns", "exec", host_b, *cli, "actor", str(path), "--id", "0", "--run-dir",
                              str(tmp_path / "b")])  # fmt: skip
    try:
        assert learner.wait(timeout=240) == 0
    finally:
        actor.terminate()
        actor.wait(timeout=20)
        if learner.poll() is None:
            learner.kill()
    episodes = [
        r
        for t, _, r in read_messages(tmp_path / "a" / "learner.mcap").messages
        if t == "/learner/episode"
    ]
    assert episodes and all(e["actor_id"] == 0 for e in episodes)
    steps = [
        r
        for t, _, r in read_messages(tmp_path / "b" / "actor-0.mcap").messages
        if t == "/actor/step"
    ]
    assert max(s["policy_version"] for s in steps) >= 1  # weights crossed the veth link
