"""Viewpoint selection: the paper's baselines NF, IG, NF+IG and RS behind one interface.

The learned policy (`l2e.evaluation.policy_planner.PolicyPlanner`) implements the same `Planner`;
`l2e.evaluation.planners.make_planner` builds any of them from a name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from l2e.explore.decision import DecisionState
from l2e.explore.viewpoints import Viewpoint

NFIG_LAMBDA_M = 10.0
"""NF+IG weight: metres of travel one metre of frontier is worth. Tuned by
`l2e bench --planners nfig --lambdas ...` over the built-in homes (docs/baselines.md)."""


class Planner:
    """Picks the index of the next viewpoint.

    planner.reset(seed)
    index = planner.select(viewpoints, observation, decision)   # viewpoints sorted by distance

    `decision` (the `DecisionState` the viewpoints came from: the map and the distance field) is
    for planners that look beyond the viewpoints' own figures, as the tour planner does.
    """

    name = "planner"
    image_size_px: int | None = None
    """a learned planner needs the state image at the size it was trained on"""
    path_in_image: bool = False
    """and with the robot's path drawn in it where it was trained so"""
    tour_in_state: bool = False
    """and with the tour columns of the viewpoint features filled where it reads them"""
    time_horizon_s: float | None = None
    """and with its clock features seeing as far ahead as in training (`StateConfig.time_horizon_s`;
    None: the env's own)"""
    reads_observation: bool = False
    """whether `select` reads the observation (the learned planners); the rules read only the
    viewpoints (and the tour the decision), so their evaluation envs skip computing it"""

    def reset(self, seed: int | None = None) -> None:
        """Called at the start of each episode."""

    def select(
        self,
        viewpoints: list[Viewpoint],
        observation: dict | None = None,
        decision: DecisionState | None = None,
    ) -> int:
        raise NotImplementedError


class NearestFrontier(Planner):
    """NF: argmax of -D(v)."""

    name = "nf"

    def select(self, viewpoints, observation=None, decision=None) -> int:
        return int(np.argmin([v.distance_m for v in viewpoints]))


class InformationGain(Planner):
    """IG: argmax of I(v), the frontier's size; ties go to the nearer viewpoint."""

    name = "ig"

    def select(self, viewpoints, observation=None, decision=None) -> int:
        return int(np.argmax([v.frontier_size for v in viewpoints]))


@dataclass
class NearestFrontierInformationGain(Planner):
    """NF+IG: argmax of lambda * I(v) - D(v), with I in metres of frontier (cells x cell size)."""

    lambda_m: float = NFIG_LAMBDA_M
    name = "nfig"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lambda_m) and self.lambda_m >= 0):
            raise ValueError(f"NF+IG lambda must be a number >= 0, got {self.lambda_m}")

    def select(self, viewpoints, observation=None, decision=None) -> int:
        return int(np.argmax(nfig_scores(viewpoints, self.lambda_m)))


def nfig_scores(viewpoints: list[Viewpoint], lambda_m: float) -> np.ndarray:
    """NF+IG's lambda * I(v) - D(v) per viewpoint, in metres (the planner's and a state feature);
    I(v) in metres of frontier on the grid each viewpoint was found on."""
    sizes = np.array([v.frontier_size for v in viewpoints], dtype=np.float64)
    cells_m = np.array([v.cell_size_m for v in viewpoints], dtype=np.float64)
    return lambda_m * sizes * cells_m - np.array([v.distance_m for v in viewpoints])


class RandomSample(Planner):
    """RS: a uniformly random viewpoint, seeded per episode."""

    name = "rs"

    def __init__(self) -> None:
        self._rng = np.random.default_rng(0)

    def reset(self, seed: int | None = None) -> None:
        self._rng = np.random.default_rng(seed)

    def select(self, viewpoints, observation=None, decision=None) -> int:
        return int(self._rng.integers(len(viewpoints)))


BASELINES = {
    "nf": NearestFrontier,
    "ig": InformationGain,
    "nfig": NearestFrontierInformationGain,
    "rs": RandomSample,
}
