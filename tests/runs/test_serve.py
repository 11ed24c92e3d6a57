"""`l2e serve` as a ROS 2 node: the closed loop with the simulator playing the robot over the wire
(both as the commands users run), hostile input, the pose from a topic, and the end of exploration.

A test-side RosNode plays the robot's other nodes where one is needed: it speaks the same wire
(tests/ros check that wire against rmw_zenoh's documentation and Foxglove's CDR)."""

import json
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from l2e.common.transport import TransportConfig, close_session, open_session
from l2e.explore.grid import FREE, OCCUPIED, OccupancyGrid
from l2e.ros.attachment import Attachment
from l2e.ros.graph import MAP_QOS, TF_QOS, TOPIC_QOS, NodeIdentity
from l2e.ros.messages import (
    MARKER_ARRAY,
    OCCUPANCY_GRID,
    POSE_STAMPED,
    STRING,
    TF_MESSAGE,
    Messages,
    read_pose,
)
from l2e.ros.node import RosNode
from l2e.runs.serve import Serve, ServeConfig
from l2e.sim.rangefinder import SENSOR_PROFILES, Rangefinder
from l2e.sim.robot import RobotConfig
from l2e.sim.simulated_robot import SimulatedRobot
from l2e.sim.world import HomeWorld
from tests.conftest import free_port, two_room_plan, wait_for

L2E = [sys.executable, "-m", "l2e.cli"]
messages = Messages("jazzy")
ROBOT = RobotConfig()
BUDGET_S = 120


