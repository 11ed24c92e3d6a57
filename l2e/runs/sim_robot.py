"""`l2e sim-robot`: our simulator playing a ROS 2 robot over rmw_zenoh, for `l2e serve` to drive.

It publishes what a robot with slam_toolbox and Nav2 publishes (the map on /map, the tf chain
map -> odom -> base_link, /clock) and takes goals on /goal_pose, which it drives to as Nav2 would:
it plans on its map, follows the path, replans when it closes, turns on the spot for a goal where it
stands (`Explorer.drive_to`). The episode is the one `l2e explore` runs for the same home and seed:
the same start, budget, sensor and physics.

In lockstep (the default) the simulation waits after each decision period for the explorer's
markers for that time (its decision) before it drives on, so an episode runs as fast as both ends
compute, and the same on a loaded machine; without it, it runs in real time and drives to whatever
goal came last.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from dataclasses import dataclass, field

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
    read_pose,
    stamp_s,
)
from l2e.ros.node import RosNode
from l2e.sim.env import ExplorationEnv, SimConfig

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class SimRobotConfig:
    home: str = "furnished_home_1"
    seed: int = 0
    sim: SimConfig = field(default_factory=SimConfig)
    distro: str = "jazzy"
    domain_id: int = 0
    lockstep: bool = True
    decision_timeout_s: float = 30.0
    """lockstep: how long to wait for the explorer's decision before giving up"""
    map_frame: str = "map"
    odom_frame: str = "odom"
    base_frame: str = "base_link"
    transport: TransportConfig = field(default_factory=TransportConfig)


@dataclass
class SimRobotResult:
    home: str
    seed: int
    explored_m2: float
    coverage: float
    collisions: int
    sim_time_s: float
    goals: int
    reason: str


class SimRobot:
    def __init__(self, config: SimRobotConfig) -> None:
        self.config = config
        self.messages = Messages(config.distro)
        self.env = ExplorationEnv(config.sim)
        self._lock = threading.Condition()
        self._goal: tuple[float, float, float] | None = None
        self._decided_s = -1.0
        self._chosen: tuple[float, float, float] | None = None
        self._done = ""
        self.goals = 0

    def run(self, stop: threading.Event | None = None) -> SimRobotResult:
        stop = stop or threading.Event()
        config, env = self.config, self.env
        env.begin(seed=config.seed, options={"home": config.home})
        session = open_session(config.transport)
        node = RosNode(
            session, NodeIdentity("l2e_sim_robot", domain_id=config.domain_id), self.messages
        )
        try:
            self._map = node.publisher("/map", OCCUPANCY_GRID, MAP_QOS)
            self._tf = node.publisher("/tf", TF_MESSAGE, TF_QOS)
            self._clock = node.publisher("/clock", CLOCK, TOPIC_QOS)
            node.subscription("/goal_pose", POSE_STAMPED, TOPIC_QOS, self._on_goal)
            node.subscription("/explore/viewpoints", MARKER_ARRAY, TOPIC_QOS, self._on_markers)
            node.subscription("/explore/status", STRING, TOPIC_QOS, self._on_status)
            robot = env.explorer.robot
            env.explorer.robot = _Publishing(robot, self._publish_tf)
            reason = self._loop(stop)
        finally:
            node.close()
            close_session(session)
        return SimRobotResult(
            env.plan.name, config.seed, env.grid.explored_m2, env.coverage(),
            env.world.collisions, env.world.time_s, self.goals, reason,
        )  # fmt: skip

    def _loop(self, stop: threading.Event) -> str:
        env, period_s = self.env, self.config.sim.decision_period_s
        self._publish_state()
        while env.world.time_s < env.budget_s - 1e-9:
            now_s = env.world.time_s
            if self.config.lockstep:
                with self._lock:
                    deadline = time.monotonic() + self.config.decision_timeout_s
                    while not (self._done or self._decided(now_s) or stop.is_set()):
                        if not self._lock.wait(
                            timeout=min(0.5, max(0.0, deadline - time.monotonic()))
                        ):
                            if time.monotonic() >= deadline:
                                return f"no decision for {self.config.decision_timeout_s} s"
                            self._publish_state()  # a late joiner may have missed the clock
            elif stop.wait(period_s):
                return "stopped"
            if stop.is_set():
                return "stopped"
            if self._done:
                return self._done
            with self._lock:
                goal = self._goal
            seconds = min(period_s, env.budget_s - now_s)
            if goal is None:
                env.explorer.stand(seconds)
            else:
                env.explorer.drive_to(goal[:2], goal[2], seconds)
            self._publish_state()
        return "budget"

    # --- ROS side --------------------------------------------------------------------------
    def _publish_state(self) -> None:
        """The map, the pose and then the clock: the explorer decides on the clock's tick, with the
        map and pose of the same instant already in (one session, in order)."""
        env, messages, t_s = self.env, self.messages, self.env.world.time_s
        self._map.publish(messages.occupancy_grid(env.grid, t_s, self.config.map_frame))
        self._publish_tf()
        self._clock.publish(messages.clock(t_s))

    def _publish_tf(self) -> None:
        config, messages = self.config, self.messages
        t_s = self.env.world.time_s
        x, y, yaw = self.env.world.robot.pose
        # odometry without drift: map -> odom is the identity, odom -> base_link the true pose
        transforms = [
            messages.transform(config.map_frame, config.odom_frame, 0.0, 0.0, 0.0, t_s),
            messages.transform(config.odom_frame, config.base_frame, x, y, yaw, t_s),
        ]
        self._tf.publish(messages.tf_message(transforms))

    def _on_goal(self, message, attachment) -> None:
        try:
            position = message.pose.position
            goal = read_pose(position.x, position.y, message.pose.orientation)
        except ValueError:
            return
        with self._lock:
            self._goal = goal
            self.goals += 1
            self._lock.notify_all()

    def _decided(self, now_s: float) -> bool:
        """The explorer has decided at `now_s`, and the goal it chose (its markers' arrow) has
        come on /goal_pose: zenoh keeps each topic in order, not the two among each other."""
        if self._decided_s < now_s - 1e-6:
            return False
        chosen, goal = self._chosen, self._goal
        return chosen is None or (
            goal is not None
            and math.dist(chosen[:2], goal[:2]) < 1e-3
            and abs(math.remainder(chosen[2] - goal[2], math.tau)) < 1e-3
        )

    def _on_markers(self, message, attachment) -> None:
        stamp = max((stamp_s(m.header) for m in message.markers), default=-1.0)
        arrows = [m for m in message.markers if m.type == m.ARROW]
        chosen = None
        if arrows:
            try:
                p = arrows[0].pose
                chosen = read_pose(p.position.x, p.position.y, p.orientation)
            except ValueError:
                return
        with self._lock:
            if stamp > self._decided_s:
                self._decided_s, self._chosen = stamp, chosen
            self._lock.notify_all()

    def _on_status(self, message, attachment) -> None:
        if message.data.startswith("done"):
            with self._lock:
                self._done = message.data
                self._lock.notify_all()


class _Publishing:
    """The simulated robot, publishing its pose on /tf after every control step (as odometry
    does at its rate)."""

    def __init__(self, robot, on_advance) -> None:
        self._robot, self._on_advance = robot, on_advance

    @property
    def pose(self):
        return self._robot.pose

    @property
    def time_s(self):
        return self._robot.time_s

    def drive(self, v_mps: float, w_radps: float) -> None:
        self._robot.drive(v_mps, w_radps)

    def advance(self, dt_s: float) -> None:
        self._robot.advance(dt_s)
        self._on_advance()
