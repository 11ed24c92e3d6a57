"""GoalExplorer: the explorer for a robot that drives itself (Nav2), as explore_lite is.

`Explorer` drives the simulated robot between decisions; a real robot's navigation stack does that
part, so this one only decides: at each tick it takes the latest map and pose, blacklists a goal
that brought no progress (explore_lite's progress timeout), asks the planner for the next
viewpoint and says where to go. When frontiers remain but no viewpoint is reachable, it plans with
the recovery margin as `Explorer` does, and otherwise asks the robot to turn on the spot (the
narrow sensor's look around); with no frontier left, exploration is done.

    explorer = GoalExplorer(GoalExplorerConfig(robot_radius_m=0.2), planner)
    decision = explorer.decide(grid, pose, time_s)
    decision.goal          # (x_m, y_m, heading_rad), or None when done
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from l2e.explore.decision import DecisionState, make_decision_state
from l2e.explore.explorer import PROGRESS_APPROACH_M, PROGRESS_AREA_M2, Goal
from l2e.explore.grid import OccupancyGrid
from l2e.explore.navigation import NavigationConfig
from l2e.explore.planners import Planner
from l2e.explore.viewpoints import Viewpoint, ViewpointConfig

LOOK_AROUND_RAD = 2 * math.pi / 3
"""a turn-on-the-spot goal turns the robot this far past its heading"""


@dataclass(frozen=True)
class GoalExplorerConfig:
    robot_radius_m: float
    stuck_timeout_s: float = 4.0
    """a goal that brings no new area and no approach for this long is blacklisted"""
    look_around_s: float = 8.0
    """how long to turn on the spot looking for a viewpoint before giving up (a full turn of the
    default robot at 1 rad/s is 6.3 s)"""
    navigation: NavigationConfig = field(default_factory=NavigationConfig)
    viewpoints: ViewpointConfig = field(default_factory=ViewpointConfig)

    def __post_init__(self) -> None:
        if not (self.robot_radius_m > 0 and self.stuck_timeout_s > 0 and self.look_around_s >= 0):
            raise ValueError(
                "robot_radius_m and stuck_timeout_s must be positive and look_around_s >= 0, got "
                f"{self.robot_radius_m}, {self.stuck_timeout_s}, {self.look_around_s}"
            )


@dataclass
class GoalDecision:
    goal: tuple[float, float, float] | None
    """where to drive and the heading to face there; None when exploration is done"""
    state: DecisionState
    index: int | None = None
    """the chosen viewpoint of `state.viewpoints` (None for a look-around or when done)"""
    done: bool = False
    reason: str = ""
    """why exploration ended, or `look around`"""


class GoalExplorer:
    """Decides goals for a robot that drives itself; `observe(grid, pose, state, goal_xy_m)` builds
    the observation of planners that read one (the learned ones)."""

    def __init__(
        self,
        config: GoalExplorerConfig,
        planner: Planner,
        observe: Callable[..., dict] | None = None,
    ) -> None:
        self.config, self.planner, self._observe = config, planner, observe
        self.blacklist: list[tuple[float, float]] = []
        self.goal: Goal | None = None
        self.viewpoint: Viewpoint | None = None
        self._explored_m2: float | None = None
        self._looking_since_s: float | None = None
        self.recovering = False

    def decide(
        self, grid: OccupancyGrid, pose: tuple[float, float, float], time_s: float
    ) -> GoalDecision:
        self._check_progress(grid, pose, time_s)
        state = self._decision(grid, pose)
        if not state.viewpoints and state.frontiers and self.blacklist:
            # every goal left was blacklisted: try them again rather than stop with frontiers left
            self.blacklist.clear()
            state = self._decision(grid, pose)
        if not state.viewpoints:
            return self._look_around_or_stop(state, pose, time_s)
        self._looking_since_s = None
        observation = (
            self._observe(grid, pose, state, self.goal_xy_m)
            if self._observe is not None and self.planner.reads_observation
            else None
        )
        index = self.planner.select(state.viewpoints, observation, state)
        viewpoint = state.viewpoints[index]
        new_goal = self.goal is None or (
            math.dist(self.goal.xy_m, viewpoint.xy_m) > self.config.viewpoints.blacklist_radius_m
        )
        if new_goal:  # a new goal restarts the stuck clock
            self.goal = Goal(viewpoint.xy_m, viewpoint.distance_m, time_s)
        self.viewpoint = viewpoint
        return GoalDecision((*viewpoint.xy_m, viewpoint.heading_to_frontier_rad), state, index)

    @property
    def goal_xy_m(self) -> tuple[float, float] | None:
        return self.viewpoint.xy_m if self.viewpoint is not None else None

    def _look_around_or_stop(self, state, pose, time_s) -> GoalDecision:
        if self._looking_since_s is None:
            self._looking_since_s = time_s
        if state.field is not None and not state.frontiers and self._explored_m2:
            return GoalDecision(
                None, state, done=True, reason="exploration complete: no frontier left"
            )
        if time_s - self._looking_since_s > self.config.look_around_s:
            reason = "no reachable viewpoint after looking around"
            if state.frontiers:
                reason += f" ({len(state.frontiers)} frontiers left)"
            return GoalDecision(None, state, done=True, reason=reason)
        x, y, heading = pose
        return GoalDecision((x, y, heading + LOOK_AROUND_RAD), state, reason="look around")

    def _check_progress(self, grid: OccupancyGrid, pose, time_s: float) -> None:
        """explore_lite's rule, as `Explorer` applies it: blacklist a goal that brought no new area
        and no approach for `stuck_timeout_s`."""
        explored_before, self._explored_m2 = self._explored_m2, grid.explored_m2
        goal = self.goal
        if goal is None or explored_before is None:
            return
        remaining = math.dist(pose[:2], goal.xy_m)
        gained = grid.explored_m2 - explored_before
        if gained > PROGRESS_AREA_M2 or remaining < goal.best_distance_m - PROGRESS_APPROACH_M:
            self.goal = Goal(goal.xy_m, min(goal.best_distance_m, remaining), time_s)
        elif time_s - goal.progress_s >= self.config.stuck_timeout_s:
            self.blacklist.append(goal.xy_m)
            self.goal = None

    def _decision(self, grid: OccupancyGrid, pose) -> DecisionState:
        """The usual margin; the recovery margin when that leaves frontiers but no viewpoint."""
        navigation = self.config.navigation
        state = self._with_margin(grid, pose, navigation.inflation_margin_m)
        self.recovering = False
        if not state.viewpoints and state.frontiers:
            narrow = self._with_margin(grid, pose, navigation.recovery_margin_m)
            if narrow.viewpoints:
                self.recovering = True
                return narrow
            grid.inflation_radius_m = self.config.robot_radius_m + navigation.inflation_margin_m
        return state

    def _with_margin(self, grid: OccupancyGrid, pose, margin_m: float) -> DecisionState:
        grid.inflation_radius_m = self.config.robot_radius_m + margin_m
        return make_decision_state(
            grid, pose[:2], self.config.viewpoints, self.blacklist,
            self.config.navigation.proximity_weight,
        )  # fmt: skip
