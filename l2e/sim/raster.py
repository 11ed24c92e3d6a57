"""Ground-truth rasters of a FloorPlan: obstacles, free and reachable space, start sampling.

The robot never sees these; they give coverage's denominator, valid start poses and checks.
Cell (i, j) covers x in [x0 + j*c, x0 + (j+1)*c), y in [y0 + i*c, ...): row index grows with y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from PIL import Image, ImageDraw
from scipy import ndimage

from l2e.sim.floorplan import FloorPlan

MARGIN_M = 0.5


@dataclass(frozen=True)
class PlanRaster:
    """Boolean masks over one grid; `origin_xy_m` is the corner of cell (0, 0)."""

    cell_size_m: float
    origin_xy_m: tuple[float, float]
    obstacle: np.ndarray
    free: np.ndarray
    """inside the home and not an obstacle"""
    reachable_free: np.ndarray
    """free cells connected to where the robot can drive: coverage's denominator"""
    clearance_m: np.ndarray
    """distance from each cell centre to the nearest obstacle or outside cell"""

    def bounds_m(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of the raster: a map built on it shares its cells."""
        h, w = self.obstacle.shape
        x0, y0 = self.origin_xy_m
        return x0, y0, x0 + w * self.cell_size_m, y0 + h * self.cell_size_m

    @property
    def reachable_free_m2(self) -> float:
        return float(self.reachable_free.sum()) * self.cell_size_m**2

    def xy_to_ij(self, x_m: float, y_m: float) -> tuple[int, int]:
        c = self.cell_size_m
        return int((y_m - self.origin_xy_m[1]) // c), int((x_m - self.origin_xy_m[0]) // c)

    def ij_to_xy(self, i: int, j: int) -> tuple[float, float]:
        c = self.cell_size_m
        return self.origin_xy_m[0] + (j + 0.5) * c, self.origin_xy_m[1] + (i + 0.5) * c


def rasterize(plan: FloorPlan, cell_size_m: float = 0.05, drivable_radius_m: float = 0.22):
    """Rasterize `plan`; `drivable_radius_m` is the clearance the robot needs to drive a cell."""
    xmin, ymin, xmax, ymax = plan.bounds_m()
    x0, y0 = xmin - MARGIN_M, ymin - MARGIN_M
    width = int(math.ceil((xmax - x0 + MARGIN_M) / cell_size_m))
    height = int(math.ceil((ymax - y0 + MARGIN_M) / cell_size_m))

    def px(point):
        return ((point[0] - x0) / cell_size_m, (point[1] - y0) / cell_size_m)

    image = Image.new("L", (width, height), 0)
    draw = ImageDraw.Draw(image)
    for wall in plan.walls:
        draw.polygon([px(p) for p in _wall_polygon(wall)], fill=1)
        draw.line([px(wall.start_xy_m), px(wall.end_xy_m)], fill=1, width=1)
    for polygon in plan.furniture:
        draw.polygon([px(p) for p in polygon], fill=1)
    obstacle = np.asarray(image, dtype=bool).copy()

    if plan.outline is not None:
        inside_image = Image.new("L", (width, height), 0)
        ImageDraw.Draw(inside_image).polygon([px(p) for p in plan.outline], fill=1)
        free = np.asarray(inside_image, dtype=bool) & ~obstacle
    else:
        free = ~obstacle
    labels, _ = ndimage.label(free)
    clearance = ndimage.distance_transform_edt(free) * cell_size_m - cell_size_m / 2
    drivable = clearance >= drivable_radius_m
    raster = PlanRaster(cell_size_m, (x0, y0), obstacle, free, free, clearance)

    # The home is the free component holding the start pose; else the one with most drivable cells.
    if plan.start_poses:
        label = labels[raster.xy_to_ij(*plan.start_poses[0][:2])]
    else:
        counts = np.bincount(labels[drivable], minlength=labels.max() + 1)
        counts[0] = 0
        label = int(np.argmax(counts))
    if label == 0:
        raise ValueError(f"floor plan '{plan.name}': the start pose is not in free space")
    home = labels == label
    return PlanRaster(cell_size_m, (x0, y0), obstacle, free & home, home, clearance * home)


def _wall_polygon(wall):
    (ax, ay), (bx, by) = wall.start_xy_m, wall.end_xy_m
    length = math.hypot(bx - ax, by - ay) or 1e-9
    nx, ny = -(by - ay) / length * wall.thickness_m / 2, (bx - ax) / length * wall.thickness_m / 2
    return [(ax + nx, ay + ny), (bx + nx, by + ny), (bx - nx, by - ny), (ax - nx, ay - ny)]


def drivable_component(raster: PlanRaster, drivable_radius_m: float) -> np.ndarray:
    """The largest 4-connected set of cells where the robot's centre fits."""
    drivable = raster.reachable_free & (raster.clearance_m >= drivable_radius_m)
    labels, count = ndimage.label(drivable)
    if count == 0:
        return drivable
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    return labels == int(np.argmax(sizes))


def sample_start_pose(
    raster: PlanRaster, rng: np.random.Generator, clearance_m: float = 0.35
) -> tuple[float, float, float]:
    """A random pose whose cell keeps `clearance_m` from obstacles, in the main drivable area."""
    component = drivable_component(raster, 0.22)
    candidates = np.argwhere(component & (raster.clearance_m >= clearance_m))
    if len(candidates) == 0:
        candidates = np.argwhere(component)
    if len(candidates) == 0:
        raise ValueError("no free cell is wide enough for the robot in this floor plan")
    i, j = candidates[rng.integers(len(candidates))]
    x, y = raster.ij_to_xy(int(i), int(j))
    return (x, y, float(rng.uniform(-math.pi, math.pi)))


EXPLORABLE_STRIDE_M = 0.2
"""spacing of the robot positions the explorable area is seen from (finer changes it by < 0.5 %)"""
EXPLORABLE_RAYS = 720
"""rays per position: 0.5 degree, 3.5 cm apart at 4 m, finer than a 5 cm cell"""


def explorable_free(raster: PlanRaster, drivable_radius_m: float, max_range_m: float) -> np.ndarray:
    """The free cells a sensor of `max_range_m` sees from some position the robot can drive to
    from its start (the drivable component, every `EXPLORABLE_STRIDE_M`, looking all around):
    what a planner could map at best, so coverage's fair denominator. From the world itself, not
    from any planner's run; furniture legs let rays through between them, as they do the sensor's."""
    component = drivable_component(raster, drivable_radius_m)
    stride = max(1, round(EXPLORABLE_STRIDE_M / raster.cell_size_m))
    positions = np.argwhere(component[::stride, ::stride]) * stride
    # also every drivable cell next to a non-drivable one: the positions nearest the walls and
    # the furniture see what the sparse lattice behind them cannot
    edge = component & ~ndimage.binary_erosion(component)
    positions = np.concatenate([positions, np.argwhere(edge)]).astype(np.int64)
    angles = np.linspace(0.0, 2 * np.pi, EXPLORABLE_RAYS, endpoint=False)
    seen = _cast_from(
        raster.obstacle, raster.free, positions, np.cos(angles), np.sin(angles),
        max_range_m / raster.cell_size_m,
    )  # fmt: skip
    return seen & raster.free


@numba.njit(cache=True)
def _cast_from(obstacle, free, positions, cos, sin, range_cells):
    """Mark every cell that a ray from a cell centre in `positions` crosses before an obstacle or
    the range (half-cell steps; out-of-home cells stop a ray, as the outline's wall would)."""
    rows, cols = obstacle.shape
    seen = np.zeros((rows, cols), dtype=np.bool_)
    steps = int(range_cells * 2)
    for p in range(len(positions)):
        ci, cj = positions[p, 0] + 0.5, positions[p, 1] + 0.5
        for r in range(len(cos)):
            di, dj = sin[r] * 0.5, cos[r] * 0.5
            for s in range(steps + 1):
                i, j = int(ci + di * s), int(cj + dj * s)
                if i < 0 or j < 0 or i >= rows or j >= cols or obstacle[i, j] or not free[i, j]:
                    break
                seen[i, j] = True
    return seen
