"""The learned policy as a Planner (`l2e explore/bench --planner l2e`), and ensembles of them."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np
import torch

from l2e.common.model import ModelConfig
from l2e.common.policy import (
    DEFAULT_CHECKPOINT,
    TEMPERATURE_KEY,
    GoalKeeper,
    Policy,
    trained_keeping,
)
from l2e.explore.planners import Planner


class PolicyPlanner(Planner):
    """The learned policy as a Planner, for `l2e explore` and `l2e bench`: `sampled` from its
    distribution (seeded per episode, so runs repeat), or greedy (argmax). Greedy explored less: a
    deterministic choice can cycle between two goals (docs/results_log.md). `temperature` below 1
    samples from a sharpened distribution, between the two (0: argmax); `l2e pick-epoch
    --temperatures` chooses it on the training home and records it in best.pt."""

    name = "l2e"
    reads_observation = True

    def __init__(
        self,
        actor: Policy,
        image_size_px: int | None = None,
        sampled: bool = False,
        temperature: float = 1.0,
        by_value: bool = False,
        path_in_image: bool = False,
        tour_in_state: bool = False,
        time_horizon_s: float | None = None,
        keep_goal: str = "never",
        recheck_decisions: int | None = None,
    ) -> None:
        self.actor = actor
        self.keeper = GoalKeeper(keep_goal, recheck_decisions)
        """when the last chosen goal is kept instead of the policy's new draw (KEEP_GOAL), and
        holding, after how many decisions the policy draws again"""
        self.image_size_px = image_size_px
        """the image size the policy was trained on; evaluation envs render at this size"""
        self.path_in_image = path_in_image
        """whether its images showed the robot's path; evaluation envs draw it likewise"""
        self.tour_in_state = tour_in_state
        """whether its viewpoint features held the tour columns; evaluation envs fill them too"""
        self.time_horizon_s = time_horizon_s
        """how far ahead its clock features looked in training (None: a checkpoint from before the
        horizon, whose training budgets were all within the default)"""
        self.sampled = sampled
        self.temperature = temperature
        self.by_value = by_value
        """argmax of the critics' min(Q1, Q2) instead of the policy (`l2e-q`)"""
        self.rng = np.random.default_rng(0)

    def reset(self, seed: int | None = None) -> None:
        self.rng = np.random.default_rng(seed)
        self.keeper.reset()

    @property
    def keep_goal(self) -> str:
        return self.keeper.keep_goal

    def select(self, viewpoints, observation=None, decision=None) -> int:
        assert observation is not None, "the learned planner needs the observation"
        return self.keeper.choose(observation, self.distribution, self.sampled, self.rng)

    def distribution(self, observation: dict) -> np.ndarray:
        """What it samples from: the policy at its temperature (one-hot at T 0, the argmax; for
        `by_value`, one-hot at the critics' argmax)."""
        if self.by_value:
            return _one_hot(self.actor.values(observation))
        if self.temperature == 0:
            return _one_hot(self.actor.probabilities(observation))
        return self.actor.probabilities(observation, self.temperature)

    @classmethod
    def from_checkpoint(
        cls,
        path: str | None,
        sampled: bool = False,
        temperature: float | None = None,
        by_value: bool = False,
        keep_goal: str | None = None,
        recheck_decisions: int | None = None,
    ) -> PolicyPlanner:
        """Load a training checkpoint (or, with no path, the checkpoint shipped with l2e); with no
        `temperature`, sample at the one the checkpoint records (1 if none), and with no
        `keep_goal`, keep goals as its actors did in training (never, for a checkpoint from
        before actors.keep_goal)."""
        if path is None:
            shipped = resources.files("l2e") / "checkpoints" / DEFAULT_CHECKPOINT
            if not shipped.is_file():
                raise ValueError("no default checkpoint is shipped yet: pass --checkpoint PATH")
            path = str(shipped)
        if not Path(path).is_file():
            raise ValueError(f"checkpoint not found: {path}")
        state = torch.load(path, map_location="cpu", weights_only=True)
        if not isinstance(state, dict) or "model" not in state:
            raise ValueError(f"{path}: not an l2e checkpoint")
        model_config = ModelConfig(**_model_config(state))
        actor = Policy(model_config)
        try:
            actor.model.load_state_dict(state["model"])
        except RuntimeError as error:  # layer shapes: trained with another feature set
            raise ValueError(
                f"{path}: does not fit this l2e's network ({_first_line(error)}); it was trained "
                "with other state features: retrain it (`l2e train`) or use a matching l2e version"
            ) from None
        actor.version = int(state.get("version", 0))
        extra = state.get("extra", {})
        sim = extra.get("config", {}).get("sim", {})
        if temperature is None:
            temperature = float(extra.get(TEMPERATURE_KEY, 1.0))
        if keep_goal is None:  # as its actors played in training
            keep_goal, trained_recheck = trained_keeping(state)
            if recheck_decisions is None:
                recheck_decisions = trained_recheck
        trained = sim.get("state", {})
        draws_path = bool(trained.get("path_in_image", False))
        horizon = trained.get("time_horizon_s")
        return cls(actor, trained.get("image_size_px"), sampled, temperature, by_value, draws_path,
                   bool(trained.get("tour_features", False)),
                   None if horizon is None else float(horizon), keep_goal,
                   recheck_decisions)  # fmt: skip


