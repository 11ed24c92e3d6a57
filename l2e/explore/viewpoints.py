"""Viewpoint search (Sec. II-A): a BFS from a frontier's midpoint to a safe cell that sees it.

Pure functions over grid arrays; `frontiers.py` calls `find_viewpoint` as each frontier is closed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from l2e.explore.grid import OCCUPIED, UNKNOWN


@dataclass(frozen=True)
class ViewpointConfig:
    """How frontiers become candidate viewpoints."""

    min_frontier_cells: int = 6
    """smaller frontier clusters are ignored (6 cells = 0.3 m at 0.05 m cells)"""
    min_frontier_distance_m: float = 0.5
    """a viewpoint keeps at least this far from its frontier's midpoint, so it looks at it from afar"""
    max_search_radius_m: float = 2.5
    """the BFS gives up beyond this distance from the midpoint (the frontier gets no viewpoint)"""
    max_viewpoints: int = 32
    """K_max: the action space size. The nearest K_max are kept; 32 exceeds the viewpoints seen in
    the built-in homes at almost every decision (see docs/exploration.md), so truncation is rare"""
    blacklist_radius_m: float = 0.3
    """a viewpoint this close to a blacklisted goal is dropped (explore_lite's blacklist)"""
    diagonal_fallback: bool = True
    """where the search to the 4 neighbours finds no viewpoint, search again to all 8
    (find_viewpoint): a frontier on a diagonal ray of free cells (a beam seen through a doorway)
    then gets a viewpoint, where without it a last such frontier ended the episode with the home
    beyond the door unexplored. On by default since 2026-12-24: measured on every planner, it moves
    no mean beyond its noise on the built-in homes and the held-out plans and removes the large
    suite's early ends of that kind (docs/exploration.md); false plays earlier episodes again"""
    last_resort_radius_m: float = 0.0
    """where every other fallback (the recovery margin, the cleared blacklist, the retrace) leaves
    frontiers but no viewpoint, and the episode would end there, search again out to this radius
    from each frontier's midpoint (Explorer.decide): a long ray seen through a doorway can have
    its midpoint further than `max_search_radius_m` from any free cell that sees it, and ended
    large-suite episodes at a quarter of the home. Only a decision that would have ended the
    episode looks further, so no other episode changes. 0 (or not above max_search_radius_m): off"""

    def __post_init__(self) -> None:
        if self.min_frontier_cells < 1:
            raise ValueError(f"min_frontier_cells must be >= 1, got {self.min_frontier_cells}")
        if self.max_viewpoints < 1:
            raise ValueError(f"max_viewpoints must be >= 1, got {self.max_viewpoints}")
        if not 0 <= self.last_resort_radius_m <= 100:
            raise ValueError(
                f"last_resort_radius_m must lie in [0, 100] m, got {self.last_resort_radius_m}"
            )


@dataclass(frozen=True)
class Viewpoint:
    """A candidate goal: I(v) = `frontier_size` cells, D(v) = `distance_m` along the path."""

    ij: tuple[int, int]
    xy_m: tuple[float, float]
    frontier_size: int
    distance_m: float
    midpoint_ij: tuple[int, int]
    midpoint_xy_m: tuple[float, float]
    frontier_cells: np.ndarray
    """(n, 2) int array of the frontier's cells"""
    cell_size_m: float
    """of the grid it was found on: I(v) in metres is frontier_size x cell_size_m"""

    @property
    def heading_to_frontier_rad(self) -> float:
        return math.atan2(
            self.midpoint_xy_m[1] - self.xy_m[1], self.midpoint_xy_m[0] - self.xy_m[0]
        )


@numba.njit(cache=True)
def line_of_sight(data, i0, j0, i1, j1):
    """True when no occupied cell lies on the Bresenham line between the two cells."""
    di, dj = abs(i1 - i0), abs(j1 - j0)
    si = 1 if i1 > i0 else -1
    sj = 1 if j1 > j0 else -1
    error = dj - di
    i, j = i0, j0
    while True:
        if data[i, j] == OCCUPIED:
            return False
        if i == i1 and j == j1:
            return True
        e2 = 2 * error
        if e2 > -di:
            error -= di
            j += sj
        if e2 < dj:
            error += dj
            i += si


@numba.njit(cache=True)
def find_viewpoint(
    data,
    navigable,
    reachable,
    mi,
    mj,
    min_distance_cells,
    max_radius_cells,
    seen,
    stamp,
    queue_i,
    queue_j,
    diagonal_fallback=False,
):
    """BFS over known non-occupied cells from the midpoint (mi, mj) until a cell that is navigable,
    reachable from the robot, at least `min_distance_cells` from the midpoint and in line of sight
    of it. `seen`/`stamp` avoid clearing a visited array per search, and the caller's queues
    avoid an allocation per frontier. Returns (i, j) or (-1, -1).

    The search steps to the 4 neighbours. With `diagonal_fallback`, where that finds nothing, it
    searches again to all 8 (visited marks: -stamp): a frontier on a thin ray of free cells (a beam
    seen through a doorway, traced as a diagonal line) is connected only diagonally, and a
    4-connected search from its midpoint never leaves it. Such a frontier got no viewpoint, and
    where it was the last one the episode ended with the home beyond the door unexplored
    (docs/exploration.md)."""
    rows, cols = data.shape
    min_d2 = min_distance_cells * min_distance_cells
    max_d2 = max_radius_cells * max_radius_cells
    for diagonal in range(2 if diagonal_fallback else 1):
        mark = -stamp if diagonal else stamp
        steps = 8 if diagonal else 4
        head, tail = 0, 1
        queue_i[0], queue_j[0] = mi, mj
        seen[mi, mj] = mark
        while head < tail:
            i, j = queue_i[head], queue_j[head]
            head += 1
            d2 = (i - mi) ** 2 + (j - mj) ** 2
            if d2 >= min_d2 and navigable[i, j] and reachable[i, j]:
                if line_of_sight(data, i, j, mi, mj):
                    return i, j
            for n in range(steps):
                a = i + NEIGHBOUR_DI[n]
                b = j + NEIGHBOUR_DJ[n]
                if a < 0 or b < 0 or a >= rows or b >= cols or seen[a, b] == mark:
                    continue
                if data[a, b] == UNKNOWN or data[a, b] == OCCUPIED:
                    continue
                if (a - mi) ** 2 + (b - mj) ** 2 > max_d2:
                    continue
                seen[a, b] = mark
                queue_i[tail], queue_j[tail] = a, b
                tail += 1
    return -1, -1


NEIGHBOUR_DI = np.array([1, -1, 0, 0, 1, 1, -1, -1], np.int64)
NEIGHBOUR_DJ = np.array([0, 0, 1, -1, 1, -1, 1, -1], np.int64)
"""the search's steps: the 4 neighbours (down, up, right, left, the order of the 4-connected
search before the fallback), then the 4 diagonals"""
