"""The state a learned planner reads (Sec. II-B), from what the robot side holds: the map, the pose,
the decision, the clock and the path so far.

The simulator's env and `l2e serve` (a real robot's map and pose) build it the same way, so a
policy sees the same state in both.

    observation = observe(grid, pose, decision, clock, state_config, robot_radius_m)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from l2e.explore.decision import DecisionState
from l2e.explore.grid import OccupancyGrid
from l2e.explore.state import StateConfig, render_image, robot_features, viewpoint_features
from l2e.explore.tour import tour_features

PATH_SAMPLE_S = 0.5
"""the robot's past path reaches the viewpoint features (time spent near each) at this spacing"""


@dataclass(frozen=True)
class EpisodeClock:
    """Where the robot stands in its episode: the time features and the path so far."""

    elapsed_s: float
    budget_s: float
    trajectory: list[tuple[float, float, float]]
    """poses every `control_period_s`, first to last"""
    control_period_s: float
    goal_xy_m: tuple[float, float] | None
    """the goal being driven to (the "is current goal" feature), None before the first"""


def observe(
    grid: OccupancyGrid,
    pose: tuple[float, float, float],
    decision: DecisionState,
    clock: EpisodeClock,
    state: StateConfig,
    robot_radius_m: float,
    max_viewpoints: int,
) -> dict[str, np.ndarray]:
    """The observation dict of `l2e.sim.env.ExplorationEnv` (image, robot, viewpoints,
    action_mask) for this decision."""
    viewpoints = decision.viewpoints
    mask = np.zeros(max_viewpoints, dtype=np.int8)
    mask[: len(viewpoints)] = 1
    stride = max(1, round(PATH_SAMPLE_S / clock.control_period_s))
    path_xy_m = np.array(clock.trajectory[::stride])[:, :2]
    return {
        "image": render_image(
            grid, pose[:2], viewpoints, state.image_size_px, robot_radius_m,
            path_xy_m if state.path_in_image else None,
        )[None],
        "robot": robot_features(
            grid, pose, clock.elapsed_s, clock.budget_s, len(viewpoints), max_viewpoints,
            state.time_horizon_s,
        ),
        "viewpoints": viewpoint_features(
            grid, pose, viewpoints, max_viewpoints, state.unknown_window_m, clock.goal_xy_m,
            path_xy_m, stride * clock.control_period_s,
            tour_features(decision, viewpoints) if state.tour_features else None,
        ),
        "action_mask": mask,
    }  # fmt: skip
