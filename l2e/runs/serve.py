"""`l2e serve`: the explorer as a ROS 2 node for a real robot, over rmw_zenoh.

It subscribes to the map (nav_msgs/OccupancyGrid, as slam_toolbox or map_server publish it) and the
robot's pose (the tf chain map -> base_link, or a geometry_msgs/PoseStamped topic), decides at
1 Hz with any planner (`nf`, `nfig`, `tour`, `l2e[:CKPT]`), and publishes the chosen viewpoint as
a geometry_msgs/PoseStamped goal (what Nav2's bt_navigator takes on /goal_pose, sent when the goal
changes, as explore_lite does), the candidate viewpoints as visualization_msgs/MarkerArray (every
decision) and its state as std_msgs/String (`exploring`, `look around`, `done: ...`).

With `use_sim_time` the decisions follow /clock (a simulator's time, as ROS nodes do with the
parameter of that name): one decision each time the clock passes the next decision period.

    serve = Serve(ServeConfig(planner="nfig"))
    result = serve.run(stop)        # until exploration is done or `stop` is set
"""

from __future__ import annotations

import logging
import math
import os
import threading
import time
from dataclasses import dataclass, field

from l2e.common.transport import TransportConfig, close_session, open_session
from l2e.evaluation.planners import make_planner
from l2e.explore.goals import GoalExplorer, GoalExplorerConfig
from l2e.explore.grid import OccupancyGrid
from l2e.explore.navigation import NavigationConfig
from l2e.explore.observation import EpisodeClock, observe
from l2e.explore.state import StateConfig
from l2e.explore.viewpoints import ViewpointConfig
from l2e.ros.graph import MAP_QOS, TF_QOS, TOPIC_QOS, TRANSIENT_LOCAL, NodeIdentity, QoS
from l2e.ros.messages import (
    CLOCK,
    MARKER_ARRAY,
    OCCUPANCY_GRID,
    POSE_STAMPED,
    STRING,
    TF_MESSAGE,
    MapInfo,
    Messages,
    read_map,
    read_pose,
    stamp_s,
)
from l2e.ros.node import RosNode
from l2e.sim.robot import RobotConfig

log = logging.getLogger(__name__)
TF_STATIC_QOS = QoS(durability=TRANSIENT_LOCAL, depth=1)
"""tf2's static broadcaster (latched)"""
TRAJECTORY_PERIOD_S = 0.1
"""the robot's past path is kept at this spacing (the simulator's control period), for the
learned planners' path features"""
MAX_TF_DEPTH = 16
PROGRESS_EVERY = 30
"""decisions between progress lines on the log"""
WAITING_STATUS_EVERY_S = 1.0
"""until the first map and pose, the waiting status goes out again this often: a status subscriber
that joins after the node (or whose subscription was not yet matched over the network when the
first one was sent) still learns what the node waits for"""
WAITING_POLL_S = 0.05
"""how often a wall-clock node looks for its first map and pose (it used to spin a core)"""
SIM_TIME_GRACE_S = 0.5
"""with use_sim_time, how long (wall) a tick waits for the map and pose of its instant (a map that
updates less often than the decisions, as slam_toolbox's does, is used as it is after that)"""
ROS_ENDPOINT = "tcp/localhost:7447"
"""the rmw_zenohd router every rmw_zenoh node connects to by default"""


def default_transport() -> TransportConfig:
    """rmw_zenoh's session defaults: a peer that connects to the local router and listens on a
    loopback port of the OS's choosing."""
    return TransportConfig(mode="peer", connect=(ROS_ENDPOINT,), listen=("tcp/localhost:0",))


