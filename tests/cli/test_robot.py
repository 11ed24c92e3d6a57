"""`l2e serve` and `l2e sim-robot` as a user types them: help that explains, one-line errors with
exit 2 (the closed loop itself is in tests/runs/test_serve.py)."""

import argparse
import os
import subprocess
import sys

import pytest

from l2e.cli.robot import add_robot_commands

L2E = [sys.executable, "-m", "l2e.cli"]


def _run(*args, env=None):
    return subprocess.run([*L2E, *args], capture_output=True, text=True, timeout=60,
                          env={**os.environ, **(env or {})})  # fmt: skip


def test_help_says_what_serve_talks_to_and_how():
    out = _run("serve", "--help")
    assert out.returncode == 0
    for text in (
        "rmw_zenoh",
        "/goal_pose",
        "--use-sim-time",
        "--no-keep-goal-clocks",
        "--no-progress-along-path",
        "(default: nfig)",
        "tcp/localhost:7447",
    ):
        assert text in out.stdout
    assert "lockstep" in _run("sim-robot", "--help").stdout


@pytest.mark.parametrize(
    "args, env, names",
    [
        (("serve", "--planner", "nff"), None, "did you mean 'nf'"),
        (
            ("serve",),
            {"ROS_DOMAIN_ID": "seven"},
            "ROS_DOMAIN_ID must be an integer 0..232, got 'seven'",
        ),
        (("serve", "--namespace", "robot1"), None, "'robot1'"),
        (("sim-robot", "--home", "no_such_home"), None, "no_such_home"),
        (("serve", "--listen", "tcp/0.0.0.0:7000"), None, "beyond loopback without authentication"),
    ],
)
def test_mistakes_are_one_line_and_exit_2(args, env, names):
    out = _run(*args, env=env)
    assert out.returncode == 2, out.stderr
    lines = [
        line for line in out.stderr.strip().splitlines() if not line.startswith("l2e: compiling")
    ]
    assert len(lines) == 1 and lines[0].startswith(f"l2e {args[0]}: error: ") and names in lines[0]


def test_argument_mistakes_name_the_value():
    out = _run("serve", "--domain-id", "999")
    assert out.returncode == 2 and "a ROS domain id is 0..232, got '999'" in out.stderr
    out = _run("serve", "--period", "0")
    assert out.returncode == 2 and "must be a number > 0, got '0'" in out.stderr


def _serve_args(*argv):
    parser = argparse.ArgumentParser()
    add_robot_commands(parser.add_subparsers())
    return parser.parse_args(["serve", *argv])


def test_kept_goal_clocks_are_on_and_the_approach_along_the_path_off_unless_asked():
    default = _serve_args()
    assert default.keep_goal_clocks is True and default.progress_along_path is False
    flipped = _serve_args("--progress-along-path", "--no-keep-goal-clocks")
    assert flipped.progress_along_path is True and flipped.keep_goal_clocks is False
