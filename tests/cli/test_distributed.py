"""`l2e router` and client mode."""

import socket

from l2e.common.config import apply_overrides
from l2e.runs.actor_loop import run_actor
from l2e.runs.learner_loop import run_learner
from tests.conftest import Running, free_port, tiny_config, wait_for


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
        wait_for(lambda: not learner.thread.is_alive(), 90, "the routed run to finish")
        actor.join(20)
        assert learner.join(5)["sac_env_steps"] >= 80
    finally:
        router.terminate()
        router.wait(timeout=20)
