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
