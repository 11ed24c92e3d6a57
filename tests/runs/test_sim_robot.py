"""`l2e sim-robot`: the simulator as a ROS 2 robot, driven here by a test node that plays the
explorer (goals on /goal_pose, its decision's markers, the done message)."""

import math
import threading

from l2e.common.transport import TransportConfig, close_session, open_session
from l2e.ros.graph import MAP_QOS, TF_QOS, TOPIC_QOS, NodeIdentity
from l2e.ros.messages import (
    CLOCK,
    MARKER_ARRAY,
    OCCUPANCY_GRID,
    POSE_STAMPED,
    STRING,
    TF_MESSAGE,
    Messages,
    read_map,
)
from l2e.ros.node import RosNode
from l2e.runs.sim_robot import SimRobot, SimRobotConfig
from tests.conftest import free_port, wait_for

messages = Messages("jazzy")


def test_the_simulated_robot_publishes_its_map_tf_and_clock_and_drives_to_the_goals_it_gets():
    port = free_port()
    robot = SimRobot(SimRobotConfig(home="empty_home_1", seed=0, decision_timeout_s=20,
                                    transport=TransportConfig(listen=(f"tcp/127.0.0.1:{port}",))))  # fmt: skip
    box = {}
    thread = threading.Thread(target=lambda: box.setdefault("result", robot.run()), daemon=True)
    thread.start()
    session = open_session(TransportConfig(connect=(f"tcp/127.0.0.1:{port}",)))
    node = RosNode(session, NodeIdentity("test_explorer"), messages)
    clocks, maps, frames = [], [], {}
    goals = node.publisher("/goal_pose", POSE_STAMPED, TOPIC_QOS)
    markers = node.publisher("/explore/viewpoints", MARKER_ARRAY, TOPIC_QOS)
    status = node.publisher("/explore/status", STRING, TOPIC_QOS)
    node.subscription("/map", OCCUPANCY_GRID, MAP_QOS, lambda m, a: maps.append(read_map(m)))
    node.subscription("/tf", TF_MESSAGE, TF_QOS,
                      lambda m, a: frames.update({t.child_frame_id: t.header.frame_id for t in m.transforms}))  # fmt: skip
    node.subscription(
        "/clock", CLOCK, TOPIC_QOS, lambda m, a: clocks.append(m.clock.sec + m.clock.nanosec * 1e-9)
    )
    try:
        wait_for(lambda: clocks, 30, "the first clock")
        start = robot.env.world.robot.pose
        # 0.8 m ahead, in what the narrow sensor has seen: free and reachable
        goal = (
            start[0] + 0.8 * math.cos(start[2]),
            start[1] + 0.8 * math.sin(start[2]),
            start[2] + 1.0,
        )
        for tick in range(4):  # decide at t = 0, 1, 2, 3: the same goal each time
            wait_for(lambda: clocks[-1] >= tick, 30, f"the clock at {tick} s")  # noqa: B023
            goals.publish(messages.pose_stamped(*goal, float(tick), "map"))
            markers.publish(messages.viewpoint_markers([goal[:2]], goal, float(tick)))
        wait_for(lambda: clocks[-1] >= 4, 30, "the clock at 4 s")
        status.publish(messages.string("done: test over"))
        thread.join(30)
        assert not thread.is_alive()
    finally:
        node.close()
        close_session(session)
    result = box["result"]
    assert result.reason == "done: test over" and result.sim_time_s == 4.0 and result.goals == 4
    assert frames == {"odom": "map", "base_link": "odom"}
    end = robot.env.world.robot.pose
    assert math.dist(end[:2], goal[:2]) < math.dist(start[:2], goal[:2]) - 0.5  # it drove there
    assert maps[-1].cells.shape == robot.env.grid.shape
    assert (maps[-1].cells == robot.env.grid.data).all()  # the map it sent is the map it has


def test_without_an_explorer_the_robot_gives_up_after_the_decision_timeout():
    port = free_port()
    robot = SimRobot(SimRobotConfig(home="empty_home_1", decision_timeout_s=1.0,
                                    transport=TransportConfig(listen=(f"tcp/127.0.0.1:{port}",))))  # fmt: skip
    result = robot.run()
    assert result.reason == "no decision for 1.0 s" and result.sim_time_s == 0.0
