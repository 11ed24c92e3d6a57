"""ExplorationEnv: the gymnasium env whose actions are the candidate viewpoints."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from l2e.explore.decision import DecisionState, make_decision_state
from l2e.explore.grid import OccupancyGrid
from l2e.explore.navigation import NavigationConfig, PathFollower, extract_path
from l2e.explore.state import (
    FEATURE_LIMIT,
    MAX_PIXEL_VALUE,
    ROBOT_FEATURES,
    VIEWPOINT_FEATURES,
    VIEWPOINT_PX,
    StateConfig,
    current_goal_index,
    render_image,
    robot_features,
    viewpoint_features,
)
from l2e.explore.viewpoints import ViewpointConfig
from l2e.sim.floorplan import FloorPlan
from l2e.sim.home_source import draw_home, resolve_home
from l2e.sim.homegen import GeneratorConfig
from l2e.sim.rangefinder import SENSOR_PROFILES, Rangefinder
from l2e.sim.raster import rasterize, sample_start_pose
from l2e.sim.robot import RobotConfig
from l2e.sim.world import HomeWorld

PATH_SAMPLE_S = 0.5
"""the robot's past path reaches the viewpoint features (time spent near each) at this spacing"""
CLOSE_MARGIN_M = 0.03
"""the driving guard's clearance beyond the robot radius (the map is within about a cell of the
walls, and paths keep the inflation margin, 0.08 m, so the guard acts only in a tight spot)"""


@dataclass(frozen=True)
class SimConfig:
    """One exploration episode's world, robot and decision settings."""

    home: str = "furnished_home_2"
    """built-in name, HouseExpo .json path, `generated:SEED`, `generated` (a new seed per episode),
    or `plans:FOLDER[#train|heldout]` (a random plan of the folder, or of one half, per episode)"""
    sensor_profile: str = "narrow"
    """`narrow` (70 deg, 4 m) or `lidar` (360 deg)"""
    time_budget_s: float | None = None
    """None uses the home's budget"""
    time_budget_scale: float = 1.0
    """multiplies the budget: below 1 the homes are not fully explored in time (headroom to win)"""
    decision_period_s: float = 1.0
    """the paper's 1 Hz decisions"""
    control_period_s: float = 0.1
    """path-follower and sensor period (the sensor's 10 Hz)"""
    stuck_timeout_s: float = 4.0
    """a goal that brings no progress (no new area, no approach) for this long is blacklisted"""
    switch_penalty_m2: float = 0.0
    """subtracted from the reward when a decision leaves a goal that is still a viewpoint: the
    1 Hz decisions otherwise barely tell keeping a goal from switching, and a learned policy
    dithers between goals (docs/results_log.md). Evaluation reads explored_m2, never the reward"""
    random_start: bool = True
    """sample a start pose per seed; False uses the plan's first listed start"""
    cell_size_m: float = 0.05
    robot: RobotConfig = field(default_factory=RobotConfig)
    navigation: NavigationConfig = field(default_factory=NavigationConfig)
    viewpoints: ViewpointConfig = field(default_factory=ViewpointConfig)
    state: StateConfig = field(default_factory=StateConfig)
    generator: GeneratorConfig = field(default_factory=GeneratorConfig)

    def __post_init__(self) -> None:
        if self.sensor_profile not in SENSOR_PROFILES:
            raise ValueError(
                f"unknown sensor_profile '{self.sensor_profile}' (profiles: {', '.join(SENSOR_PROFILES)})"
            )
        if self.time_budget_scale <= 0:
            raise ValueError(f"time_budget_scale must be positive, got {self.time_budget_scale}")
        if self.switch_penalty_m2 < 0:
            raise ValueError(f"switch_penalty_m2 must be >= 0, got {self.switch_penalty_m2}")
        if self.decision_period_s <= 0 or self.control_period_s <= 0:
            raise ValueError("decision_period_s and control_period_s must be positive")


