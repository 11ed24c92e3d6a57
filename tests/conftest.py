"""Tiny real instances shared by the tests: a two-room plan, grids, a small model and env, a tiny
run config, and bounded waits for the loops that run in threads."""

from __future__ import annotations

import os
import socket
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from l2e.common.config import apply_overrides
from l2e.common.model import ModelConfig
from l2e.common.spec import Batch
from l2e.explore.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from l2e.explore.state import ROBOT_FEATURES, VIEWPOINT_FEATURES, StateConfig
from l2e.runs.run_config import RunConfig
from l2e.sim.env import SimConfig
from l2e.sim.explorable_store import CACHE_ENV
from l2e.sim.floorplan import FloorPlan, PlanBuilder
from l2e.sim.raster import rasterize


@pytest.fixture(autouse=True, scope="session")
def _explorable_store_of_the_session(tmp_path_factory):
    """The explorable masks of a test run (and of the processes it starts) go to a folder of its
    own, not to the user's cache: every run computes them afresh."""
    previous = os.environ.get(CACHE_ENV)
    os.environ[CACHE_ENV] = str(tmp_path_factory.mktemp("l2e_cache"))
    yield
    if previous is None:
        os.environ.pop(CACHE_ENV, None)
    else:
        os.environ[CACHE_ENV] = previous


def two_room_plan() -> FloorPlan:
    """Two 3 x 3 m rooms joined by a 0.9 m door in the wall at x = 3."""
    builder = PlanBuilder().outer(6.0, 3.0).wall(3.0, 0.0, 3.0, 3.0, (1.5, 0.9))
    builder.room(0, 0, 3, 3).room(3, 0, 6, 3)
    return builder.build("two_rooms", 60.0, ((1.0, 1.5, 0.0),))


@pytest.fixture
def two_rooms() -> FloorPlan:
    return two_room_plan()


def u_corridor(inflation_radius_m: float = 0.25) -> tuple[FloorPlan, OccupancyGrid]:
    """A U: two 1.5 m corridors of a 6 x 3 m box joined at the right end, and its map, all of it
    known but the far (left) end of the upper corridor. From the left end of the lower one the
    only frontier's viewpoint lies 1.5 m away through the wall and 9 m along the way round, which
    leads away from it through mapped space (the stuck clock's test)."""
    builder = PlanBuilder().outer(6.0, 3.0).wall(0.0, 1.5, 4.5, 1.5)
    plan = builder.build("u", 60.0, ((0.6, 0.75, 0.0),))
    grid = known_grid(plan, inflation_radius_m)
    data = grid.data.copy()
    (i0, _), (i1, j1) = grid.xy_to_ij(0.0, 1.6), grid.xy_to_ij(0.8, 3.0)
    data[i0 : i1 + 1, : j1 + 1] = UNKNOWN
    grid.set_cells(data)
    return plan, grid


def known_grid(plan: FloorPlan, inflation_radius_m: float = 0.22) -> OccupancyGrid:
    """The plan's ground truth as a fully known occupancy grid (for navigation tests)."""
    raster = rasterize(plan)
    h, w = raster.obstacle.shape
    x0, y0 = raster.origin_xy_m
    c = raster.cell_size_m
    grid = OccupancyGrid((x0, y0, x0 + w * c, y0 + h * c), c, inflation_radius_m)
    data = np.full((h, w), UNKNOWN, dtype=np.int8)
    data[raster.free] = FREE
    data[raster.obstacle] = OCCUPIED
    grid.set_cells(data)
    return grid


def grid_from_ascii(picture: str, cell_size_m: float = 0.05, inflation_radius_m: float = 0.0):
    """'#' occupied, '.' free, '?' unknown, 'R' the robot (free). Row k of the picture is row k."""
    lines = [line.strip() for line in picture.strip().splitlines()]
    rows, cols = len(lines), len(lines[0])
    data = np.full((rows, cols), UNKNOWN, dtype=np.int8)
    robot = None
    for i, line in enumerate(lines):
        for j, ch in enumerate(line):
            if ch in ".R":
                data[i, j] = FREE
            elif ch == "#":
                data[i, j] = OCCUPIED
            if ch == "R":
                robot = (i, j)
    grid = OccupancyGrid(
        (0, 0, cols * cell_size_m, rows * cell_size_m), cell_size_m, inflation_radius_m
    )
    grid.set_cells(data)
    return grid, robot


TINY = ModelConfig(
    cnn_channels=(8, 8, 8, 8), image_feature_dim=16, robot_feature_dim=8, hidden_dim=16
)


