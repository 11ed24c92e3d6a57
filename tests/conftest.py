"""Tiny real instances shared by the tests: a two-room plan and a fully known grid of a plan."""

from __future__ import annotations

import numpy as np
import pytest

from l2e.explore.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from l2e.sim.floorplan import FloorPlan, PlanBuilder
from l2e.sim.raster import rasterize


def two_room_plan() -> FloorPlan:
    """Two 3 x 3 m rooms joined by a 0.9 m door in the wall at x = 3."""
    builder = PlanBuilder().outer(6.0, 3.0).wall(3.0, 0.0, 3.0, 3.0, (1.5, 0.9))
    builder.room(0, 0, 3, 3).room(3, 0, 6, 3)
    return builder.build("two_rooms", 60.0, ((1.0, 1.5, 0.0),))


@pytest.fixture
def two_rooms() -> FloorPlan:
    return two_room_plan()


def known_grid(plan: FloorPlan, inflation_radius_m: float = 0.22) -> OccupancyGrid:
    """The plan's ground truth as a fully known occupancy grid (for navigation tests)."""
    raster = rasterize(plan)
    h, w = raster.obstacle.shape
    x0, y0 = raster.origin_xy_m
    c = raster.cell_size_m
    grid = OccupancyGrid((x0, y0, x0 + w * c, y0 + h * c), c, inflation_radius_m)
    data = np.full((h, w), UNKNOWN, dtype=np.int8)
    data[raster.free] = FREE
    data[raster.obstacle] = OCCUPIED
    grid.set_cells(data)
    return grid


def grid_from_ascii(picture: str, cell_size_m: float = 0.05, inflation_radius_m: float = 0.0):
    """'#' occupied, '.' free, '?' unknown, 'R' the robot (free). Row k of the picture is row k."""
    lines = [line.strip() for line in picture.strip().splitlines()]
    rows, cols = len(lines), len(lines[0])
    data = np.full((rows, cols), UNKNOWN, dtype=np.int8)
    robot = None
    for i, line in enumerate(lines):
        for j, ch in enumerate(line):
            if ch in ".R":
                data[i, j] = FREE
            elif ch == "#":
                data[i, j] = OCCUPIED
            if ch == "R":
                robot = (i, j)
    grid = OccupancyGrid(
        (0, 0, cols * cell_size_m, rows * cell_size_m), cell_size_m, inflation_radius_m
    )
    grid.set_cells(data)
    return grid, robot
