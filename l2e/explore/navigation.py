"""Navigation: one Dijkstra pass from the robot gives the distance to every cell; paths; a follower.

The paper's D(v) is an A* path length; one pass from the robot gives it for all viewpoints at once.
Step costs grow near obstacles (as a ROS inflated costmap does) so paths keep off walls; the
returned distance is the geometric length of the chosen path, in metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from l2e.explore.grid import OccupancyGrid

NO_PARENT = -1


@dataclass(frozen=True)
class NavigationConfig:
    """Costmap and path-follower settings."""

    inflation_margin_m: float = 0.08
    """clearance beyond the robot radius that a path keeps from every known obstacle (map distances
    run between cell centres and overstate a wall's clearance by up to about 3 cm; 5 cm let a robot
    that a newly seen wall had squeezed graze it)"""
    recovery_margin_m: float = 0.05
    """the clearance planned with when the usual margin leaves frontiers but no reachable viewpoint:
    a doorway narrower than twice the inflation radius (0.5 m), entered while one jamb was still
    unseen, otherwise traps the robot in the room behind it. Still above the driving guard's
    margin (0.03 m); set it to `inflation_margin_m` to turn recovery off"""
    traversed_margin_m: float = 0.05
    """the clearance kept on cells the robot's centre has already passed: it fitted there, so a
    door jamb seen after the robot went through does not close the way back. Set it to
    `inflation_margin_m` to plan with the usual margin everywhere"""
    retrace_m: float = 20.0
    """how far back along its own trail the robot may drive when frontiers remain, no viewpoint is
    reachable even at the recovery margin, and no path reaches part of the trail (0: never; the
    episode ends there). The trail is where the robot's centre has been, so it fits; a passage the
    map has since closed (a table leg seen only after the robot passed it) then opens the way out
    of the pocket behind it. 20 m bounds what a retrace that finds nothing costs (about 90 s)"""
    proximity_weight: float = 2.0
    """extra step cost next to an obstacle, decaying to 0 at the grid's soft radius"""
    lookahead_m: float = 0.25
    goal_tolerance_m: float = 0.1
    heading_gain: float = 2.5
    turn_in_place_rad: float = 0.35
    """rotate on the spot when the path turns more than this"""

    def __post_init__(self) -> None:
        if not 0 <= self.recovery_margin_m <= self.inflation_margin_m:
            raise ValueError(
                f"recovery_margin_m must lie in [0, inflation_margin_m = {self.inflation_margin_m}],"
                f" got {self.recovery_margin_m}"
            )
        if not 0 <= self.retrace_m < 1e4:
            raise ValueError(f"retrace_m must lie in [0, 1e4), got {self.retrace_m}")
        if not 0 <= self.traversed_margin_m <= self.inflation_margin_m:
            raise ValueError(
                f"traversed_margin_m must lie in [0, inflation_margin_m = {self.inflation_margin_m}],"
                f" got {self.traversed_margin_m}"
            )


@dataclass
class DistanceField:
    """Distances (m, inf where unreachable) and parents of one Dijkstra pass from `source_ij`."""

    distance_m: np.ndarray
    parent: np.ndarray
    source_ij: tuple[int, int]
    cell_size_m: float = 0.05
    navigable: np.ndarray | None = None
    """the cells the pass could enter (the tour planner measures between viewpoints on them)"""

    def distance_to(self, i: int, j: int) -> float:
        return float(self.distance_m[i, j])


def compute_distance_field(
    grid: OccupancyGrid, robot_xy_m: tuple[float, float], proximity_weight: float = 2.0
) -> DistanceField | None:
    """Dijkstra over navigable cells from the robot's cell; None when no navigable cell is near."""
    navigable = grid.navigable()
    source = _nearest_navigable(navigable, grid.xy_to_ij(*robot_xy_m), radius_cells=8)
    if source is None:
        return None
    soft = grid.soft_radius_m - grid.inflation_radius_m
    penalty = proximity_weight * np.clip(
        (grid.soft_radius_m - grid.obstacle_distance_m) / max(soft, 1e-6), 0.0, 1.0
    )
    distance, parent = _dijkstra(navigable, penalty.astype(np.float64), source[0], source[1])
    return DistanceField(distance * grid.cell_size_m, parent, source, grid.cell_size_m, navigable)


def _nearest_navigable(navigable: np.ndarray, ij: tuple[int, int], radius_cells: int):
    """Use descending search in case the robot stands on a non-navigable (inflated) cell."""
    i, j = ij
    rows, cols = navigable.shape
    if 0 <= i < rows and 0 <= j < cols and navigable[i, j]:
        return (i, j)
    best, best_d2 = None, None
    for di in range(-radius_cells, radius_cells + 1):
        for dj in range(-radius_cells, radius_cells + 1):
            a, b = i + di, j + dj
            if 0 <= a < rows and 0 <= b < cols and navigable[a, b]:
                d2 = di * di + dj * dj
                if best_d2 is None or d2 < best_d2:
                    best, best_d2 = (a, b), d2
    return best


