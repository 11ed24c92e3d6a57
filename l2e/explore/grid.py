"""OccupancyGrid: the robot's map, updated from range scans at a known (ground-truth) pose.

Values follow ROS nav_msgs/OccupancyGrid: -1 unknown, 0 free, 100 occupied. Free never overwrites
occupied, so the map only gains knowledge and explored area never decreases. `obstacle_distance_m`
(distance to the nearest occupied cell, capped at `soft_radius_m`) is updated as obstacles appear,
so the inflated costmap costs nothing extra per decision.
"""

from __future__ import annotations

import math

import numba
import numpy as np

UNKNOWN, FREE, OCCUPIED = -1, 0, 100
UNKNOWN_CLEARANCE_CELLS = 3


class OccupancyGrid:
    """A fixed-extent grid; cell (i, j) has its lower-left corner at origin + (j, i) * cell_size_m.

    grid = OccupancyGrid((0, 0, 10, 8), cell_size_m=0.05, inflation_radius_m=0.22)
    grid.update(pose, ranges_m, hit, beam_angles_rad, max_range_m)
    grid.explored_m2, grid.navigable()
    """

    def __init__(
        self,
        bounds_m: tuple[float, float, float, float],
        cell_size_m: float = 0.05,
        inflation_radius_m: float = 0.22,
        soft_radius_m: float = 0.5,
        traversed_radius_m: float | None = None,
    ) -> None:
        if cell_size_m <= 0:
            raise ValueError(f"cell_size_m must be positive, got {cell_size_m}")
        if inflation_radius_m < 0:
            raise ValueError(f"inflation_radius_m must be >= 0, got {inflation_radius_m}")
        xmin, ymin, xmax, ymax = bounds_m
        self.cell_size_m = cell_size_m
        self.inflation_radius_m = inflation_radius_m
        self.traversed_radius_m = (
            inflation_radius_m if traversed_radius_m is None else traversed_radius_m
        )
        """the inflation on cells the robot's centre has passed (`mark_traversed`): it fitted there
        once, so a wall seen since (a door jamb) need not close the way back. Equal to
        `inflation_radius_m` (the default) it changes nothing"""
        self.origin_xy_m = (float(xmin), float(ymin))
        shape = (_cells(ymax - ymin, cell_size_m), _cells(xmax - xmin, cell_size_m))
        self.data = np.full(shape, UNKNOWN, dtype=np.int8)
        self.soft_radius_m = max(soft_radius_m, inflation_radius_m)
        self.obstacle_distance_m = np.full(shape, self.soft_radius_m, dtype=np.float32)
        self.traversed = np.zeros(shape, dtype=np.bool_)
        radius_cells = int(math.ceil(self.soft_radius_m / cell_size_m))
        di, dj = np.mgrid[-radius_cells : radius_cells + 1, -radius_cells : radius_cells + 1]
        offset_m = np.hypot(di, dj) * cell_size_m
        inside = offset_m <= self.soft_radius_m
        self._disk_offsets = np.stack([di[inside], dj[inside]], axis=1).astype(np.int64)
        self._disk_distance_m = offset_m[inside].astype(np.float32)
        self._known = np.zeros(1, dtype=np.int64)

    @property
    def shape(self) -> tuple[int, int]:
        return self.data.shape

    @property
    def explored_m2(self) -> float:
        """Known cells (free or occupied) times the cell area."""
        return float(self._known[0]) * self.cell_size_m**2

    def xy_to_ij(self, x_m: float, y_m: float) -> tuple[int, int]:
        c = self.cell_size_m
        return int((y_m - self.origin_xy_m[1]) // c), int((x_m - self.origin_xy_m[0]) // c)

    def ij_to_xy(self, i: float, j: float) -> tuple[float, float]:
        c = self.cell_size_m
        return self.origin_xy_m[0] + (j + 0.5) * c, self.origin_xy_m[1] + (i + 0.5) * c

    def contains(self, i: int, j: int) -> bool:
        return 0 <= i < self.data.shape[0] and 0 <= j < self.data.shape[1]

    def update(self, pose, ranges_m, hit, beam_angles_rad, max_range_m: float) -> None:
        """Trace each beam: cells along it become free, the hit cell occupied."""
        x, y, heading = pose
        _trace_beams(
            self.data,
            self.obstacle_distance_m,
            self._known,
            self._disk_offsets,
            self._disk_distance_m,
            (x - self.origin_xy_m[0]) / self.cell_size_m,
            (y - self.origin_xy_m[1]) / self.cell_size_m,
            np.asarray(beam_angles_rad, dtype=np.float64) + heading,
            np.asarray(ranges_m, dtype=np.float64) / self.cell_size_m,
            np.asarray(hit, dtype=np.bool_),
        )

    def mark_free_disk(self, x_m: float, y_m: float, radius_m: float) -> None:
        """The robot's own footprint is free space it knows about."""
        c = self.cell_size_m
        _mark_free_disk(
            self.data,
            self._known,
            (x_m - self.origin_xy_m[0]) / c,
            (y_m - self.origin_xy_m[1]) / c,
            radius_m / c,
        )

    def mark_traversed(self, x_m: float, y_m: float) -> None:
        """The robot's centre stands here: this cell and its eight neighbours keep only
        `traversed_radius_m` of inflation (the ring keeps a diagonal step 8-connected)."""
        i, j = self.xy_to_ij(x_m, y_m)
        rows, cols = self.data.shape
        self.traversed[max(i - 1, 0) : min(i + 2, rows), max(j - 1, 0) : min(j + 2, cols)] = True

    @property
    def _relaxed_radius_m(self) -> float:
        """the inflation on traversed cells (never more than the usual one)"""
        return min(self.traversed_radius_m, self.inflation_radius_m)

    def _blocked(self, distance: np.ndarray, traversed: np.ndarray) -> np.ndarray:
        passed = traversed & (distance > self._relaxed_radius_m)
        return (distance <= self.inflation_radius_m) & ~passed

    @property
    def blocked(self) -> np.ndarray:
        """Cells within the inflation radius of an obstacle (the traversed radius on traversed
        cells)."""
        return self._blocked(self.obstacle_distance_m, self.traversed)

    def blocked_at(self, ij: np.ndarray) -> np.ndarray:
        """`blocked` for an (n, 2) array of cells only (the path check runs every control step)."""
        i, j = ij[:, 0], ij[:, 1]
        return self._blocked(self.obstacle_distance_m[i, j], self.traversed[i, j])

    def set_cells(self, data: np.ndarray) -> None:
        """Replace the whole map (tests, ASCII pictures, a map loaded from disk)."""
        from scipy import ndimage

        if data.shape != self.data.shape:
            raise ValueError(f"map shape {data.shape} does not match the grid's {self.data.shape}")
        self.data[:] = data
        self._known[0] = int((data != UNKNOWN).sum())
        occupied = data == OCCUPIED
        distance = (
            ndimage.distance_transform_edt(~occupied) * self.cell_size_m if occupied.any() else None
        )
        self.obstacle_distance_m[:] = (
            self.soft_radius_m if distance is None else np.minimum(distance, self.soft_radius_m)
        )

    def navigable(self) -> np.ndarray:
        """Known-free cells outside the inflated obstacles and off unknown space: where the robot's
        centre may go. Unknown cells within three cells count too: an unseen wall end (a door jamb
        seen edge-on) is unknown, and the robot must not graze it."""
        return _navigable(
            self.data,
            self.obstacle_distance_m,
            self.inflation_radius_m,
            UNKNOWN_CLEARANCE_CELLS,
            self.traversed,
            self._relaxed_radius_m,
        )


def _cells(length_m: float, cell_size_m: float) -> int:
    return max(1, int(math.ceil(length_m / cell_size_m - 1e-6)))


@numba.njit(cache=True)
def _trace_beams(data, obstacle_distance, known, disk, disk_distance, x0, y0, angles, ranges, hit):
    rows, cols = data.shape
    for k in range(angles.shape[0]):
        dx, dy = math.cos(angles[k]), math.sin(angles[k])
        length = ranges[k]
        # a hit beam stops a quarter cell short of the surface: the hit cell is not cleared first
        steps = int((length - 0.25) * 2.0) + 1 if hit[k] else int(length * 2.0) + 1
        for s in range(steps):
            t = s * 0.5
            i, j = int(math.floor(y0 + dy * t)), int(math.floor(x0 + dx * t))
            if i < 0 or j < 0 or i >= rows or j >= cols:
                break
            if data[i, j] == UNKNOWN:
                data[i, j] = FREE
                known[0] += 1
        if hit[k]:
            # nudge half a cell past the surface so the hit cell is inside the obstacle
            t = length + 0.5
            i, j = int(math.floor(y0 + dy * t)), int(math.floor(x0 + dx * t))
            if 0 <= i < rows and 0 <= j < cols and data[i, j] != OCCUPIED:
                if data[i, j] == UNKNOWN:
                    known[0] += 1
                data[i, j] = OCCUPIED
                for n in range(disk.shape[0]):
                    bi, bj = i + disk[n, 0], j + disk[n, 1]
                    if 0 <= bi < rows and 0 <= bj < cols:
                        if disk_distance[n] < obstacle_distance[bi, bj]:
                            obstacle_distance[bi, bj] = disk_distance[n]


@numba.njit(cache=True)
def _mark_free_disk(data, known, x0, y0, radius):
    rows, cols = data.shape
    r = int(math.ceil(radius))
    ci, cj = int(math.floor(y0)), int(math.floor(x0))
    for i in range(ci - r, ci + r + 1):
        for j in range(cj - r, cj + r + 1):
            if 0 <= i < rows and 0 <= j < cols and data[i, j] == UNKNOWN:
                if (i + 0.5 - y0) ** 2 + (j + 0.5 - x0) ** 2 <= radius * radius:
                    data[i, j] = FREE
                    known[0] += 1


@numba.njit(cache=True)
def _navigable(data, obstacle_distance, inflation, unknown_cells, traversed, traversed_inflation):
    rows, cols = data.shape
    # unknown_run[i, j]: an unknown cell within `unknown_cells` columns on row i (separable max)
    near = np.zeros((rows, cols), dtype=np.bool_)
    for i in range(rows):
        last = -(1 << 30)
        for j in range(cols):
            if data[i, j] == UNKNOWN:
                last = j
            if j - last <= unknown_cells:
                near[i, j] = True
        last = 1 << 30
        for j in range(cols - 1, -1, -1):
            if data[i, j] == UNKNOWN:
                last = j
            if last - j <= unknown_cells:
                near[i, j] = True
    out = np.zeros((rows, cols), dtype=np.bool_)
    for j in range(cols):
        last = -(1 << 30)
        for i in range(rows):
            if near[i, j]:
                last = i
            out[i, j] = i - last <= unknown_cells
        last = 1 << 30
        for i in range(rows - 1, -1, -1):
            if near[i, j]:
                last = i
            if last - i <= unknown_cells:
                out[i, j] = True
    for i in range(rows):
        for j in range(cols):
            clearance = traversed_inflation if traversed[i, j] else inflation
            out[i, j] = (
                (not out[i, j]) and data[i, j] == FREE and obstacle_distance[i, j] > clearance
            )
    return out
