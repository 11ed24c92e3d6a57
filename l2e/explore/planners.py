"""Viewpoint selection: the paper's baselines NF, IG, NF+IG and RS behind one interface.

The learned policy (`l2e.actors.actor.PolicyPlanner`) implements the same `Planner`.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass

import numpy as np

from l2e.explore.viewpoints import Viewpoint

NFIG_LAMBDA_M = 10.0
"""NF+IG weight: metres of travel one metre of frontier is worth. Tuned by
`l2e bench --planners nfig --lambdas ...` over the built-in homes (docs/baselines.md)."""


class Planner:
    """Picks the index of the next viewpoint.

    planner.reset(seed)
    index = planner.select(viewpoints, observation)   # viewpoints sorted by distance
    """

    name = "planner"
    image_size_px: int | None = None
    """a learned planner needs the state image at the size it was trained on"""
    path_in_image: bool = False
    """and with the robot's path drawn in it where it was trained so"""

    def reset(self, seed: int | None = None) -> None:
        """Called at the start of each episode."""

    def select(self, viewpoints: list[Viewpoint], observation: dict | None = None) -> int:
        raise NotImplementedError


class NearestFrontier(Planner):
    """NF: argmax of -D(v)."""

    name = "nf"

    def select(self, viewpoints, observation=None) -> int:
        return int(np.argmin([v.distance_m for v in viewpoints]))


class InformationGain(Planner):
    """IG: argmax of I(v), the frontier's size; ties go to the nearer viewpoint."""

    name = "ig"

    def select(self, viewpoints, observation=None) -> int:
        return int(np.argmax([v.frontier_size for v in viewpoints]))


@dataclass
class NearestFrontierInformationGain(Planner):
    """NF+IG: argmax of lambda * I(v) - D(v), with I in metres of frontier (cells x cell size)."""

    lambda_m: float = NFIG_LAMBDA_M
    cell_size_m: float = 0.05
    name = "nfig"

    def select(self, viewpoints, observation=None) -> int:
        return int(np.argmax(nfig_scores(viewpoints, self.lambda_m, self.cell_size_m)))


def nfig_scores(viewpoints: list[Viewpoint], lambda_m: float, cell_size_m: float) -> np.ndarray:
    """NF+IG's lambda * I(v) - D(v) per viewpoint, in metres (the planner's and a state feature)."""
    sizes = np.array([v.frontier_size for v in viewpoints], dtype=np.float64)
    return lambda_m * sizes * cell_size_m - np.array([v.distance_m for v in viewpoints])


class RandomSample(Planner):
    """RS: a uniformly random viewpoint, seeded per episode."""

    name = "rs"

    def __init__(self) -> None:
        self._rng = np.random.default_rng(0)

    def reset(self, seed: int | None = None) -> None:
        self._rng = np.random.default_rng(seed)

    def select(self, viewpoints, observation=None) -> int:
        return int(self._rng.integers(len(viewpoints)))


BASELINES = {
    "nf": NearestFrontier,
    "ig": InformationGain,
    "nfig": NearestFrontierInformationGain,
    "rs": RandomSample,
}


LEARNED = ("l2e", "l2e-greedy", "l2e-q")
"""the learned planners' names: the policy sampled as in training or its argmax, and the
critics' argmax"""


def make_planner(spec: str) -> Planner:
    """`nf`, `ig`, `rs`, `nfig`, `nfig:LAMBDA`, or the learned policy: `l2e[@T][:CHECKPOINT]`
    (actions drawn from it, seeded per episode, at temperature T or the one the checkpoint records;
    T 0 is argmax)
    or `l2e-greedy[:CHECKPOINT]` (argmax) or `l2e-q[:CHECKPOINT]` (argmax of the critics' min(Q1,
    Q2)). `CHECKPOINT+CHECKPOINT+...` makes an ensemble: the mean of the members' distributions."""
    name, _, argument = spec.partition(":")
    if name == "nfig" and argument:
        try:
            return NearestFrontierInformationGain(lambda_m=float(argument))
        except ValueError:
            raise ValueError(
                f"planner '{spec}': lambda must be a number, got '{argument}'"
            ) from None
    name, at, temperature = name.partition("@")
    if at and name != "l2e":
        raise ValueError(f"planner '{spec}': only the sampled policy has a temperature (l2e@T)")
    if name in LEARNED:
        from l2e.actors.actor import PolicyEnsemble, PolicyPlanner

        sampled, temperature = name == "l2e", _temperature(spec, temperature)
        paths = argument.split("+") if argument else [None]
        if "" in paths:
            raise ValueError(f"planner '{spec}': an empty checkpoint path in '{argument}'")
        members = [
            PolicyPlanner.from_checkpoint(
                path, sampled=sampled, temperature=temperature, by_value=name == "l2e-q"
            )
            for path in paths
        ]
        return members[0] if len(members) == 1 else PolicyEnsemble(members, sampled=sampled)
    if name not in BASELINES:
        close = difflib.get_close_matches(name, [*BASELINES, *LEARNED], n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise ValueError(
            f"unknown planner '{spec}'{hint} (planners: nf, ig, nfig[:LAMBDA], rs, l2e[@T][:PATH], l2e-greedy[:PATH], l2e-q[:PATH])"
        )
    return BASELINES[name]()


def _temperature(spec: str, text: str) -> float | None:
    """The T of `l2e@T`: a number >= 0, 0 being argmax (None when the spec names none)."""
    if not text:
        return None
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value >= 0:
        raise ValueError(f"planner '{spec}': temperature must be a number >= 0, got '{text}'")
    return value
