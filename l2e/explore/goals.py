"""GoalExplorer: the explorer for a robot that drives itself (Nav2), as explore_lite is.

`Explorer` drives the simulated robot between decisions; a real robot's navigation stack does that
part, so this one only decides: at each tick it takes the latest map and pose, blacklists a goal
that brought no progress (explore_lite's progress timeout), asks the planner for the next
viewpoint and says where to go. When frontiers remain but no viewpoint is reachable, it plans with
the recovery margin as `Explorer` does, and otherwise asks the robot to turn on the spot (the
narrow sensor's look around), in `Explorer`'s order; with no frontier left, exploration is done.

    explorer = GoalExplorer(GoalExplorerConfig(robot_radius_m=0.2), planner)
    decision = explorer.decide(grid, pose, time_s)
    decision.goal          # (x_m, y_m, heading_rad), or None when done
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from l2e.explore.decision import DecisionState, make_decision_state
from l2e.explore.explorer import Goal, GoalClocks
from l2e.explore.grid import OccupancyGrid
from l2e.explore.navigation import NavigationConfig, compute_distance_field
from l2e.explore.planners import Planner
from l2e.explore.viewpoints import Viewpoint, ViewpointConfig

LOOK_AROUND_RAD = 2 * math.pi / 3
"""a turn-on-the-spot goal turns the robot this far past its heading"""


@dataclass(frozen=True)
class GoalExplorerConfig:
    robot_radius_m: float
    stuck_timeout_s: float = 4.0
    """a goal that brings no new area and no approach for this long is blacklisted"""
    progress_along_path: bool = False
    """measure the approach along the way on the current map (one more Dijkstra pass per
    decision) instead of in a straight line, as `ExplorerConfig.progress_along_path`: a goal round
    a wall is not blacklisted while the robot drives the way round"""
    keep_returned_goal_clocks: bool = True
    """a goal returned to before the map grows resumes its stuck clock, as
    `ExplorerConfig.keep_returned_goal_clocks`"""
    look_around_s: float = 8.0
    """how long to turn on the spot looking for a viewpoint before the recovery margin and giving
    up: a full turn (`Explorer`'s limit; 7.9 s for the default robot at 0.8 rad/s)"""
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
        self.clocks = GoalClocks(config.keep_returned_goal_clocks)
        self.viewpoint: Viewpoint | None = None
        self._explored_m2: float | None = None
        self._looking_since_s: float | None = None
        self.recovering = False

    def decide(
        self, grid: OccupancyGrid, pose: tuple[float, float, float], time_s: float
    ) -> GoalDecision:
        """`Explorer.decide`'s order, spread over decisions: the usual margin (the narrow one while
        recovering); no viewpoint: look around (even with no frontier at the very start) until a
        full turn's time has passed; then the recovery margin; then the blacklisted goals again;
        then done."""
        first = self._explored_m2 is None
        self._check_progress(grid, pose, time_s)
        state = self._update(grid, pose)
        if not state.viewpoints and (state.frontiers or first) and self._may_look(time_s):
            x, y, heading = pose
            return GoalDecision((x, y, heading + LOOK_AROUND_RAD), state, reason="look around")
        if not state.viewpoints and state.frontiers and not self.recovering:
            state = self._recover(grid, pose, state)
        if not state.viewpoints and state.frontiers and self.blacklist:
            # every goal left was blacklisted: try them again rather than stop with frontiers left
            self.blacklist.clear()
            self.clocks.forget()
            state = self._update(grid, pose)
            if not state.viewpoints and not self.recovering:
                state = self._recover(grid, pose, state)
        if not state.viewpoints:
            if state.field is None:
                reason = "the robot stands on no navigable cell of the map"
            elif state.frontiers:
                reason = f"no reachable viewpoint ({len(state.frontiers)} frontiers left)"
            else:
                reason = "exploration complete: no frontier left"
            return GoalDecision(None, state, done=True, reason=reason)
        self._looking_since_s = None
        observation = (
            self._observe(grid, pose, state, self.goal_xy_m)
            if self._observe is not None and self.planner.reads_observation
            else None
        )
        index = self.planner.select(state.viewpoints, observation, state)
        viewpoint = state.viewpoints[index]
        # a new goal restarts the stuck clock (or resumes its own, GoalClocks)
        self.goal = self.clocks.choose(
            self.goal,
            viewpoint.xy_m,
            viewpoint.distance_m,
            time_s,
            self.config.viewpoints.blacklist_radius_m,
        )
        self.viewpoint = viewpoint
        return GoalDecision((*viewpoint.xy_m, viewpoint.heading_to_frontier_rad), state, index)

    @property
    def goal_xy_m(self) -> tuple[float, float] | None:
        return self.viewpoint.xy_m if self.viewpoint is not None else None

    def _may_look(self, time_s: float) -> bool:
        """Look around for `look_around_s` from the first decision without a viewpoint."""
        if self._looking_since_s is None:
            self._looking_since_s = time_s
        return time_s - self._looking_since_s < self.config.look_around_s - 1e-9

    def _check_progress(self, grid: OccupancyGrid, pose, time_s: float) -> None:
        """explore_lite's rule, as `Explorer` applies it: blacklist a goal that brought no new area
        and no approach for `stuck_timeout_s`."""
        explored_before, self._explored_m2 = self._explored_m2, grid.explored_m2
        goal = self.goal
        if goal is None or explored_before is None:
            return
        gained = grid.explored_m2 - explored_before
        self.clocks.after_decision(gained)
        remaining_m = (
            self._way_m(grid, pose, goal.xy_m) if self.config.progress_along_path else None
        )
        self.goal = goal.after(pose[:2], gained, time_s, self.config.stuck_timeout_s, remaining_m)
        if self.goal is None:
            self.blacklist.append(goal.xy_m)

    def _way_m(self, grid: OccupancyGrid, pose, xy_m: tuple[float, float]) -> float | None:
        """The path distance from the robot to `xy_m` on the current map (the viewpoints'
        distance); None where there is no way (the straight line stands in)."""
        field = compute_distance_field(grid, pose[:2], self.config.navigation.proximity_weight)
        i, j = grid.xy_to_ij(*xy_m)
        if field is None or not grid.contains(i, j):
            return None
        way_m = field.distance_to(i, j)
        return way_m if math.isfinite(way_m) else None

    def _update(self, grid: OccupancyGrid, pose) -> DecisionState:
        """The usual margin; while recovering and that finds no viewpoint, the recovery margin."""
        state = self._with_margin(grid, pose, self.config.navigation.inflation_margin_m)
        if state.viewpoints:
            self.recovering = False
        elif self.recovering:
            state = self._recover(grid, pose, state)
        return state

    def _recover(self, grid: OccupancyGrid, pose, state: DecisionState) -> DecisionState:
        """Frontiers remain but no viewpoint is reachable with the usual margin: plan with
        `navigation.recovery_margin_m` until the usual one finds viewpoints again."""
        navigation = self.config.navigation
        if navigation.recovery_margin_m >= navigation.inflation_margin_m:
            return state
        narrow = self._with_margin(grid, pose, navigation.recovery_margin_m)
        self.recovering = bool(narrow.viewpoints)
        if self.recovering:
            return narrow
        grid.inflation_radius_m = self.config.robot_radius_m + navigation.inflation_margin_m
        return state

    def _with_margin(self, grid: OccupancyGrid, pose, margin_m: float) -> DecisionState:
        grid.inflation_radius_m = self.config.robot_radius_m + margin_m
        return make_decision_state(
            grid, pose[:2], self.config.viewpoints, self.blacklist,
            self.config.navigation.proximity_weight,
        )  # fmt: skip