class PolicyEnsemble(Planner):
    """Several trained policies as one Planner: the mean of their distributions, each member at its
    own temperature, sampled (seeded per episode) or its argmax. Training runs of one config differ
    by a few points from run to run (docs/results_log.md); averaging them trades that spread for
    inference time.

    planner = PolicyEnsemble([PolicyPlanner.from_checkpoint(p, sampled=True) for p in paths])
    """

    name = "l2e"
    reads_observation = True

    def __init__(
        self,
        members: list[PolicyPlanner],
        sampled: bool = True,
        keep_goal: str | None = None,
        recheck_decisions: int | None = None,
    ) -> None:
        """`keep_goal` None: as the members trained, where they all kept goals alike"""
        if len(members) < 2:
            raise ValueError("an ensemble needs at least two checkpoints")
        sizes = {member.image_size_px for member in members}
        if len(sizes) > 1:
            raise ValueError(
                f"ensemble members were trained on different image sizes: {sorted(sizes)}"
            )
        if len({member.path_in_image for member in members}) > 1:
            raise ValueError("ensemble members differ in whether the image shows the robot's path")
        if len({member.tour_in_state for member in members}) > 1:
            raise ValueError("ensemble members differ in whether they read the tour features")
        if len({member.time_horizon_s for member in members}) > 1:
            raise ValueError("ensemble members were trained with different clock horizons")
        self.members = members
        self.image_size_px = members[0].image_size_px
        self.path_in_image = members[0].path_in_image
        self.tour_in_state = members[0].tour_in_state
        self.time_horizon_s = members[0].time_horizon_s
        if keep_goal is None:
            trained = {(m.keep_goal, m.keeper.recheck_decisions) for m in members}
            if len(trained) > 1:
                kinds = ", ".join(sorted(_keeping_name(*t) for t in trained))
                raise ValueError(
                    f"ensemble members trained with different goal keeping ({kinds}): "
                    "name one (l2e-hold, l2e-hold/N, l2e-better)"
                )
            keep_goal, trained_recheck_decisions = trained.pop()
            if recheck_decisions is None:
                recheck_decisions = trained_recheck_decisions
        self.sampled = sampled
        self.keeper = GoalKeeper(keep_goal, recheck_decisions)
        self.rng = np.random.default_rng(0)

    def reset(self, seed: int | None = None) -> None:
        self.rng = np.random.default_rng(seed)
        self.keeper.reset()

    @property
    def keep_goal(self) -> str:
        return self.keeper.keep_goal

    def probabilities(self, observation: dict) -> np.ndarray:
        """The members' mean distribution over viewpoints."""
        return np.mean(
            [m.distribution(observation) for m in self.members], axis=0, dtype=np.float64
        )

    def select(self, viewpoints, observation=None, decision=None) -> int:
        assert observation is not None, "the learned planner needs the observation"
        return self.keeper.choose(observation, self.probabilities, self.sampled, self.rng)


def _one_hot(scores: np.ndarray) -> np.ndarray:
    return np.eye(len(scores))[int(np.argmax(scores))]


def _first_line(error: Exception) -> str:
    lines = [line.strip() for line in str(error).splitlines() if "size mismatch" in line]
    return lines[0] if lines else str(error).splitlines()[0]


def _model_config(state: dict) -> dict:
    config = state.get("extra", {}).get("config", {}).get("learner", {}).get("model", {})
    if "cnn_channels" in config:
        config["cnn_channels"] = tuple(config["cnn_channels"])
    return config


def _keeping_name(keep_goal: str, recheck_decisions: int | None) -> str:
    """How a policy keeps its goal, as an error message names it: `reached/5` for a recheck."""
    return keep_goal if recheck_decisions is None else f"{keep_goal}/{recheck_decisions}"