@dataclass(frozen=True)
class ServeConfig:
    planner: str = "nfig"
    """`nf`, `ig`, `nfig[:LAMBDA]`, `tour[:W]`, `rs` or `l2e[@T][:CHECKPOINT]`"""
    seed: int = 0
    """seeds the planners that draw (`rs`, the sampled policy `l2e`), as an episode's seed does"""
    distro: str = "jazzy"
    domain_id: int = 0
    """ROS_DOMAIN_ID"""
    namespace: str = "/"
    node_name: str = "l2e_explorer"
    map_topic: str = "/map"
    pose_topic: str | None = None
    """a geometry_msgs/PoseStamped topic in the map frame; None reads /tf"""
    map_frame: str = "map"
    base_frame: str = "base_link"
    goal_topic: str = "/goal_pose"
    markers_topic: str = "/explore/viewpoints"
    status_topic: str = "/explore/status"
    use_sim_time: bool = False
    decision_period_s: float = 1.0
    stuck_timeout_s: float = 10.0
    """explore_lite's progress timeout (30 s there, whose progress is approach only; here new area
    counts too)"""
    progress_along_path: bool = False
    """the approach measured along the way on the map, not in a straight line
    (GoalExplorerConfig.progress_along_path)"""
    keep_returned_goal_clocks: bool = True
    """a goal returned to before the map grows resumes its stuck clock
    (GoalExplorerConfig.keep_returned_goal_clocks)"""
    goal_tolerance_m: float = 0.0
    goal_tolerance_rad: float = 0.0
    """a decision whose goal moves by no more than these keeps the goal Nav2 is driving to (no
    new message). At 0 every changed goal is sent, and the robot follows the decisions exactly as
    in `l2e explore`; a heading off by 0.04 rad at one decision changes a whole episode after it
    (docs/robot.md)"""
    budget_s: float = 600.0
    """the episode length a learned planner's time features count down from"""
    robot_radius_m: float = RobotConfig().radius_m
    max_angular_speed_radps: float = RobotConfig().max_angular_speed_radps
    """with no viewpoint in sight, the robot is turned on the spot for a full turn at this rate
    before the explorer tries the recovery margin and gives up"""
    navigation: NavigationConfig = field(default_factory=NavigationConfig)
    viewpoints: ViewpointConfig = field(default_factory=ViewpointConfig)
    transport: TransportConfig = field(default_factory=default_transport)

    def __post_init__(self) -> None:
        if not 0.05 <= self.decision_period_s <= 60:
            raise ValueError(f"decision_period_s must be 0.05..60 s, got {self.decision_period_s}")
        if not self.budget_s > 0:
            raise ValueError(f"budget_s must be positive, got {self.budget_s}")
        if not (self.goal_tolerance_m >= 0 and self.goal_tolerance_rad >= 0):
            raise ValueError("goal_tolerance_m and goal_tolerance_rad must be >= 0")
        if not self.stuck_timeout_s > 0:
            raise ValueError(f"stuck_timeout_s must be positive, got {self.stuck_timeout_s}")
        NodeIdentity(self.node_name, self.namespace, self.domain_id)  # validates the names


@dataclass
class ServeResult:
    decisions: int = 0
    goals_sent: int = 0
    reason: str = ""
    explored_m2: float = 0.0
    """of the last map"""
    rejected: int = 0
    """samples dropped as invalid (bad CDR, bad attachment, unusable map or pose)"""


class _Inputs:
    """The latest map, pose and clock, written by zenoh's threads and read by the decision loop."""

    def __init__(self) -> None:
        self.lock = threading.Condition()
        self.map: MapInfo | None = None
        self.pose: tuple[float, float, float] | None = None
        self.pose_stamp_s = 0.0
        self.clock_s: float | None = None
        self.transforms: dict[str, tuple[str, float, float, float]] = {}
        """child frame -> (parent frame, x, y, yaw) of the latest transform"""
        self.trajectory: list[tuple[float, float, float]] = []
        self.trajectory_stamp_s = 0.0
        self.invalid = 0


