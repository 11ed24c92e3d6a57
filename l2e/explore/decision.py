"""What one decision sees: the distance field from the robot and the candidate viewpoints.

state = make_decision_state(grid, robot_xy_m, config, blacklist_xy_m)
state.viewpoints[k].distance_m   # D(v), sorted ascending
"""

from __future__ import annotations

from dataclasses import dataclass
from dataclasses import field as dataclass_field

import numpy as np

from l2e.explore.frontiers import Frontier, find_frontiers
from l2e.explore.grid import OccupancyGrid
from l2e.explore.navigation import DistanceField, compute_distance_field
from l2e.explore.viewpoints import Viewpoint, ViewpointConfig


@dataclass
class DecisionState:
    field: DistanceField | None
    frontiers: list[Frontier]
    viewpoints: list[Viewpoint]
    """at most K_max, ordered by (D, -I, i, j): stable and deterministic"""
    derived: dict = dataclass_field(default_factory=dict, repr=False, compare=False)
    """what is computed from this decision once for all who read it (the tour: the state's tour
    columns and the tour planner both need it)"""


def make_decision_state(
    grid: OccupancyGrid,
    robot_xy_m: tuple[float, float],
    config: ViewpointConfig,
    blacklist_xy_m: list[tuple[float, float]] = (),
    proximity_weight: float = 2.0,
) -> DecisionState:
    field = compute_distance_field(grid, robot_xy_m, proximity_weight)
    if field is None:
        return DecisionState(None, [], [])
    reachable = np.isfinite(field.distance_m)
    frontiers = find_frontiers(grid, field.source_ij, config, reachable, navigable=field.navigable)
    blacklist = np.asarray(blacklist_xy_m, dtype=np.float64).reshape(-1, 2)
    viewpoints = []
    for frontier in frontiers:
        if frontier.viewpoint_ij is None:
            continue
        xy = grid.ij_to_xy(*frontier.viewpoint_ij)
        if len(blacklist) and np.min(np.hypot(*(blacklist - xy).T)) < config.blacklist_radius_m:
            continue
        viewpoints.append(
            Viewpoint(
                ij=frontier.viewpoint_ij,
                xy_m=xy,
                frontier_size=len(frontier.cells),
                distance_m=field.distance_to(*frontier.viewpoint_ij),
                midpoint_ij=frontier.midpoint_ij,
                midpoint_xy_m=grid.ij_to_xy(*frontier.midpoint_ij),
                frontier_cells=np.asarray(frontier.cells, dtype=np.int64),
                cell_size_m=grid.cell_size_m,
            )
        )
    viewpoints.sort(key=lambda v: (v.distance_m, -v.frontier_size, v.ij))
    return DecisionState(field, frontiers, viewpoints[: config.max_viewpoints])
