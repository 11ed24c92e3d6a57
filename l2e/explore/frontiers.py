"""Wavefront frontier detection (Keidar & Kaminka's WFD) with viewpoints computed on discovery.

A frontier cell is a known-free cell with an unknown 4-neighbour. The outer BFS runs over known-free
cells from the robot; each frontier cell it meets starts an inner 8-connected BFS that gathers the
cluster and its running centroid; the cluster's viewpoint is searched at once (Sec. II-A).

numba's on-disk cache of `_wavefront` holds `find_viewpoint` compiled into it and is keyed on this
file alone: a change to viewpoints.py's search must come with a change here (or a cleared
__pycache__), or a warm cache keeps running the old search (it did once, in testing).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from l2e.explore.grid import FREE, UNKNOWN, OccupancyGrid
from l2e.explore.viewpoints import ViewpointConfig, find_viewpoint


@dataclass(frozen=True)
class Frontier:
    """One cluster: its cells in discovery order, its midpoint, and its viewpoint cell (or None)."""

    cells: list[tuple[int, int]]
    midpoint_ij: tuple[int, int]
    viewpoint_ij: tuple[int, int] | None


def find_frontiers(
    grid: OccupancyGrid,
    robot_ij: tuple[int, int],
    config: ViewpointConfig | None = None,
    reachable: np.ndarray | None = None,
    with_viewpoints: bool = True,
    navigable: np.ndarray | None = None,
) -> list[Frontier]:
    """Frontiers reachable over known-free space from `robot_ij`, in discovery order.

    `reachable` marks cells the robot can drive to (finite navigation distance); by default every
    navigable cell counts. `navigable` is `grid.navigable()` when the caller has it already (the
    decision's distance field does), computed here otherwise.
    """
    config = config or ViewpointConfig()
    c = grid.cell_size_m
    navigable = grid.navigable() if navigable is None else navigable
    if reachable is None:
        reachable = navigable
    cells, starts, midpoints, viewpoints = _wavefront(
        grid.data,
        navigable,
        reachable,
        robot_ij[0],
        robot_ij[1],
        config.min_frontier_cells,
        config.min_frontier_distance_m / c,
        config.max_search_radius_m / c,
        with_viewpoints,
        config.diagonal_fallback,
    )
    frontiers = []
    for k in range(len(midpoints)):
        members = [tuple(cell) for cell in cells[starts[k] : starts[k + 1]].tolist()]
        vi, vj = viewpoints[k]
        frontiers.append(
            Frontier(
                members,
                (int(midpoints[k, 0]), int(midpoints[k, 1])),
                None if vi < 0 else (int(vi), int(vj)),
            )
        )
    return frontiers


@numba.njit(cache=True)
def _is_frontier(data, i, j):
    rows, cols = data.shape
    if data[i, j] != FREE:
        return False
    return (
        (i > 0 and data[i - 1, j] == UNKNOWN)
        or (i < rows - 1 and data[i + 1, j] == UNKNOWN)
        or (j > 0 and data[i, j - 1] == UNKNOWN)
        or (j < cols - 1 and data[i, j + 1] == UNKNOWN)
    )


@numba.njit(cache=True)
def _wavefront(
    data,
    navigable,
    reachable,
    ri,
    rj,
    min_cells,
    min_dist,
    max_radius,
    with_viewpoints,
    diagonal_fallback,
):
    rows, cols = data.shape
    # 0 untouched, 1 map-open, 2 map-closed; frontier marks are separate
    map_state = np.zeros((rows, cols), dtype=np.uint8)
    frontier_state = np.zeros((rows, cols), dtype=np.uint8)
    seen = np.zeros((rows, cols), dtype=np.int32)
    search_i = np.empty(rows * cols, dtype=np.int64)
    search_j = np.empty(rows * cols, dtype=np.int64)
    map_queue = np.empty(rows * cols, dtype=np.int64)
    frontier_queue = np.empty(rows * cols, dtype=np.int64)
    out_cells = np.empty((rows * cols, 2), dtype=np.int64)
    out_count = 0
    starts = [0]
    midpoints = []
    viewpoints = []
    if ri < 0 or rj < 0 or ri >= rows or rj >= cols or data[ri, rj] != FREE:
        return (
            out_cells[:0],
            np.array(starts),
            np.zeros((0, 2), np.int64),
            np.zeros((0, 2), np.int64),
        )
    head, tail = 0, 1
    map_queue[0] = ri * cols + rj
    map_state[ri, rj] = 1
    while head < tail:
        index = map_queue[head]
        head += 1
        i, j = index // cols, index % cols
        if map_state[i, j] == 2:
            continue
        if _is_frontier(data, i, j) and frontier_state[i, j] == 0:
            # gather the cluster (8-connected) and its running centroid
            fh, ft = 0, 1
            frontier_queue[0] = index
            frontier_state[i, j] = 1
            first = out_count
            sum_i, sum_j = 0.0, 0.0
            while fh < ft:
                q = frontier_queue[fh]
                fh += 1
                qi, qj = q // cols, q % cols
                out_cells[out_count, 0], out_cells[out_count, 1] = qi, qj
                out_count += 1
                sum_i += qi
                sum_j += qj
                for a in range(qi - 1, qi + 2):
                    for b in range(qj - 1, qj + 2):
                        if a < 0 or b < 0 or a >= rows or b >= cols or frontier_state[a, b] != 0:
                            continue
                        if map_state[a, b] == 2 or not _is_frontier(data, a, b):
                            continue
                        frontier_state[a, b] = 1
                        frontier_queue[ft] = a * cols + b
                        ft += 1
            size = out_count - first
            for k in range(first, out_count):
                map_state[out_cells[k, 0], out_cells[k, 1]] = 2
            if size < min_cells:
                out_count = first
            else:
                # the midpoint is the cluster cell nearest the centroid
                ci, cj = sum_i / size, sum_j / size
                best, best_d2 = first, 1e18
                for k in range(first, out_count):
                    d2 = (out_cells[k, 0] - ci) ** 2 + (out_cells[k, 1] - cj) ** 2
                    if d2 < best_d2:
                        best, best_d2 = k, d2
                mi, mj = out_cells[best, 0], out_cells[best, 1]
                vi, vj = -1, -1
                if with_viewpoints:
                    vi, vj = find_viewpoint(
                        data,
                        navigable,
                        reachable,
                        mi,
                        mj,
                        min_dist,
                        max_radius,
                        seen,
                        len(midpoints) + 1,
                        search_i,
                        search_j,
                        diagonal_fallback,
                    )
                midpoints.append((mi, mj))
                viewpoints.append((vi, vj))
                starts.append(out_count)
        # expand the wavefront over known-free cells
        for n in range(4):
            a = i + (n == 0) - (n == 1)
            b = j + (n == 2) - (n == 3)
            if a < 0 or b < 0 or a >= rows or b >= cols:
                continue
            if map_state[a, b] == 0 and data[a, b] == FREE:
                map_state[a, b] = 1
                map_queue[tail] = a * cols + b
                tail += 1
        map_state[i, j] = 2
    mid = np.zeros((len(midpoints), 2), np.int64)
    vps = np.zeros((len(viewpoints), 2), np.int64)
    for k in range(len(midpoints)):
        mid[k, 0], mid[k, 1] = midpoints[k]
        vps[k, 0], vps[k, 1] = viewpoints[k]
    return out_cells[:out_count].copy(), np.array(starts), mid, vps