class ExplorationEnv(gym.Env):
    """Explore a home with a narrow-FoV robot by choosing among candidate viewpoints.

    ## Observation
    A Dict: `image` (S, S) uint8 palette indices of the rasterized map (0 unknown, 1 free,
    2 obstacle, 3 frontier, 4 robot, 5 viewpoint, plus 8 on the robot's past path with
    `state.path_in_image`; `l2e.explore.state.to_rgb` expands it), `robot` (8,) float32 robot
    features, `viewpoints` (K_max, 24) float32 viewpoint features
    (zero rows for padding), `action_mask` (K_max,) int8, 1 for a valid viewpoint.

    ## Action
    Discrete(K_max): the index of the next goal viewpoint. A masked index raises ValueError.
    Viewpoints are sorted by navigation distance, nearest first.

    ## Reward
    The explored area (m2) gained between two decisions, less `switch_penalty_m2` (default 0)
    when the decision left a goal that is still a viewpoint.

    ## Episode end
    `terminated` when no viewpoint remains (exploration complete); `truncated` at the time budget.
    `info`: explored_m2, coverage, collisions, sim_time_s, num_viewpoints, goal_switches, recovering
    (planning with `navigation.recovery_margin_m`), home.

    ## Options
    `reset(options={"home": ..., "start_pose": (x, y, heading)})`.
    """

    metadata = {"render_modes": []}

    def __init__(self, config: SimConfig | None = None, **overrides) -> None:
        if overrides:
            from l2e.common.config import apply_overrides

            config = apply_overrides(config or SimConfig(), overrides)
        self.config = config or SimConfig()
        k, s = self.config.viewpoints.max_viewpoints, self.config.state.image_size_px
        top_pixel = MAX_PIXEL_VALUE if self.config.state.path_in_image else VIEWPOINT_PX
        self.observation_space = gym.spaces.Dict(
            {
                "image": gym.spaces.Box(0, top_pixel, (s, s), np.uint8),
                "robot": gym.spaces.Box(
                    -FEATURE_LIMIT, FEATURE_LIMIT, (ROBOT_FEATURES,), np.float32
                ),
                "viewpoints": gym.spaces.Box(
                    -FEATURE_LIMIT, FEATURE_LIMIT, (k, VIEWPOINT_FEATURES), np.float32
                ),
                "action_mask": gym.spaces.Box(0, 1, (k,), np.int8),
            }
        )
        self.action_space = MaskedDiscrete(k)
        self.sensor = Rangefinder(SENSOR_PROFILES[self.config.sensor_profile])
        self._plan_cache: dict[str, tuple[FloorPlan, object]] = {}
        self.decision: DecisionState | None = None

    # --- episode ---------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = options or {}
        home = options.get("home", self.config.home)
        home = draw_home(home, self.np_random)
        self.plan, self.raster = self._load(home)
        if "start_pose" in options:
            start = tuple(float(v) for v in options["start_pose"])
        elif self.config.random_start or not self.plan.start_poses:
            start = sample_start_pose(self.raster, self.np_random)
        else:
            start = self.plan.start_poses[0]
        budget_s = self.config.time_budget_s or self.plan.time_budget_s
        self.budget_s = budget_s * self.config.time_budget_scale
        self.world = HomeWorld(self.plan, self.config.robot, start)
        robot = self.config.robot
        navigation = self.config.navigation
        self.grid = OccupancyGrid(
            self.raster.bounds_m(), self.config.cell_size_m,
            inflation_radius_m=robot.radius_m + navigation.inflation_margin_m,
            traversed_radius_m=robot.radius_m + navigation.traversed_margin_m,
        )  # fmt: skip
        self.follower = PathFollower(self.config.navigation)
        self.blacklist: list[tuple[float, float]] = []
        self.path_xy_m = np.zeros((0, 2))
        self.trajectory = [start]
        self._goal = None
        self._viewpoint = None
        self.goal_switches = 0
        self.recovering = False
        self._sense()
        self._decide(spin_if_empty=True)
        return self._observation(), self._info()

    def step(self, action):
        assert self.decision is not None, "call reset() first"
        action = int(action)
        viewpoints = self.decision.viewpoints
        if not 0 <= action < len(viewpoints):
            raise ValueError(
                f"action {action} is masked: this state has {len(viewpoints)} valid viewpoints "
                f"(indices 0..{len(viewpoints) - 1}); use observation['action_mask']"
            )
        explored_before = self.grid.explored_m2
        current = current_goal_index(viewpoints, self._goal_xy_m)
        switched = 0 <= current != action
        self._follow(viewpoints[action])
        self._drive(self.config.decision_period_s)
        self._check_progress(explored_before)
        self._decide(spin_if_empty=False)
        reward = self.grid.explored_m2 - explored_before
        if switched:
            reward -= self.config.switch_penalty_m2
            self.goal_switches += 1
        terminated = len(self.decision.viewpoints) == 0
        truncated = self.world.time_s >= self.budget_s - 1e-9 and not terminated
        return self._observation(), float(reward), terminated, truncated, self._info()

    # --- internals -------------------------------------------------------------------------
    def _load(self, home: str):
        if home not in self._plan_cache:
            plan = resolve_home(home, self.config.generator)
            self._plan_cache[home] = (plan, rasterize(plan, self.config.cell_size_m))
        return self._plan_cache[home]

    def _sense(self) -> None:
        pose = self.world.robot.pose
        ranges, hit = self.sensor.scan(self.world.space, pose)
        config = self.sensor.config
        self.grid.update(pose, ranges, hit, config.beam_angles_rad(), config.max_range_m)
        self.grid.mark_free_disk(pose[0], pose[1], self.config.robot.radius_m)
        self.grid.mark_traversed(pose[0], pose[1])

    def _drive(self, seconds: float) -> None:
        period = self.config.control_period_s
        robot = self.config.robot
        end = min(self.world.time_s + seconds, self.budget_s)
        while self.world.time_s < end - 1e-9:
            pose = self.world.robot.pose
            v, w = self.follower.command(pose, robot.max_speed_mps, robot.max_angular_speed_radps)
            if v > 0 and self._closes_in(pose, v, w):
                v, w = self.follower.command(
                    pose, robot.max_speed_mps, robot.max_angular_speed_radps, careful=True
                )
                if v > 0 and self._closes_in(pose, v, w):
                    v = 0.0
            self.world.robot.drive(v, w)
            self.world.step(period)
            self._sense()
            self.trajectory.append(self.world.robot.pose)
            if self._path_ahead_blocked():
                self._replan()

    def _closes_in(self, pose, v: float, w: float) -> bool:
        """Would (v, w), held for two control periods, bring the robot nearer than its radius plus
        CLOSE_MARGIN_M to a mapped obstacle, and nearer than it is now? An obstacle first seen
        beside the robot (outside the narrow view) can leave it closer to a wall than any path
        goes, and a pure-pursuit arc then cuts the inside of the next bend."""
        grid, (x, y, heading) = self.grid, pose
        dt = 2 * self.config.control_period_s
        heading_mid = heading + 0.5 * w * dt
        ahead = (x + v * dt * math.cos(heading_mid), y + v * dt * math.sin(heading_mid))
        here, there = grid.xy_to_ij(x, y), grid.xy_to_ij(*ahead)
        if not (grid.contains(*here) and grid.contains(*there)):
            return False
        now, then = grid.obstacle_distance_m[here], grid.obstacle_distance_m[there]
        return bool(then < self.config.robot.radius_m + CLOSE_MARGIN_M and then < now)

    def _path_ahead_blocked(self) -> bool:
        """An obstacle seen since the last decision may now lie on the path: check 1 m ahead."""
        ahead = self.follower.upcoming(1.0)
        if len(ahead) == 0:
            return False
        grid = self.grid
        ij = ((ahead - grid.origin_xy_m) // grid.cell_size_m).astype(int)[:, ::-1]
        return bool(grid.blocked_at(ij).any())

    def _replan(self) -> None:
        """Plan again to the same viewpoint on the updated map; stop if it cannot be reached."""
        from l2e.explore.navigation import compute_distance_field

        viewpoint = self._viewpoint
        field = compute_distance_field(
            self.grid, self.world.robot.pose[:2], self.config.navigation.proximity_weight
        )
        path = (
            extract_path(field, viewpoint.ij)
            if field is not None and self.grid.navigable()[viewpoint.ij]
            else None
        )
        if path is None:
            self.follower.set_path(np.zeros((0, 2)))
            self.world.robot.drive(0.0, 0.0)
            return
        self._set_path(path, viewpoint)

    def _follow(self, viewpoint) -> None:
        path = extract_path(self.decision.field, viewpoint.ij)
        assert path is not None, "viewpoints are reachable by construction"
        self._set_path(path, viewpoint)
        self._viewpoint = viewpoint
        goal = (viewpoint.xy_m, viewpoint.distance_m)
        if (
            self._goal is None
            or math.dist(self._goal[0], goal[0]) > self.config.viewpoints.blacklist_radius_m
        ):
            self._goal = (
                goal[0],
                goal[1],
                self.world.time_s,
            )  # a new goal restarts the stuck clock

    @property
    def _goal_xy_m(self) -> tuple[float, float] | None:
        """where the last chosen viewpoint stands (None before the first decision)"""
        return self._viewpoint.xy_m if self._viewpoint is not None else None

    def _set_path(self, path_ij, viewpoint) -> None:
        self.path_xy_m = np.array([self.grid.ij_to_xy(i, j) for i, j in path_ij])
        grid, (x, y, _) = self.grid, self.world.robot.pose
        inside_margin = bool(grid.blocked_at(np.array([grid.xy_to_ij(x, y)]))[0])
        self.follower.set_path(self.path_xy_m, viewpoint.heading_to_frontier_rad, inside_margin)

    def _check_progress(self, explored_before: float) -> None:
        """explore_lite's rule: blacklist a goal that brought no progress for stuck_timeout_s."""
        xy, best_distance, since_s = self._goal
        x, y, _ = self.world.robot.pose
        remaining = math.dist((x, y), xy)
        if self.grid.explored_m2 - explored_before > 0.05 or remaining < best_distance - 0.1:
            self._goal = (xy, min(best_distance, remaining), self.world.time_s)
        elif self.world.time_s - since_s >= self.config.stuck_timeout_s:
            self.blacklist.append(xy)
            self._goal = None

    def _decide(self, spin_if_empty: bool) -> None:
        self._update_decision()
        # A narrow sensor may leave frontiers without a viewpoint (at the start, or after a turn in
        # a tight spot): look around on the spot, up to one full turn, before giving up.
        full_turn_s = 2 * math.pi / self.config.robot.max_angular_speed_radps
        spun_s = 0.0
        while (
            not self.decision.viewpoints
            and (spin_if_empty or self.decision.frontiers)
            and spun_s < full_turn_s
            and self.world.time_s < self.budget_s - 1e-9
        ):
            self.follower.set_path(np.zeros((0, 2)))
            self.world.robot.drive(0.0, self.config.robot.max_angular_speed_radps)
            self._drive_open_loop(self.config.decision_period_s)
            spun_s += self.config.decision_period_s
            self._update_decision()
        if not self.decision.viewpoints and self.decision.frontiers and not self.recovering:
            self._recover()
        if not self.decision.viewpoints and self.decision.frontiers and self.blacklist:
            # every goal left was blacklisted: try them again rather than stop with frontiers left
            # (the map has grown since, and stopping early can only lose area)
            self.blacklist.clear()
            self._update_decision()
            if not self.decision.viewpoints and not self.recovering:
                self._recover()
        self.world.robot.drive(0.0, 0.0)
        self.action_space.valid_count = len(self.decision.viewpoints)

    def _update_decision(self) -> None:
        """The decision with the usual margin; while recovering, the narrow one if that is empty."""
        self.decision = self._decision_with_margin(self.config.navigation.inflation_margin_m)
        if self.decision.viewpoints:
            self.recovering = False
        elif self.recovering:
            self._recover()

    def _recover(self) -> None:
        """Frontiers remain but no viewpoint is reachable with the usual margin: plan with
        `navigation.recovery_margin_m` until a decision finds viewpoints with the usual one again.
        The map keeps the narrow margin meanwhile, so replanning and the path check agree with the
        plan that squeezes through."""
        navigation = self.config.navigation
        if navigation.recovery_margin_m >= navigation.inflation_margin_m:
            return
        decision = self._decision_with_margin(navigation.recovery_margin_m)
        self.recovering = bool(decision.viewpoints)
        if self.recovering:
            self.decision = decision
        else:
            self.grid.inflation_radius_m = (
                self.config.robot.radius_m + navigation.inflation_margin_m
            )

    def _decision_with_margin(self, margin_m: float) -> DecisionState:
        """Inflate the map by the robot radius plus `margin_m` (it stays so) and decide on it."""
        self.grid.inflation_radius_m = self.config.robot.radius_m + margin_m
        return make_decision_state(
            self.grid, self.world.robot.pose[:2], self.config.viewpoints, self.blacklist,
            self.config.navigation.proximity_weight,
        )  # fmt: skip

    def _drive_open_loop(self, seconds: float) -> None:
        """Keep the current command for `seconds` (bounded by the budget), sensing as usual."""
        period = self.config.control_period_s
        end = min(self.world.time_s + seconds, self.budget_s)
        while self.world.time_s < end - 1e-9:
            self.world.step(period)
            self._sense()
            self.trajectory.append(self.world.robot.pose)

    def _observation(self) -> dict:
        k = self.config.viewpoints.max_viewpoints
        viewpoints = self.decision.viewpoints
        pose = self.world.robot.pose
        mask = np.zeros(k, dtype=np.int8)
        mask[: len(viewpoints)] = 1
        stride = max(1, round(PATH_SAMPLE_S / self.config.control_period_s))
        path_xy_m = np.array(self.trajectory[::stride])[:, :2]
        return {
            "image": render_image(
                self.grid,
                pose[:2],
                viewpoints,
                self.config.state.image_size_px,
                self.config.robot.radius_m,
                path_xy_m if self.config.state.path_in_image else None,
            ),
            "robot": robot_features(
                self.grid, pose, self.world.time_s, self.budget_s, len(viewpoints), k
            ),
            "viewpoints": viewpoint_features(
                self.grid,
                pose,
                viewpoints,
                k,
                self.config.state.unknown_window_m,
                self._goal_xy_m,
                path_xy_m,
                stride * self.config.control_period_s,
            ),  # fmt: skip
            "action_mask": mask,
        }

    def coverage(self) -> float:
        known_free = (self.grid.data == 0) & self.raster.reachable_free
        return float(known_free.sum()) / max(float(self.raster.reachable_free.sum()), 1.0)

    def _info(self) -> dict:
        return {
            "explored_m2": self.grid.explored_m2,
            "coverage": self.coverage(),
            "collisions": self.world.collisions,
            "sim_time_s": self.world.time_s,
            "num_viewpoints": len(self.decision.viewpoints),
            "goal_switches": self.goal_switches,
            "recovering": self.recovering,
            "home": self.plan.name,
        }


class MaskedDiscrete(gym.spaces.Discrete):
    """Discrete(K_max) whose sample() draws among the current state's valid viewpoints."""

    def __init__(self, n: int) -> None:
        super().__init__(n)
        self.valid_count = n

    def sample(self, mask=None, probability=None):
        if mask is None and probability is None and 0 < self.valid_count < self.n:
            mask = np.zeros(self.n, dtype=np.int8)
            mask[: self.valid_count] = 1
        return super().sample(mask=mask, probability=probability)
