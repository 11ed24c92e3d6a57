"""Explorer: the robot-side control loop around one planner's choices (explore_lite's node).

Given a map, a pose and a clock, it turns a chosen viewpoint into a path and drives it, guards the
drive near walls, replans when the path ahead closes, blacklists a goal that brings no progress,
turns on the spot when the narrow sensor leaves frontiers without a viewpoint, and recovers
through narrow doorways. It knows nothing of the simulator: a `Robot` gives it the pose and the
clock and takes its drive commands, and the map it plans on fills as the robot's time passes.

    explorer = Explorer(grid, robot, ExplorerConfig(...))
    explorer.start()                       # the first decision (turning on the spot if needed)
    while explorer.decision.viewpoints:
        viewpoints = explorer.decision.viewpoints
        explorer.go_to(planner.select(viewpoints, observation, explorer.decision))
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np

from l2e.explore.decision import DecisionState, make_decision_state
from l2e.explore.grid import OccupancyGrid
from l2e.explore.navigation import (
    NavigationConfig,
    PathFollower,
    compute_distance_field,
    extract_path,
)
from l2e.explore.viewpoints import Viewpoint, ViewpointConfig

CLOSE_MARGIN_M = 0.03
"""the driving guard's clearance beyond the robot radius (the map is within about a cell of the
walls, and paths keep the inflation margin, 0.08 m, so the guard acts only in a tight spot)"""
PATH_CHECK_AHEAD_M = 1.0
"""how far along the path an obstacle seen since the last decision makes the explorer replan"""
PROGRESS_AREA_M2 = 0.05
"""new area per decision that counts as progress towards the goal (the stuck clock restarts)"""
PROGRESS_APPROACH_M = 0.1
"""so does coming this much nearer the goal than ever before"""
TIME_EPSILON_S = 1e-9
RETRACE_PROGRESS_M, RETRACE_PROGRESS_RAD = 0.02, 0.1
"""a decision period of retracing that moved and turned the robot less than these ends the
retrace (the driving guard holds it)"""
TRAIL_SPACING_M = 0.05
"""the spacing of the retraced trail's points (a cell)"""


def trail_back(trajectory_xy_m: np.ndarray, limit_m: float) -> np.ndarray:
    """The robot's trail from where it stands back towards its start: `trajectory_xy_m` (oldest
    first) reversed, thinned to points `TRAIL_SPACING_M` apart, up to `limit_m` long."""
    points = [trajectory_xy_m[-1]]
    length_m = 0.0
    for xy in trajectory_xy_m[-2::-1]:
        step = math.dist(points[-1], xy)
        if step < TRAIL_SPACING_M:
            continue
        if length_m + step > limit_m:
            break
        points.append(xy)
        length_m += step
    return np.array(points)


class Robot(Protocol):
    """What the explorer needs of a robot: the simulator's (`l2e.sim.robot_io`) or a real one's."""

    @property
    def pose(self) -> tuple[float, float, float]:
        """x_m, y_m, heading_rad in the map frame"""

    @property
    def time_s(self) -> float:
        """the robot's clock"""

    def drive(self, v_mps: float, w_radps: float) -> None:
        """hold this command until the next one"""

    def advance(self, dt_s: float) -> None:
        """let `dt_s` pass: the robot moves and the explorer's map takes in what its sensor saw"""


@dataclass(frozen=True)
class ExplorerConfig:
    """The explorer's timing, the robot's size and speeds, and its planning settings."""

    robot_radius_m: float
    max_speed_mps: float
    max_angular_speed_radps: float
    decision_period_s: float = 1.0
    control_period_s: float = 0.1
    stuck_timeout_s: float = 4.0
    progress_along_path: bool = False
    """measure the approach that restarts the stuck clock along the path being followed, not in a
    straight line (explore_lite's rule): a path that first leads away from its goal (round a wall)
    then keeps its goal. Off by default (see SimConfig)"""
    keep_returned_goal_clocks: bool = True
    """a goal returned to before the map grows resumes its stuck clock (`GoalClocks`). On by
    default since 2026-12-25 (see SimConfig)"""
    navigation: NavigationConfig = field(default_factory=NavigationConfig)
    viewpoints: ViewpointConfig = field(default_factory=ViewpointConfig)