def _explore(planner: str, home: str, seed: int, budget_s: int) -> float:
    out = subprocess.run([*L2E, "explore", "--planner", planner, "--home", home, "--seed", str(seed),
                          "--budget", str(budget_s), "--json"],
                         capture_output=True, text=True, timeout=100)  # fmt: skip
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_serve_explores_the_simulated_robot_over_ros2_as_l2e_explore_does():
    """The shipped policy drives our pymunk robot through `l2e serve`'s goals only: the robot
    (`l2e sim-robot`) publishes /map, /tf and /clock and drives to /goal_pose; the explored area
    is the one `l2e explore` gets for the same home and seed (within 10 %), with 0 collisions. Two
    minutes of the home's five keep the test short; the wire is the same from the first goal on."""
    port = free_port()
    robot = subprocess.Popen([*L2E, "sim-robot", "--home", "furnished_home_1", "--seed", "0", "--budget", str(BUDGET_S),
                              "--listen", f"tcp/127.0.0.1:{port}", "--json"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    serve = subprocess.Popen([*L2E, "serve", "--planner", "l2e", "--use-sim-time", "--stuck-timeout", "4",
                              "--budget", str(BUDGET_S), "--connect", f"tcp/127.0.0.1:{port}",
                              "--listen", "tcp/127.0.0.1:0", "--json"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        robot_out, robot_err = robot.communicate(timeout=90)
        serve.send_signal(signal.SIGTERM)
        serve_out, serve_err = serve.communicate(timeout=20)
    finally:
        for process in (robot, serve):
            if process.poll() is None:
                process.kill()
    assert robot.returncode == 0, robot_err
    assert serve.returncode == 0, serve_err
    driven = json.loads(robot_out.strip().splitlines()[-1])
    served = json.loads(serve_out.strip().splitlines()[-1])
    assert driven["reason"] == "budget" and driven["sim_time_s"] == BUDGET_S
    assert driven["collisions"] == 0 and driven["goals"] > BUDGET_S / 6
    assert served["decisions"] == BUDGET_S + 1 and served["rejected"] == 0
    explored = _explore("l2e", "furnished_home_1", 0, BUDGET_S)
    assert explored["collisions"] == 0
    assert abs(driven["explored_m2"] - explored["explored_m2"]) <= 0.1 * explored["explored_m2"], (
        driven["explored_m2"], explored["explored_m2"])  # fmt: skip


# --- in-process: a test node plays the robot ---------------------------------------------------
class FakeRobot:
    """The robot's side of the wire, by hand: a map, a pose and the clock; it records the goals,
    markers and status messages `l2e serve` sends."""

    def __init__(self, session) -> None:
        self.node = RosNode(session, NodeIdentity("fake_robot"), messages)
        self.map = self.node.publisher("/map", OCCUPANCY_GRID, MAP_QOS)
        self.tf = self.node.publisher("/tf", TF_MESSAGE, TF_QOS)
        self.pose = self.node.publisher("/pose", POSE_STAMPED, TOPIC_QOS)
        self.goals, self.markers, self.status = [], [], []
        self.node.subscription(
            "/goal_pose", POSE_STAMPED, TOPIC_QOS, lambda m, a: self.goals.append(m)
        )
        self.node.subscription(
            "/explore/viewpoints", MARKER_ARRAY, TOPIC_QOS, lambda m, a: self.markers.append(m)
        )
        self.node.subscription(
            "/explore/status", STRING, TOPIC_QOS, lambda m, a: self.status.append(m.data)
        )

    def publish_tf(self, pose, t_s=0.0):
        self.tf.publish(messages.tf_message([
            messages.transform("map", "odom", 0.5, 0.0, 0.0, t_s),
            messages.transform("odom", "base_link", pose[0] - 0.5, pose[1], pose[2], t_s),
        ]))  # fmt: skip


def _sensed_two_rooms():
    plan = two_room_plan()
    world = HomeWorld(plan, ROBOT, (1.0, 1.5, 0.0))
    grid = OccupancyGrid(plan.bounds_m(), 0.05, inflation_radius_m=ROBOT.radius_m + 0.08)
    SimulatedRobot(world, Rangefinder(SENSOR_PROFILES["narrow"]), grid).sense()
    return grid, world.robot.pose


@pytest.fixture
def wire():
    """A serve node (wall clock, NF) and a fake robot on two sessions over loopback."""
    port = free_port()
    serve = Serve(ServeConfig(planner="nf", transport=TransportConfig(listen=(f"tcp/127.0.0.1:{port}",)),
                              decision_period_s=0.2))  # fmt: skip
    serve.open()
    session = open_session(TransportConfig(connect=(f"tcp/127.0.0.1:{port}",)))
    robot = FakeRobot(session)
    stop = threading.Event()
    box = {}
    thread = threading.Thread(target=lambda: box.setdefault("result", serve.run(stop)), daemon=True)
    thread.start()
    yield serve, robot, session, stop, box
    stop.set()
    thread.join(20)
    robot.node.close()
    close_session(session)
    serve.close()


def test_a_status_subscriber_that_joins_late_still_hears_what_the_node_waits_for(wire):
    serve, robot, session, stop, box = wire
    wait_for(lambda: robot.status, 10, "serve's first status")
    late_session = open_session(TransportConfig(connect=serve.config.transport.listen))
    try:
        late = FakeRobot(late_session)
        wait_for(lambda: late.status, 10, "the waiting status, sent again")
        assert late.status[-1] == "waiting for the map and the pose"
        late.node.close()
    finally:
        close_session(late_session)


def test_a_wall_clock_node_waiting_for_its_first_map_does_not_spin_a_core(wire):
    serve, robot, session, stop, box = wire
    wait_for(lambda: robot.status, 10, "serve's first status")
    cpu_s, wall_s = time.process_time(), time.monotonic()
    time.sleep(1.0)
    cpu_s, wall_s = time.process_time() - cpu_s, time.monotonic() - wall_s
    assert cpu_s < 0.5 * wall_s  # the loop spun: a whole core while it waited
    assert serve.result.decisions == 0


def test_hostile_messages_are_dropped_and_the_node_still_decides(wire):
    serve, robot, session, stop, box = wire
    wait_for(lambda: robot.status, 10, "serve's first status")
    keys = {s.topic: s.keyexpr for s in serve._subscriptions}
    attachment = Attachment(1, 0, bytes(16)).encode()
    grid, pose = _sensed_two_rooms()
    bad_size = messages.occupancy_grid(grid, 0.0)
    bad_size.info.width += 1
    rotated = messages.occupancy_grid(grid, 0.0)
    rotated.info.origin = messages.pose(0.0, 0.0, 1.0)
    for payload in (b"junk", b"\x00\x01\x00\x00" + b"\xff" * 64, messages.encode(bad_size, OCCUPANCY_GRID),
                    messages.encode(rotated, OCCUPANCY_GRID)):  # fmt: skip
        session.put(keys["/map"], payload, attachment=attachment)
    session.put(keys["/tf"], messages.encode(messages.string("x"), STRING), attachment=attachment)
    session.put(
        keys["/map"], messages.encode(messages.occupancy_grid(grid, 0.0), OCCUPANCY_GRID)
    )  # no attachment
    nan_tf = messages.tf_message(
        [messages.transform("map", "base_link", float("nan"), 0.0, 0.0, 0.0)]
    )
    robot.tf.publish(nan_tf)
    wait_for(
        lambda: serve.inputs.invalid + sum(s.rejected for s in serve._subscriptions) == 7,
        10,
        "seven rejections",
    )
    assert serve.inputs.map is None and serve.inputs.pose is None and not robot.goals
    robot.map.publish(messages.occupancy_grid(grid, 0.0))
    robot.publish_tf(pose)
    wait_for(lambda: robot.goals, 10, "a goal after the valid map and pose")
    goal = robot.goals[0]
    assert goal.header.frame_id == "map"
    xy = (goal.pose.position.x, goal.pose.position.y)

    def arrows():
        return [m for message in robot.markers for m in message.markers if m.type == m.ARROW]

    wait_for(arrows, 10, "markers with the goal")
    # the markers of the decision: the goal's arrow, and the goal among the viewpoint spheres
    arrow = arrows()[0]
    assert read_pose(arrow.pose.position.x, arrow.pose.position.y, arrow.pose.orientation)[
        :2
    ] == pytest.approx(xy)
    spheres = [
        m
        for message in robot.markers
        for m in message.markers
        if m.type == m.SPHERE_LIST and m.points
    ]
    assert any(np.allclose(xy, (p.x, p.y)) for p in spheres[0].points)


def test_the_pose_from_the_tf_chain_composes_map_odom_base_link(wire):
    serve, robot, session, stop, box = wire
    robot.publish_tf((1.2, 1.4, 0.3))
    wait_for(lambda: serve.inputs.pose is not None, 10, "the pose")
    assert serve.inputs.pose == pytest.approx((1.2, 1.4, 0.3))


def test_a_map_with_no_frontier_ends_exploration_with_a_message(wire):
    serve, robot, session, stop, box = wire
    grid = OccupancyGrid((0, 0, 2, 2), 0.05)
    cells = np.full(grid.shape, FREE, dtype=np.int8)
    cells[[0, -1], :] = OCCUPIED
    cells[:, [0, -1]] = OCCUPIED
    grid.set_cells(cells)
    robot.map.publish(messages.occupancy_grid(grid, 0.0))
    robot.publish_tf((1.0, 1.0, 0.0))
    wait_for(lambda: "result" in box, 10, "serve to end")
    assert box["result"].reason == "exploration complete: no frontier left"
    wait_for(lambda: robot.status and robot.status[-1].startswith("done"), 10, "the done message")
    assert robot.status[-1] == "done: exploration complete: no frontier left"


def test_the_pose_can_come_from_a_pose_topic():
    port = free_port()
    serve = Serve(ServeConfig(planner="nfig", pose_topic="/pose", decision_period_s=0.2,
                              transport=TransportConfig(listen=(f"tcp/127.0.0.1:{port}",))))  # fmt: skip
    serve.open()
    session = open_session(TransportConfig(connect=(f"tcp/127.0.0.1:{port}",)))
    robot = FakeRobot(session)
    stop = threading.Event()
    thread = threading.Thread(target=lambda: serve.run(stop), daemon=True)
    thread.start()
    try:
        grid, pose = _sensed_two_rooms()
        robot.map.publish(messages.occupancy_grid(grid, 0.0))
        wait_for(
            lambda: any(s.topic == "/pose" for s in serve._subscriptions),
            5,
            "the pose subscription",
        )
        wait_for(
            lambda: (
                robot.pose.publish(messages.pose_stamped(*pose, 0.0, "map")),
                bool(robot.goals),
            )[1],
            10,
            "a goal",
        )
        assert serve.inputs.pose == pytest.approx(pose)
    finally:
        stop.set()
        thread.join(20)
        robot.node.close()
        close_session(session)
        serve.close()


@pytest.mark.parametrize(
    "field, value", [("decision_period_s", 0.0), ("budget_s", -1.0), ("node_name", "bad-name"),
                     ("goal_tolerance_m", -0.1), ("stuck_timeout_s", 0.0)],
)  # fmt: skip
def test_invalid_serve_configs_are_refused(field, value):
    with pytest.raises(ValueError):
        ServeConfig(**{field: value})


def test_the_approach_along_the_way_reaches_the_goal_explorer():
    for along in (False, True):
        serve = Serve(ServeConfig(planner="nf", progress_along_path=along))
        assert serve.explorer.config.progress_along_path is along and serve.session is None


def test_kept_goal_clocks_reach_the_goal_explorer():
    for keep in (False, True):
        serve = Serve(ServeConfig(planner="nf", keep_returned_goal_clocks=keep))
        assert serve.explorer.clocks.keep_returned is keep and serve.session is None