@numba.njit(cache=True)
def _dijkstra(navigable, penalty, si, sj):
    """8-connected Dijkstra with an indexed binary heap (decrease-key, no duplicate entries).

    The heap keeps each entry's cost beside its cell (`key[p]` is `cost[heap[p]]`), so a sift
    compares neighbouring slots instead of reading costs scattered over the map: 1.4x faster for
    the same comparisons in the same order, hence the same parents where costs tie (the robot
    drives those paths; tests/explore/test_navigation.py records them)."""
    rows, cols = navigable.shape
    size = rows * cols
    cost = np.full(size, np.inf)
    length = np.full(size, np.inf)
    parent = np.full(size, NO_PARENT, dtype=np.int64)
    heap = np.empty(size, dtype=np.int64)  # cell indices ordered by cost
    key = np.empty(size, dtype=np.float64)  # the cost of each heap entry
    where = np.full(size, -1, dtype=np.int64)  # position of a cell in the heap, -1 when not in it
    cell_navigable = navigable.ravel()
    cell_penalty = penalty.ravel()
    source = si * cols + sj
    cost[source] = 0.0
    length[source] = 0.0
    heap[0] = source
    key[0] = 0.0
    where[source] = 0
    count = 1
    di = (-1, -1, -1, 0, 0, 1, 1, 1)
    dj = (-1, 0, 1, -1, 1, -1, 0, 1)
    while count > 0:
        index = heap[0]
        where[index] = -2  # settled
        count -= 1
        if count > 0:
            _sift_down(heap, key, where, heap[count], key[count], count)
        i = index // cols
        j = index - i * cols
        for n in range(8):
            a, b = i + di[n], j + dj[n]
            if a < 0 or b < 0 or a >= rows or b >= cols:
                continue
            neighbour = a * cols + b
            if not cell_navigable[neighbour] or where[neighbour] == -2:
                continue
            step = 1.4142135623730951 if di[n] != 0 and dj[n] != 0 else 1.0
            new_cost = cost[index] + step * (1.0 + cell_penalty[neighbour])
            if new_cost < cost[neighbour]:
                cost[neighbour] = new_cost
                length[neighbour] = length[index] + step
                parent[neighbour] = index
                position = where[neighbour]
                if position == -1:
                    position = count
                    count += 1
                _sift_up(heap, key, where, neighbour, new_cost, position)
    return length.reshape(rows, cols), parent.reshape(rows, cols)


@numba.njit(cache=True, inline="always")
def _sift_up(heap, key, where, item, item_key, position):
    """Place `item` (cost `item_key`) at `position` or above it, moving costlier parents down."""
    while position > 0:
        up = (position - 1) >> 1
        if key[up] <= item_key:
            break
        heap[position] = heap[up]
        key[position] = key[up]
        where[heap[position]] = position
        position = up
    heap[position] = item
    key[position] = item_key
    where[item] = position


@numba.njit(cache=True, inline="always")
def _sift_down(heap, key, where, item, item_key, count):
    """Place `item` (cost `item_key`) from the root down, moving cheaper children up."""
    position = 0
    while True:
        child = 2 * position + 1
        if child >= count:
            break
        if child + 1 < count and key[child + 1] < key[child]:
            child += 1
        if key[child] >= item_key:
            break
        heap[position] = heap[child]
        key[position] = key[child]
        where[heap[position]] = position
        position = child
    heap[position] = item
    key[position] = item_key
    where[item] = position


def extract_path(field: DistanceField, goal_ij: tuple[int, int]) -> list[tuple[int, int]] | None:
    """Cells from the robot to `goal_ij` along the parents; None when the goal is unreachable."""
    i, j = goal_ij
    rows, cols = field.parent.shape
    if not (0 <= i < rows and 0 <= j < cols) or not math.isfinite(field.distance_m[i, j]):
        return None
    path = [(i, j)]
    while (i, j) != field.source_ij:
        index = int(field.parent[i, j])
        i, j = divmod(index, cols)
        path.append((i, j))
    path.reverse()
    return path


