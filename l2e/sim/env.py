"""ExplorationEnv: the gymnasium env whose actions are the candidate viewpoints."""

from __future__ import annotations

import dataclasses
import difflib
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from l2e.explore.decision import DecisionState
from l2e.explore.explorer import Explorer, ExplorerConfig
from l2e.explore.grid import FREE, OccupancyGrid
from l2e.explore.navigation import NavigationConfig
from l2e.explore.observation import EpisodeClock, observe
from l2e.explore.state import ObservationSpec, StateConfig, current_goal_index, to_rgb
from l2e.explore.viewpoints import ViewpointConfig
from l2e.sim.explorable_store import cached_explorable_free
from l2e.sim.floorplan import FloorPlan
from l2e.sim.home_source import draw_home, resolve_home
from l2e.sim.homegen import GeneratorConfig
from l2e.sim.rangefinder import SENSOR_PROFILES, Rangefinder
from l2e.sim.raster import rasterize, sample_start_pose
from l2e.sim.robot import RobotConfig
from l2e.sim.simulated_robot import SimulatedRobot
from l2e.sim.world import HomeWorld

RENDER_MIN_PX = 256
"""render() upscales the state image (by whole pixels) to at least this size"""
EXPLORABLE_CACHE_SIZE = 256
"""homes whose explorable area a process keeps (a 400 m2 home's mask is 0.2 MB)"""
_EXPLORABLE: dict[tuple, np.ndarray] = {}