def _obs(batch, k, valid, size=32, seed=0):
    g = torch.Generator().manual_seed(seed)
    mask = torch.zeros(batch, k, dtype=torch.int8)
    for b, n in enumerate(valid):
        mask[b, :n] = 1
    return {
        "image": torch.randint(0, 6, (batch, 1, size, size), generator=g, dtype=torch.uint8),
        "robot": torch.randn(batch, ROBOT_FEATURES, generator=g),
        "viewpoints": torch.randn(batch, k, VIEWPOINT_FEATURES, generator=g) * mask.unsqueeze(2),
        "action_mask": mask,
    }


SIM = replace(SimConfig(home="empty_home_1"), state=StateConfig(image_size_px=32))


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


def stop_all(loops: list[Running], timeout: float = 20.0) -> None:
    """Stop every loop and wait for its thread (their zenoh sessions close), errors or not."""
    for loop in loops:
        loop.stop.set()
    for loop in loops:
        loop.thread.join(timeout)


def wait_for(predicate, timeout: float, what: str):
    """Poll `predicate` until it holds; the deadline stays inside pytest's 120 s per test."""
    assert timeout <= 100, f"a {timeout} s wait outlives pytest's 120 s timeout"
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


def _bandit_batch(n, k, rng):
    """One-step problems: the viewpoint whose feature 4 is largest pays 1, the others 0."""
    viewpoints = rng.normal(size=(n, k, VIEWPOINT_FEATURES)).astype(np.float32)
    action = rng.integers(0, k, size=n)
    best = viewpoints[:, :, 4].argmax(axis=1)
    obs = {
        "image": np.zeros((n, 1, 32, 32), np.uint8),
        "robot": np.zeros((n, 8), np.float32),
        "viewpoints": viewpoints,
        "action_mask": np.ones((n, k), np.int8),
    }
    return Batch(
        obs, action, (action == best).astype(np.float32), obs, np.ones(n, np.float32)
    ), best


VIEWER = Path(__file__).parent / "viewer"


def viewer_decode(path) -> dict:
    """What Foxglove's and Lichtblick's own libraries make of an MCAP file (tests/viewer/
    decode_mcap.mjs under node): channels, the decoded Grid's size, frames and every problem.
    `make setup` installs the node packages (npm ci in tests/viewer); without node the test skips."""
    import json
    import shutil
    import subprocess

    if shutil.which("node") is None:
        pytest.skip("node is not installed: the viewer decoding check needs it")
    if not (VIEWER / "node_modules").is_dir():
        raise AssertionError(
            "tests/viewer has no node_modules: run `make setup` (npm ci --prefix tests/viewer)"
        )
    out = subprocess.run(["node", str(VIEWER / "decode_mcap.mjs"), str(path)], capture_output=True, text=True,
                         timeout=60, cwd=VIEWER)  # fmt: skip
    assert out.stdout, out.stderr
    return json.loads(out.stdout)


def foxglove_cdr(request: dict) -> dict:
    """ROS 2 CDR read and written by Foxglove's libraries (tests/viewer/ros_cdr.mjs under node):
    {"decoded": [...], "encoded": [hex, ...]} for a request of {"decode": [{"type", "hex"}],
    "encode": [{"type", "message"}]}; skips without node, as `viewer_decode` does."""
    import json
    import shutil
    import subprocess

    if shutil.which("node") is None:
        pytest.skip("node is not installed: the independent CDR check needs it")
    if not (VIEWER / "node_modules" / "@foxglove" / "rosmsg2-serialization").is_dir():
        raise AssertionError(
            "tests/viewer lacks its node packages: run `make setup` (npm ci --prefix tests/viewer)"
        )
    out = subprocess.run(["node", str(VIEWER / "ros_cdr.mjs")], input=json.dumps(request),
                         capture_output=True, text=True, timeout=60, cwd=VIEWER)  # fmt: skip
    assert out.returncode == 0 and out.stdout, out.stderr
    return json.loads(out.stdout)


def status_feed(session, config: RunConfig):
    """Subscribe `session` to the run's learner status, opened with the run key as launch does:
    (subscriber, statuses), the list growing with each status; undeclare the subscriber after."""
    from l2e.common.messages import decode_body
    from l2e.common.signing import run_key
    from l2e.common.transport import Keys

    key, statuses = run_key(config.run_name, [config.transport]), []
    subscriber = session.declare_subscriber(
        Keys(config.run_name).status,
        lambda s: statuses.append(decode_body(key.open(s.payload.to_bytes()), "status")),
    )
    return subscriber, statuses