class PathFollower:
    """Pure pursuit along a path of world points, then a turn to face `final_heading_rad`.

    follower.set_path(points_xy_m, final_heading_rad)
    v_mps, w_radps = follower.command(pose, max_speed_mps, max_angular_speed_radps)
    """

    def __init__(self, config: NavigationConfig) -> None:
        self.config = config
        self.points: np.ndarray = np.zeros((0, 2))
        self.final_heading_rad: float | None = None
        self._cursor = 0
        self._approaching = False

    def set_path(
        self,
        points_xy_m: np.ndarray,
        final_heading_rad: float | None = None,
        approach_first: bool = False,
    ) -> None:
        """`approach_first`: the robot stands closer to an obstacle than a path may go, and the
        path starts at the nearest cell that is clear: drive to that first point before looking
        ahead, since a chord to a later point can cut through the obstacle's margin."""
        self.points = np.asarray(points_xy_m, dtype=np.float64).reshape(-1, 2)
        self.final_heading_rad = final_heading_rad
        self._cursor = 0
        self._approaching = approach_first and len(self.points) > 1

    @property
    def done(self) -> bool:
        return len(self.points) == 0

    def remaining_m(self, xy_m: tuple[float, float]) -> float | None:
        """The way left to the goal along the path from `xy_m`: to the path point the robot last
        came closest to, then along the path. None once the path is done (or there is none)."""
        ahead = self.points[self._cursor :]
        if len(ahead) == 0:
            return None
        along = float(np.hypot(*np.diff(ahead, axis=0).T).sum()) if len(ahead) > 1 else 0.0
        return math.hypot(ahead[0][0] - xy_m[0], ahead[0][1] - xy_m[1]) + along

    def upcoming(self, distance_m: float = 1.0) -> np.ndarray:
        """The path points from the robot's position to `distance_m` ahead (for safety checks)."""
        ahead = self.points[self._cursor :]
        if len(ahead) < 2:
            return ahead
        steps = np.hypot(*np.diff(ahead, axis=0).T).cumsum()
        return ahead[: int(np.searchsorted(steps, distance_m)) + 2]

    def command(
        self, pose, max_speed_mps: float, max_angular_speed_radps: float, careful: bool = False
    ):
        """(v, w) toward the lookahead point; (0, 0) once the goal and heading are reached.

        `careful` (the robot is about to come closer to an obstacle than its radius plus a little):
        aim at the next path point and turn on the spot first, so the robot follows the path
        itself, not a pure-pursuit arc that cuts the inside of a bend."""
        c = self.config
        x, y, heading = pose
        if len(self.points) == 0:
            return 0.0, 0.0
        goal = self.points[-1]
        to_goal = math.hypot(goal[0] - x, goal[1] - y)
        if to_goal <= c.goal_tolerance_m:
            if self.final_heading_rad is None:
                self.points = np.zeros((0, 2))
                return 0.0, 0.0
            error = _wrap(self.final_heading_rad - heading)
            if abs(error) < 0.15:
                self.points = np.zeros((0, 2))
                return 0.0, 0.0
            return 0.0, float(
                np.clip(c.heading_gain * error, -max_angular_speed_radps, max_angular_speed_radps)
            )
        if self._approaching and math.hypot(*(self.points[0] - (x, y))) <= APPROACHED_M:
            self._approaching = False
        turn_in_place_rad = CAREFUL_TURN_RAD if careful else c.turn_in_place_rad
        if self._approaching:
            target = self.points[0]
        else:
            # advance the cursor to the closest point, then look ahead along the path (careful:
            # the next point only)
            remaining = self.points[self._cursor :]
            self._cursor += int(np.argmin(np.hypot(remaining[:, 0] - x, remaining[:, 1] - y)))
            target = goal
            if careful:
                target = self.points[min(self._cursor + 1, len(self.points) - 1)]
            else:
                for point in self.points[self._cursor :]:
                    if math.hypot(point[0] - x, point[1] - y) >= c.lookahead_m:
                        target = point
                        break
        alpha = _wrap(math.atan2(target[1] - y, target[0] - x) - heading)
        if abs(alpha) > turn_in_place_rad:
            w = float(
                np.clip(c.heading_gain * alpha, -max_angular_speed_radps, max_angular_speed_radps)
            )
            return 0.0, w
        # pure pursuit: drive the arc through the lookahead point; slow down where the arc is
        # tighter than the turn rate allows, so the robot never cuts a corner
        distance = max(math.hypot(target[0] - x, target[1] - y), 1e-6)
        curvature = 2.0 * math.sin(alpha) / distance
        v = min(max_speed_mps, math.sqrt(2.0 * 0.5 * to_goal) + 0.03)  # brake toward the goal
        if abs(curvature) * v > max_angular_speed_radps:
            v = max_angular_speed_radps / abs(curvature)
        return v, v * curvature


CAREFUL_TURN_RAD = 0.15
"""in careful mode, rotate on the spot when the next path point is off by more than this"""
APPROACHED_M = 0.03
"""close enough to a path's first point to start looking ahead (less than a cell)"""


def _wrap(angle_rad: float) -> float:
    return (angle_rad + math.pi) % (2 * math.pi) - math.pi