@dataclass(frozen=True)
class SimConfig:
    """One exploration episode's world, robot and decision settings."""

    home: str = "furnished_home_2"
    """built-in name, HouseExpo .json path, `generated:SEED`, `generated` (a new seed per episode),
    or `plans:FOLDER[#train|heldout]` (a random plan of the folder, or of one half, per episode)"""
    sensor_profile: str = "narrow"
    """a key of `rangefinder.SENSOR_PROFILES`: `narrow` (70 deg, 4 m), `wide` (120 deg, 6 m) or
    `lidar` (360 deg, 6 m)"""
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
    progress_along_path: bool = False
    """the approach that restarts the stuck clock is measured along the path, not in a straight
    line: a goal whose path leads away from it for longer than `stuck_timeout_s` (round a wall)
    is no longer blacklisted on the way, which in a large home sent a learned policy round a loop
    of such goals until its budget ran out (docs/results.md, large_5). Off by default: it lifts the
    large homes at long budgets and costs NF, IG and NF+IG about 1 % of area on the held-out plans
    at theirs (docs/exploration.md); #26's goal benches set it"""
    keep_returned_goal_clocks: bool = True
    """a goal returned to before the map grows again resumes the stuck clock it left with, instead
    of a fresh one (`explorer.GoalClocks`): a learned policy that alternated between two goals
    every decision, driving neither, was never blacklisted. On by default since 2026-12-25; False
    plays the episodes recorded before"""
    switch_penalty_m2: float = 0.0
    """subtracted from the reward when a decision leaves a goal that is still a viewpoint: the
    1 Hz decisions otherwise barely tell keeping a goal from switching, and a learned policy
    dithers between goals (docs/results_log.md). Evaluation reads explored_m2, never the reward"""
    observe: bool = True
    """compute the state (image and features) every step; False leaves it zero but for the action
    mask: a planner that reads only the viewpoints (the rules) then runs an eighth faster"""
    coverage_every_step: bool = True
    """put `coverage` (of the explorable area, a ground-truth measure) in every step's info, as
    evaluation needs for its coverage-time metrics; the explorable area costs up to a few seconds
    per new home, which training actors, drawing a new home per episode and never reading it,
    leave out (False: info has no `coverage`)"""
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
    A Dict: `image` (1, S, S) uint8 palette indices of the rasterized map, channel first (0
    unknown, 1 free, 2 obstacle, 3 frontier, 4 robot, 5 viewpoint, plus 8 on the robot's past
    path with `state.path_in_image`; `l2e.explore.state.to_rgb` expands image[0]; its space is
    Box(0, 255) as image spaces are, so SB3 treats it as an image), `robot` (8,) float32 robot
    features, `viewpoints` (K_max, 24) float32 viewpoint features (zero rows for padding),
    `action_mask` (K_max,) int8, 1 for a valid viewpoint (vector envs stack it with the rest).

    ## Action
    Discrete(K_max): the index of the next goal viewpoint. A masked index raises ValueError;
    `action_masks()` (the sb3-contrib MaskablePPO convention) and `action_space.sample()` know
    the valid ones; a vector env's MultiDiscrete samples valid actions with
    `sample(mask=tuple(observations["action_mask"]))`. Viewpoints are sorted by navigation distance, nearest first.

    ## Rendering
    `render_mode="rgb_array"`: `render()` returns the state image in colour, (S, S, 3) uint8,
    upscaled to at least 256 px; `"human"` shows it in a matplotlib window after every step.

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

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 4}

    def __init__(
        self, config: SimConfig | None = None, render_mode: str | None = None, **overrides
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode {render_mode!r}: choose one of {self.metadata['render_modes']} or None"
            )
        self.render_mode = render_mode
        self._figure = None
        self.config = with_fields(config or SimConfig(), overrides)
        k = self.config.viewpoints.max_viewpoints
        spec = ObservationSpec(self.config.state.image_size_px, k, self.config.state.path_in_image)
        bounds = {
            **spec.bounds,
            "image": (0, 255),
        }  # the palette is a subset; 0..255 marks an image space
        self.observation_space = gym.spaces.Dict(
            {
                key: gym.spaces.Box(*bounds[key], shape, dtype)
                for key, (shape, dtype) in spec.shapes.items()
            }
        )
        self.action_space = MaskedDiscrete(k)
        self.sensor = Rangefinder(SENSOR_PROFILES[self.config.sensor_profile])
        self._plan_cache: dict[str, tuple[FloorPlan, object]] = {}
        self.explorer: Explorer | None = None

    # --- episode ---------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        self.begin(seed=seed, options=options)
        self.explorer.start()
        self.action_space.valid_count = len(self.decision.viewpoints)
        self._last_observation = self._observation()
        if self.render_mode == "human":
            self.render()
        return self._last_observation, self._info()

    def begin(self, *, seed: int | None = None, options: dict | None = None) -> None:
        """Set up an episode as `reset` does (the same home, start and budget for a seed) up to
        the first scan, without the explorer's first decision: for a robot whose goals come from
        elsewhere (`l2e sim-robot`, which `l2e serve` drives over ROS 2)."""
        super().reset(seed=seed)
        options = options or {}
        home = draw_home(options.get("home", self.config.home), self.np_random)
        self.plan, self.raster = self._load(home)
        if "start_pose" in options:
            start = tuple(float(v) for v in options["start_pose"])
        elif self.config.random_start or not self.plan.start_poses:
            start = sample_start_pose(self.raster, self.np_random)
        else:
            start = self.plan.start_poses[0]
        budget_s = self.config.time_budget_s or self.plan.time_budget_s
        self.budget_s = budget_s * self.config.time_budget_scale
        config, robot = self.config, self.config.robot
        self.world = HomeWorld(self.plan, robot, start)
        self.grid = OccupancyGrid(
            self.raster.bounds_m(), config.cell_size_m,
            inflation_radius_m=robot.radius_m + config.navigation.inflation_margin_m,
            traversed_radius_m=robot.radius_m + config.navigation.traversed_margin_m,
        )  # fmt: skip
        simulated = SimulatedRobot(self.world, self.sensor, self.grid)
        self.explorer = Explorer(self.grid, simulated, self._explorer_config(), self.budget_s)
        self.goal_switches = 0
        simulated.sense()

    def step(self, action):
        assert self.explorer is not None, "call reset() first"
        action = int(action)
        viewpoints = self.decision.viewpoints
        if not 0 <= action < len(viewpoints):
            raise ValueError(
                f"action {action} is masked: this state has {len(viewpoints)} valid viewpoints "
                f"(indices 0..{len(viewpoints) - 1}); use observation['action_mask']"
            )
        explored_before = self.grid.explored_m2
        current = current_goal_index(viewpoints, self.explorer.goal_xy_m)
        switched = 0 <= current != action
        self.explorer.go_to(action)
        self.action_space.valid_count = len(self.decision.viewpoints)
        reward = self.grid.explored_m2 - explored_before
        if switched:
            reward -= self.config.switch_penalty_m2
            self.goal_switches += 1
        terminated = len(self.decision.viewpoints) == 0
        truncated = self.world.time_s >= self.budget_s - 1e-9 and not terminated
        self._last_observation = self._observation()
        if self.render_mode == "human":
            self.render()
        return self._last_observation, float(reward), terminated, truncated, self._info()

    def action_masks(self) -> np.ndarray:
        """True for each valid action (a candidate viewpoint) of the current state."""
        mask = np.zeros(self.action_space.n, dtype=bool)
        mask[: len(self.decision.viewpoints)] = True
        return mask

    def render(self):
        """The state image in colour (see the class docstring); None without a render_mode."""
        if self.render_mode is None or self.explorer is None:
            return None
        rgb = to_rgb(self._last_observation["image"][0])
        scale = max(1, -(-RENDER_MIN_PX // rgb.shape[0]))
        rgb = np.repeat(np.repeat(rgb, scale, axis=0), scale, axis=1)
        if self.render_mode == "rgb_array":
            return rgb
        import matplotlib.pyplot as plt

        if self._figure is None:
            self._figure = plt.figure("l2e")
            self._shown = plt.imshow(rgb)
            plt.axis("off")
        self._shown.set_data(rgb)
        plt.pause(1 / self.metadata["render_fps"])
        return None

    def close(self) -> None:
        if self._figure is not None:
            import matplotlib.pyplot as plt

            plt.close(self._figure)
            self._figure = None

    # --- what the explorer holds, for planners, loggers and renders -------------------------
    @property
    def decision(self) -> DecisionState | None:
        return self.explorer.decision if self.explorer is not None else None

    @property
    def trajectory(self) -> list[tuple[float, float, float]]:
        return self.explorer.trajectory

    @property
    def path_xy_m(self) -> np.ndarray:
        return self.explorer.path_xy_m

    @property
    def recovering(self) -> bool:
        return self.explorer.recovering

    # --- internals -------------------------------------------------------------------------
    def _explorer_config(self) -> ExplorerConfig:
        config, robot = self.config, self.config.robot
        return ExplorerConfig(
            robot_radius_m=robot.radius_m,
            max_speed_mps=robot.max_speed_mps,
            max_angular_speed_radps=robot.max_angular_speed_radps,
            decision_period_s=config.decision_period_s,
            control_period_s=config.control_period_s,
            stuck_timeout_s=config.stuck_timeout_s,
            progress_along_path=config.progress_along_path,
            keep_returned_goal_clocks=config.keep_returned_goal_clocks,
            navigation=config.navigation,
            viewpoints=config.viewpoints,
        )

    def _load(self, home: str):
        if home not in self._plan_cache:
            plan = resolve_home(home, self.config.generator)
            self._plan_cache[home] = (plan, rasterize(plan, self.config.cell_size_m))
        return self._plan_cache[home]

    def _observation(self) -> dict:
        if not self.config.observe:
            k = self.config.viewpoints.max_viewpoints
            mask = np.zeros(k, dtype=np.int8)
            mask[: len(self.decision.viewpoints)] = 1
            return {**self._blank_observation(), "action_mask": mask}
        clock = EpisodeClock(
            self.world.time_s, self.budget_s, self.trajectory, self.config.control_period_s,
            self.explorer.goal_xy_m,
        )  # fmt: skip
        return observe(
            self.grid, self.world.robot.pose, self.decision, clock, self.config.state,
            self.config.robot.radius_m, self.config.viewpoints.max_viewpoints,
        )  # fmt: skip

    def _blank_observation(self) -> dict:
        spec = self.observation_space
        return {key: np.zeros(space.shape, space.dtype) for key, space in spec.spaces.items()}

    def coverage(self) -> float:
        """The share of the explorable area (`explorable_m2`) that the map knows as free."""
        explorable = self.explorable()
        known_free = (self.grid.data == FREE) & explorable
        return float(known_free.sum()) / max(float(explorable.sum()), 1.0)

    def explorable(self) -> np.ndarray:
        """The free cells the sensor can see from where the robot can drive (`raster.explorable_free`,
        computed once per home and kept on disk: `l2e.sim.explorable_store`)."""
        key = (self.plan.name, self.config.generator, self.config.cell_size_m,
               self.config.robot.radius_m, self.sensor.config.max_range_m)  # fmt: skip
        if key not in _EXPLORABLE:
            if len(_EXPLORABLE) >= EXPLORABLE_CACHE_SIZE:
                _EXPLORABLE.pop(next(iter(_EXPLORABLE)))
            _EXPLORABLE[key] = cached_explorable_free(self.raster, *key[3:])
        return _EXPLORABLE[key]

    @property
    def explorable_m2(self) -> float:
        return float(self.explorable().sum()) * self.config.cell_size_m**2

    @property
    def path_length_m(self) -> float:
        """How far the robot's centre has travelled this episode."""
        xy = np.asarray(self.trajectory, dtype=np.float64)[:, :2]
        return float(np.hypot(*np.diff(xy, axis=0).T).sum()) if len(xy) > 1 else 0.0

    def _info(self) -> dict:
        coverage = {"coverage": self.coverage()} if self.config.coverage_every_step else {}
        return {
            "explored_m2": self.grid.explored_m2,
            **coverage,
            "collisions": self.world.collisions,
            "sim_time_s": self.world.time_s,
            "num_viewpoints": len(self.decision.viewpoints),
            "goal_switches": self.goal_switches,
            "recovering": self.recovering,
            "home": self.plan.name,
        }


def with_fields(config: SimConfig, overrides: dict) -> SimConfig:
    """`gym.make("l2e/Explore-v0", home=...)`: top-level SimConfig fields as keyword arguments."""
    names = {f.name for f in dataclasses.fields(SimConfig)}
    for key in overrides:
        if key not in names:
            close = difflib.get_close_matches(key, names, n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise ValueError(f"unknown SimConfig field '{key}'{hint}")
    return dataclasses.replace(config, **overrides)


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