class Serve:
    """One `l2e serve` node: a zenoh session, its ROS 2 entities and the decision loop."""

    def __init__(self, config: ServeConfig) -> None:
        self.config = config
        self.messages = Messages(config.distro)
        self.planner = make_planner(config.planner)
        self.planner.reset(config.seed)
        self.explorer = GoalExplorer(
            GoalExplorerConfig(
                robot_radius_m=config.robot_radius_m, stuck_timeout_s=config.stuck_timeout_s,
                progress_along_path=config.progress_along_path,
                keep_returned_goal_clocks=config.keep_returned_goal_clocks,
                look_around_s=2 * math.pi / config.max_angular_speed_radps,
                navigation=config.navigation, viewpoints=config.viewpoints,
            ),
            self.planner, observe=self._observe,
        )  # fmt: skip
        self.state = StateConfig(
            **({"image_size_px": self.planner.image_size_px} if self.planner.image_size_px else {}),
            path_in_image=self.planner.path_in_image, tour_features=self.planner.tour_in_state,
            **({"time_horizon_s": self.planner.time_horizon_s} if self.planner.time_horizon_s else {}),
        )  # fmt: skip
        self.inputs = _Inputs()
        self._start_s: float | None = None
        self._now_s = 0.0
        """the decision's time, and the robot's path up to it (for `_observe`)"""
        self._trajectory: list[tuple[float, float, float]] = []
        self._last_goal: tuple[float, float, float] | None = None
        self.result = ServeResult()
        self.session = None
        self.node: RosNode | None = None

    # --- wiring ----------------------------------------------------------------------------
    def open(self) -> None:
        config = self.config
        self.session = open_session(config.transport)
        identity = NodeIdentity(config.node_name, config.namespace, config.domain_id)
        node = self.node = RosNode(self.session, identity, self.messages)
        self.goals = node.publisher(config.goal_topic, POSE_STAMPED, TOPIC_QOS)
        self.markers = node.publisher(config.markers_topic, MARKER_ARRAY, TOPIC_QOS)
        self.status = node.publisher(config.status_topic, STRING, TOPIC_QOS)
        self._subscriptions = [
            node.subscription(config.map_topic, OCCUPANCY_GRID, MAP_QOS, self._on_map)
        ]
        if config.pose_topic:
            self._subscriptions.append(
                node.subscription(config.pose_topic, POSE_STAMPED, TOPIC_QOS, self._on_pose)
            )
        else:
            for topic, qos in (("/tf", TF_QOS), ("/tf_static", TF_STATIC_QOS)):
                self._subscriptions.append(node.subscription(topic, TF_MESSAGE, qos, self._on_tf))
        if config.use_sim_time:
            self._subscriptions.append(
                node.subscription("/clock", CLOCK, TOPIC_QOS, self._on_clock)
            )

    def close(self) -> None:
        if self.node is not None:
            self.node.close()
            self.node = None
        if self.session is not None:
            close_session(self.session)
            self.session = None

    # --- inputs (zenoh's threads) ----------------------------------------------------------
    def _on_map(self, message, attachment) -> None:
        try:
            info = read_map(message)
        except ValueError as error:
            self._invalid(f"{self.config.map_topic}: {error}")
            return
        if info.frame_id.lstrip("/") != self.config.map_frame:
            self._invalid(
                f"{self.config.map_topic}: frame '{info.frame_id}' is not '{self.config.map_frame}'"
            )
            return
        with self.inputs.lock:
            self.inputs.map = info
            self.inputs.lock.notify_all()

    def _on_pose(self, message, attachment) -> None:
        try:
            position = message.pose.position
            pose = read_pose(position.x, position.y, message.pose.orientation)
        except ValueError as error:
            self._invalid(f"{self.config.pose_topic}: {error}")
            return
        self._set_pose(pose, stamp_s(message.header))

    def _on_tf(self, message, attachment) -> None:
        with self.inputs.lock:
            for transform in message.transforms:
                t = transform.transform
                try:
                    x, y, yaw = read_pose(t.translation.x, t.translation.y, t.rotation)
                except ValueError:
                    self.inputs.invalid += 1
                    continue
                child = transform.child_frame_id.lstrip("/")
                self.inputs.transforms[child] = (transform.header.frame_id.lstrip("/"), x, y, yaw)
            pose = self._lookup_base()
            stamp = max((stamp_s(t.header) for t in message.transforms), default=0.0)
        if pose is not None:
            self._set_pose(pose, stamp)

    def _lookup_base(self) -> tuple[float, float, float] | None:
        """map -> base_frame by composing the latest transforms up the tree (planar)."""
        frame, chain = self.config.base_frame, []
        for _ in range(MAX_TF_DEPTH):
            if frame == self.config.map_frame:
                break
            if frame not in self.inputs.transforms:
                return None
            parent, x, y, yaw = self.inputs.transforms[frame]
            chain.append((x, y, yaw))
            frame = parent
        else:
            return None
        x, y, yaw = 0.0, 0.0, 0.0
        for tx, ty, tyaw in reversed(chain):  # map first
            x, y = (
                x + math.cos(yaw) * tx - math.sin(yaw) * ty,
                y + math.sin(yaw) * tx + math.cos(yaw) * ty,
            )
            yaw += tyaw
        return x, y, math.atan2(math.sin(yaw), math.cos(yaw))

    def _set_pose(self, pose, stamp: float) -> None:
        with self.inputs.lock:
            inputs = self.inputs
            inputs.pose, inputs.pose_stamp_s = pose, stamp
            if (
                not inputs.trajectory
                or stamp - inputs.trajectory_stamp_s >= TRAJECTORY_PERIOD_S - 1e-6
            ):
                inputs.trajectory.append(pose)
                inputs.trajectory_stamp_s = stamp
            inputs.lock.notify_all()

    def _on_clock(self, message, attachment) -> None:
        with self.inputs.lock:
            self.inputs.clock_s = message.clock.sec + message.clock.nanosec * 1e-9
            self.inputs.lock.notify_all()

    def _invalid(self, why: str) -> None:
        with self.inputs.lock:
            self.inputs.invalid += 1
            first = self.inputs.invalid == 1
        (log.warning if first else log.debug)("ignored: %s", why)

    # --- the decision loop -----------------------------------------------------------------
    def run(self, stop: threading.Event, max_decisions: int | None = None) -> ServeResult:
        """Decide every period until exploration is done, `stop` is set or `max_decisions`."""
        next_s = None
        status_s = -math.inf  # when the waiting status last went out
        while not stop.is_set():
            if self._start_s is None and time.monotonic() - status_s >= WAITING_STATUS_EVERY_S:
                self._publish_status("waiting for the map and the pose")
                status_s = time.monotonic()
            now_s = self._wait_tick(next_s, stop)
            if now_s is None:
                continue
            with self.inputs.lock:
                info, pose = self.inputs.map, self.inputs.pose
                trajectory = list(self.inputs.trajectory)
            if info is None or pose is None:
                if not self.config.use_sim_time:  # the wall clock's first tick does not wait
                    stop.wait(WAITING_POLL_S)
                continue
            next_s = now_s + self.config.decision_period_s
            if self._start_s is None:
                self._start_s = now_s
            self._now_s, self._trajectory = now_s, trajectory
            grid = self._grid(info, trajectory)
            if grid is None:
                continue
            decision = self.explorer.decide(grid, pose, now_s)
            self.result.decisions += 1
            self.result.explored_m2 = grid.explored_m2
            self._publish(decision, now_s)
            if self.result.decisions % PROGRESS_EVERY == 1:
                log.info(
                    "t %.0f s: decision %d, %.1f m2 known, %d viewpoints, %s",
                    now_s - self._start_s, self.result.decisions, grid.explored_m2,
                    len(decision.state.viewpoints), decision.reason or "exploring",
                )  # fmt: skip
            if decision.done:
                self.result.reason = decision.reason
                log.info("%s", decision.reason)
                break
            if max_decisions is not None and self.result.decisions >= max_decisions:
                self.result.reason = f"stopped after {max_decisions} decisions"
                break
        else:
            self.result.reason = self.result.reason or "stopped"
        self.result.rejected = self.inputs.invalid + sum(s.rejected for s in self._subscriptions)
        return self.result

    def _wait_tick(self, next_s: float | None, stop: threading.Event) -> float | None:
        """The time of the next decision: the wall clock's, or /clock's with use_sim_time. On
        /clock, wait (up to `SIM_TIME_GRACE_S`) for a map and a pose stamped at the tick or later:
        zenoh keeps each topic in order, not the topics among each other."""
        if not self.config.use_sim_time:
            if next_s is not None:
                stop.wait(max(0.0, next_s - time.time()))
            return time.time()
        inputs = self.inputs
        with inputs.lock:

            def ticked() -> bool:
                return inputs.clock_s is not None and (
                    next_s is None or inputs.clock_s >= next_s - 1e-6
                )

            if not inputs.lock.wait_for(ticked, timeout=0.5):
                return None
            tick_s = inputs.clock_s

            def fresh() -> bool:
                return (
                    inputs.map is not None and inputs.pose is not None
                    and inputs.map.stamp_s >= tick_s - 1e-6 and inputs.pose_stamp_s >= tick_s - 1e-6
                )  # fmt: skip

            inputs.lock.wait_for(fresh, timeout=SIM_TIME_GRACE_S)
            if inputs.map is None or inputs.pose is None:
                return None
            return tick_s

    def _grid(self, info: MapInfo, trajectory) -> OccupancyGrid | None:
        navigation = self.config.navigation
        grid = OccupancyGrid(
            info.bounds_m, info.cell_size_m,
            inflation_radius_m=self.config.robot_radius_m + navigation.inflation_margin_m,
            traversed_radius_m=self.config.robot_radius_m + navigation.traversed_margin_m,
        )  # fmt: skip
        try:
            grid.set_cells(info.cells)
        except ValueError as error:
            self._invalid(f"{self.config.map_topic}: {error}")
            return None
        for x, y, _ in trajectory:
            i, j = grid.xy_to_ij(x, y)
            if grid.contains(i, j):
                grid.mark_traversed(x, y)
        return grid

    def _observe(self, grid, pose, state, goal_xy_m) -> dict:
        clock = EpisodeClock(
            self._now_s - self._start_s, self.config.budget_s, self._trajectory or [pose],
            TRAJECTORY_PERIOD_S, goal_xy_m,
        )  # fmt: skip
        return observe(
            grid, pose, state, clock, self.state, self.config.robot_radius_m,
            self.config.viewpoints.max_viewpoints,
        )  # fmt: skip

    def _publish(self, decision, now_s: float) -> None:
        messages, frame = self.messages, self.config.map_frame
        goal = decision.goal
        if goal is not None and self._goal_changed(goal):
            self.goals.publish(messages.pose_stamped(*goal, now_s, frame))
            self._last_goal = goal
            self.result.goals_sent += 1
        viewpoints = [v.xy_m for v in decision.state.viewpoints]
        active = self._last_goal if goal is not None else None  # the goal Nav2 drives to
        self.markers.publish(messages.viewpoint_markers(viewpoints, active, now_s, frame))
        status = f"done: {decision.reason}" if decision.done else decision.reason or "exploring"
        self._publish_status(status)

    def _goal_changed(self, goal) -> bool:
        last = self._last_goal
        if last is None:
            return True
        turn = abs(math.atan2(math.sin(goal[2] - last[2]), math.cos(goal[2] - last[2])))
        config = self.config
        return (
            math.dist(goal[:2], last[:2]) > config.goal_tolerance_m
            or turn > config.goal_tolerance_rad
        )

    def _publish_status(self, text: str) -> None:
        if self.node is not None:
            self.status.publish(self.messages.string(text))


def domain_id_from_environment() -> int:
    """ROS_DOMAIN_ID as ROS 2 reads it (0 when unset)."""
    text = os.environ.get("ROS_DOMAIN_ID", "0") or "0"
    try:
        return int(text)
    except ValueError:
        raise ValueError(f"ROS_DOMAIN_ID must be an integer 0..232, got '{text}'") from None