@dataclass
class Goal:
    """The goal being driven to and its stuck clock (explore_lite's progress timeout)."""

    xy_m: tuple[float, float]
    best_distance_m: float
    """the nearest the robot has come to it"""
    progress_s: float
    """when it last made progress"""

    def after(
        self,
        xy_m: tuple[float, float],
        gained_m2: float,
        now_s: float,
        stuck_timeout_s: float,
        remaining_m: float | None = None,
    ) -> Goal | None:
        """explore_lite's rule: this goal after a decision period that mapped `gained_m2` and left
        the robot at `xy_m`, `remaining_m` from the goal (None: the straight line); its stuck
        clock restarts with new area or a nearer approach. None when it brought no progress for
        `stuck_timeout_s` (the caller blacklists it)."""
        remaining = math.dist(xy_m, self.xy_m) if remaining_m is None else remaining_m
        if gained_m2 > PROGRESS_AREA_M2 or remaining < self.best_distance_m - PROGRESS_APPROACH_M:
            return Goal(self.xy_m, min(self.best_distance_m, remaining), now_s)
        if now_s - self.progress_s >= stuck_timeout_s:
            return None
        return self


@dataclass
class GoalClocks:
    """Which stuck clock a newly chosen goal starts with. By default a fresh one, as explore_lite
    does. With `keep_returned`, a goal the robot comes back to before the map has grown again
    resumes the clock it left with (and is measured from where the robot stands now): a policy
    that alternates between two goals every decision, driving neither, then blacklists both
    within `stuck_timeout_s`, where fresh clocks let it alternate until the budget ran out (a
    large home, 962 switches and 2.5 m driven in 1,800 s; docs/results.md)."""

    keep_returned: bool = False
    left: list[Goal] = field(default_factory=list)
    """goals left since the map last grew"""

    def choose(
        self,
        goal: Goal | None,
        xy_m: tuple[float, float],
        distance_m: float,
        now_s: float,
        radius_m: float,
    ) -> Goal:
        """The goal after a decision chose the viewpoint at `xy_m`, `distance_m` from the robot, at
        `now_s`: `goal` itself where that is within `radius_m` (the blacklist radius), else a new
        one with its clock."""
        if goal is not None and math.dist(goal.xy_m, xy_m) <= radius_m:
            return goal
        if not self.keep_returned:
            return Goal(xy_m, distance_m, now_s)
        if goal is not None:
            self.left.append(goal)
        for k, old in enumerate(self.left):
            if math.dist(old.xy_m, xy_m) <= radius_m:
                del self.left[k]
                return Goal(xy_m, distance_m, old.progress_s)
        return Goal(xy_m, distance_m, now_s)

    def after_decision(self, gained_m2: float) -> None:
        """The map grew by `gained_m2` in the last decision period: goals left before real growth
        start afresh."""
        if gained_m2 > PROGRESS_AREA_M2:
            self.forget()

    def forget(self) -> None:
        """Every goal left starts afresh (the blacklist was cleared: they are all tried again)."""
        self.left.clear()


class Explorer:
    """Decides, drives, replans, blacklists and recovers on `grid` with `robot`.

    `deadline_s` bounds every drive (a simulated episode's budget; a robot can leave it at inf).
    """

    def __init__(
        self,
        grid: OccupancyGrid,
        robot: Robot,
        config: ExplorerConfig,
        deadline_s: float = math.inf,
    ) -> None:
        self.grid = grid
        self.robot = robot
        self.config = config
        self.deadline_s = deadline_s
        self.follower = PathFollower(config.navigation)
        self.blacklist: list[tuple[float, float]] = []
        self.clocks = GoalClocks(config.keep_returned_goal_clocks)
        self.path_xy_m = np.zeros((0, 2))
        self.trajectory: list[tuple[float, float, float]] = [robot.pose]
        self.goal: Goal | None = None
        self.viewpoint: Viewpoint | None = None
        """the last chosen viewpoint"""
        self._target: tuple[tuple[int, int], float] | None = None
        """the cell being driven to and the heading to face there (replanning keeps them)"""
        self.recovering = False
        """planning with `navigation.recovery_margin_m` (a narrow doorway)"""
        self.decision: DecisionState = DecisionState(None, [], [])

    # --- the loop --------------------------------------------------------------------------
    def start(self) -> None:
        """The first decision, turning on the spot until viewpoints appear."""
        self.decide(spin_if_empty=True)

    def go_to(self, index: int) -> None:
        """Drive towards viewpoint `index` of the current decision for one decision period, then
        decide again."""
        explored_before = self.grid.explored_m2
        self._follow(self.decision.viewpoints[index])
        self._drive(self.config.decision_period_s)
        self._check_progress(explored_before)
        self.decide(spin_if_empty=False)

    def drive_to(self, xy_m: tuple[float, float], heading_rad: float, seconds: float) -> bool:
        """Nav2's part, for a robot whose goals come from elsewhere (`l2e serve` over ROS 2): plan
        from the robot to the cell at `xy_m` on the current map (with the usual margin, else the
        recovery margin), follow the path for `seconds` (replanning and guarding as `go_to` does)
        and face `heading_rad` there. A goal where the robot stands turns it on the spot. False,
        standing still for `seconds`, when the goal cannot be reached."""
        config, navigation = self.config, self.config.navigation
        x, y, _ = self.robot.pose
        goal_ij = self.grid.xy_to_ij(*xy_m)
        path = None
        for margin_m in (navigation.inflation_margin_m, navigation.recovery_margin_m):
            self.grid.inflation_radius_m = config.robot_radius_m + margin_m
            field = compute_distance_field(self.grid, (x, y), navigation.proximity_weight)
            path = extract_path(field, goal_ij) if field is not None else None
            if path is not None:
                break
        if path is not None:
            self._target = (goal_ij, heading_rad)
            self._set_path(path, heading_rad)
            self._drive(seconds)
        elif math.dist((x, y), xy_m) <= navigation.goal_tolerance_m:
            # a turn on the spot where no path starts (the robot stands inside the margin)
            self.follower.set_path(np.array([xy_m]), heading_rad)
            self._drive(seconds, check_path=False)
        else:
            self.stand(seconds)
            return False
        self.robot.drive(0.0, 0.0)
        return True

    def stand(self, seconds: float) -> None:
        """Stand still for `seconds` (bounded by the deadline), sensing as usual: a robot with no
        goal yet."""
        self.follower.set_path(np.zeros((0, 2)))
        self.robot.drive(0.0, 0.0)
        self._drive_open_loop(seconds)

    @property
    def goal_xy_m(self) -> tuple[float, float] | None:
        """where the last chosen viewpoint stands (None before the first decision)"""
        return self.viewpoint.xy_m if self.viewpoint is not None else None

    def decide(self, spin_if_empty: bool) -> None:
        self._update_decision()
        # A narrow sensor may leave frontiers without a viewpoint (at the start, or after a turn in
        # a tight spot): look around on the spot, up to one full turn, before giving up.
        full_turn_s = 2 * math.pi / self.config.max_angular_speed_radps
        spun_s = 0.0
        while (
            not self.decision.viewpoints
            and (spin_if_empty or self.decision.frontiers)
            and spun_s < full_turn_s
            and self.robot.time_s < self.deadline_s - TIME_EPSILON_S
        ):
            self.follower.set_path(np.zeros((0, 2)))
            self.robot.drive(0.0, self.config.max_angular_speed_radps)
            self._drive_open_loop(self.config.decision_period_s)
            spun_s += self.config.decision_period_s
            self._update_decision()
        if not self.decision.viewpoints and self.decision.frontiers and not self.recovering:
            self._recover()
        if not self.decision.viewpoints and self.decision.frontiers and self.blacklist:
            # every goal left was blacklisted: try them again rather than stop with frontiers left
            # (the map has grown since, and stopping early can only lose area)
            self.blacklist.clear()
            self.clocks.forget()
            self._update_decision()
            if not self.decision.viewpoints and not self.recovering:
                self._recover()
        if not self.decision.viewpoints and self.decision.frontiers:
            self._retrace()
        if not self.decision.viewpoints and self.decision.frontiers:
            self._search_wider()
        self.robot.drive(0.0, 0.0)

    # --- driving ---------------------------------------------------------------------------
    def _drive(
        self,
        seconds: float,
        check_path: bool = True,
        careful: bool = False,
        guard_margin_m: float = CLOSE_MARGIN_M,
    ) -> None:
        """Follow the path for `seconds`, the driving guard at `guard_margin_m`; `careful` from
        the start instead of only where the guard would stop the robot."""
        config = self.config
        end = min(self.robot.time_s + seconds, self.deadline_s)
        while self.robot.time_s < end - TIME_EPSILON_S:
            pose = self.robot.pose
            v, w = self.follower.command(
                pose, config.max_speed_mps, config.max_angular_speed_radps, careful=careful
            )
            if v > 0 and self._closes_in(pose, v, w, guard_margin_m):
                if not careful:
                    v, w = self.follower.command(
                        pose, config.max_speed_mps, config.max_angular_speed_radps, careful=True
                    )
                if v > 0 and self._closes_in(pose, v, w, guard_margin_m):
                    v = 0.0
            self.robot.drive(v, w)
            self.robot.advance(config.control_period_s)
            self.trajectory.append(self.robot.pose)
            if check_path and self._path_ahead_blocked():
                self._replan()

    def _retrace(self) -> None:
        """No viewpoint is reachable, even at the recovery margin, and frontiers remain. Where no
        path reaches part of the robot's own trail either, the way in has closed behind it: drive
        back along the trail, up to `navigation.retrace_m`, deciding again after each decision
        period, until a decision finds viewpoints (or the trail, the budget or the robot's
        progress ends)."""
        limit_m = self.config.navigation.retrace_m
        if limit_m <= 0:
            return
        trail = trail_back(np.array([pose[:2] for pose in self.trajectory]), limit_m)
        if len(trail) < 2 or not self._shut_off(trail):
            return
        self.follower.set_path(trail)
        while not self.follower.done and self.robot.time_s < self.deadline_s - TIME_EPSILON_S:
            start = self.robot.pose
            # careful: the next trail point, turning on the spot first, so the robot keeps to where
            # it has been instead of cutting the inside of a bend. The trail fitted the robot, but
            # the map's obstacle cells can lie up to half a cell nearer than the surfaces they
            # stand for: the guard allows that much
            self._drive(
                self.config.decision_period_s,
                check_path=False,
                careful=True,
                guard_margin_m=-0.5 * self.grid.cell_size_m,
            )
            self._update_decision()
            if not self.decision.viewpoints:
                self._recover()
            if self.decision.viewpoints or not self.decision.frontiers:
                break
            moved_m = math.dist(start[:2], self.robot.pose[:2])
            turned_rad = abs(math.remainder(self.robot.pose[2] - start[2], math.tau))
            if moved_m < RETRACE_PROGRESS_M and turned_rad < RETRACE_PROGRESS_RAD:
                break
        self.follower.set_path(np.zeros((0, 2)))

    def _shut_off(self, trail: np.ndarray) -> bool:
        """Does no path reach some point of `trail`, even at the recovery margin? Only then can
        retracing open a way the planner does not have already; otherwise the frontiers left are
        out of reach, not shut off behind the robot."""
        navigation, grid = self.config.navigation, self.grid
        inflation_radius_m = grid.inflation_radius_m
        grid.inflation_radius_m = self.config.robot_radius_m + navigation.recovery_margin_m
        field = compute_distance_field(grid, self.robot.pose[:2], navigation.proximity_weight)
        grid.inflation_radius_m = inflation_radius_m
        if field is None:
            return True
        ij = ((trail - grid.origin_xy_m) // grid.cell_size_m).astype(int)[:, ::-1]
        return bool(not np.isfinite(field.distance_m[ij[:, 0], ij[:, 1]]).all())

    def _drive_open_loop(self, seconds: float) -> None:
        """Keep the current command for `seconds` (bounded by the deadline), sensing as usual."""
        end = min(self.robot.time_s + seconds, self.deadline_s)
        while self.robot.time_s < end - TIME_EPSILON_S:
            self.robot.advance(self.config.control_period_s)
            self.trajectory.append(self.robot.pose)

    def _closes_in(self, pose, v: float, w: float, margin_m: float = CLOSE_MARGIN_M) -> bool:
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
        return bool(then < self.config.robot_radius_m + margin_m and then < now)

    def _path_ahead_blocked(self) -> bool:
        """An obstacle seen since the last decision may now lie on the path just ahead."""
        ahead = self.follower.upcoming(PATH_CHECK_AHEAD_M)
        if len(ahead) == 0:
            return False
        grid = self.grid
        ij = ((ahead - grid.origin_xy_m) // grid.cell_size_m).astype(int)[:, ::-1]
        return bool(grid.blocked_at(ij).any())

    # --- goals and paths -------------------------------------------------------------------
    def _follow(self, viewpoint: Viewpoint) -> None:
        path = extract_path(self.decision.field, viewpoint.ij)
        assert path is not None, "viewpoints are reachable by construction"
        self._target = (viewpoint.ij, viewpoint.heading_to_frontier_rad)
        self._set_path(path, viewpoint.heading_to_frontier_rad)
        self.viewpoint = viewpoint
        # a new goal restarts the stuck clock (or resumes its own, GoalClocks)
        self.goal = self.clocks.choose(
            self.goal,
            viewpoint.xy_m,
            viewpoint.distance_m,
            self.robot.time_s,
            self.config.viewpoints.blacklist_radius_m,
        )

    def _replan(self) -> None:
        """Plan again to the same target on the updated map; stop if it cannot be reached."""
        target_ij, heading_rad = self._target
        field = compute_distance_field(
            self.grid, self.robot.pose[:2], self.config.navigation.proximity_weight
        )
        path = (
            extract_path(field, target_ij)
            if field is not None and self.grid.navigable()[target_ij]
            else None
        )
        if path is None:
            self.follower.set_path(np.zeros((0, 2)))
            self.robot.drive(0.0, 0.0)
            return
        self._set_path(path, heading_rad)

    def _set_path(self, path_ij, heading_rad: float) -> None:
        self.path_xy_m = np.array([self.grid.ij_to_xy(i, j) for i, j in path_ij])
        grid, (x, y, _) = self.grid, self.robot.pose
        inside_margin = bool(grid.blocked_at(np.array([grid.xy_to_ij(x, y)]))[0])
        self.follower.set_path(self.path_xy_m, heading_rad, inside_margin)

    def _check_progress(self, explored_before: float) -> None:
        """explore_lite's rule: blacklist a goal that brought no progress for stuck_timeout_s."""
        goal = self.goal
        gained = self.grid.explored_m2 - explored_before
        self.clocks.after_decision(gained)
        xy_m = self.robot.pose[:2]
        remaining_m = self.follower.remaining_m(xy_m) if self.config.progress_along_path else None
        self.goal = goal.after(
            xy_m, gained, self.robot.time_s, self.config.stuck_timeout_s, remaining_m
        )
        if self.goal is None:
            self.blacklist.append(goal.xy_m)

    # --- decisions -------------------------------------------------------------------------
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
                self.config.robot_radius_m + navigation.inflation_margin_m
            )

    def _search_wider(self) -> None:
        """The last resort before the episode ends with frontiers left: look for their viewpoints
        out to `viewpoints.last_resort_radius_m`, at the usual margin, then at the recovery one
        (which the map then keeps, as while recovering)."""
        viewpoints, navigation = self.config.viewpoints, self.config.navigation
        if viewpoints.last_resort_radius_m <= viewpoints.max_search_radius_m:
            return
        wider = replace(viewpoints, max_search_radius_m=viewpoints.last_resort_radius_m)
        for margin_m in (navigation.inflation_margin_m, navigation.recovery_margin_m):
            decision = self._decision_with_margin(margin_m, wider)
            if decision.viewpoints:
                self.decision = decision
                self.recovering = margin_m < navigation.inflation_margin_m
                return
        self.grid.inflation_radius_m = self.config.robot_radius_m + navigation.inflation_margin_m

    def _decision_with_margin(
        self, margin_m: float, viewpoints: ViewpointConfig | None = None
    ) -> DecisionState:
        """Inflate the map by the robot radius plus `margin_m` (it stays so) and decide on it."""
        self.grid.inflation_radius_m = self.config.robot_radius_m + margin_m
        return make_decision_state(
            self.grid,
            self.robot.pose[:2],
            viewpoints or self.config.viewpoints,
            self.blacklist,
            self.config.navigation.proximity_weight,
        )
