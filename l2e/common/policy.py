"""Policy: the shared network with the latest weights it was given, as action probabilities.

The actors act with it, the evaluation planners and `l2e serve` decide with it; both sides load
the weights the learner serves.

    policy = Policy(model_config)
    policy.load(weights)                   # Weights from the learner, or a checkpoint's
    probs = policy.probabilities(observation)
"""

from __future__ import annotations

import numpy as np
import torch

from l2e.common.messages import Weights, load_policy_state
from l2e.common.model import L2EModel, ModelConfig, masked_policy, obs_to_torch
from l2e.explore.state import VIEWPOINT_FEATURE_NAMES

DEFAULT_CHECKPOINT = "l2e_default.pt"
"""the checkpoint shipped in l2e/checkpoints/"""
TEMPERATURE_KEY = "temperature"
"""where a checkpoint's `extra` records the sampling temperature model selection chose"""
CURRENT_GOAL_COLUMN = VIEWPOINT_FEATURE_NAMES.index("is current goal")


class Policy:
    """The model in eval mode and the version of the weights it holds."""

    def __init__(self, model_config: ModelConfig | None = None) -> None:
        self.model = L2EModel(model_config).eval()
        self.version = 0

    def load(self, weights: Weights) -> None:
        load_policy_state(self.model, weights.state)
        self.version = weights.version

    @torch.no_grad()
    def probabilities(self, observation: dict, temperature: float = 1.0) -> np.ndarray:
        """The policy's distribution over viewpoints, sharpened (temperature < 1) or not."""
        obs = obs_to_torch(observation)
        logits = self.model.policy_logits(self.model.world(obs), obs)
        probs, _ = masked_policy(logits / temperature)
        return probs[0].numpy()

    @torch.no_grad()
    def values(self, observation: dict) -> np.ndarray:
        """The critics' pessimistic value of each viewpoint, min(Q1, Q2); -inf where masked."""
        obs = obs_to_torch(observation)
        q1, q2 = self.model.q_values(self.model.world(obs), obs)
        q = torch.minimum(q1, q2)[0].numpy().astype(np.float64)
        return np.where(observation["action_mask"] > 0, q, -np.inf)


def draw(probs: np.ndarray, observation: dict, rng: np.random.Generator) -> int:
    """A viewpoint drawn from `probs`, restricted to the valid ones of the observation."""
    probs = probs * (observation["action_mask"] > 0)
    return int(rng.choice(len(probs), p=probs / probs.sum()))


KEEP_GOAL = {
    "never": "the policy decides every second, as it trained (`l2e`)",
    "reached": "the last goal is kept while it is still a viewpoint: the policy decides only when "
    "its goal is reached, gone or blacklisted (`l2e-hold`)",
    "preferred": "the policy draws every second, but the robot leaves its goal only for one the "
    "policy gives a higher probability than it gives the goal (`l2e-better`)",
}
"""when a learned planner keeps its last goal instead of the policy's new choice. A policy that
samples among viewpoints of near-equal probability can switch goals every second and drive back
and forth between them (docs/results.md: hundreds of switches per episode in large homes); the
rules re-decide every second too, but a rule's choice changes only when the map does"""


def check_keep_goal(keep_goal: str) -> str:
    if keep_goal not in KEEP_GOAL:
        raise ValueError(f"unknown goal keeping '{keep_goal}' (one of {', '.join(KEEP_GOAL)})")
    return keep_goal


class GoalKeeper:
    """When a learned planner keeps its last goal instead of the policy's new choice (`keep_goal`,
    KEEP_GOAL), and, holding (`reached`), after how many decisions it asks the policy again.

    Holding to the end pays in a large home and costs in a small one, where a goal chosen a few
    seconds ago is often worth less than one that has appeared since (docs/results.md, "Re-asking
    a held policy"): `recheck_decisions` N keeps the held goal for N - 1 decisions, then draws
    again (the held goal among the others), so the policy still decides at its own pace but sees
    the map that has grown since (`--planner l2e-hold/N`). None: hold until reached, gone or
    blacklisted."""

    def __init__(self, keep_goal: str = "never", recheck_decisions: int | None = None) -> None:
        self.keep_goal = check_keep_goal(keep_goal)
        if recheck_decisions is not None and (keep_goal != "reached" or recheck_decisions < 1):
            raise ValueError(
                f"a recheck after {recheck_decisions} decisions needs goal keeping 'reached' and "
                "at least 1 decision"
            )
        self.recheck_decisions = recheck_decisions
        self.held_decisions = 0
        """decisions since the policy last drew (holding)"""

    def reset(self) -> None:
        self.held_decisions = 0

    def choose(self, observation: dict, distribution, sampled: bool, rng) -> int:
        """The viewpoint to go to: drawn from `distribution(observation)` (or its argmax), unless
        the last goal is kept."""
        kept = held_goal(observation) if self.keep_goal != "never" else -1
        if kept >= 0 and self.keep_goal == "reached":
            self.held_decisions += 1
            if self.recheck_decisions is None or self.held_decisions < self.recheck_decisions:
                return kept
        self.held_decisions = 0
        probs = distribution(observation)
        choice = draw(probs, observation, rng) if sampled else int(np.argmax(probs))
        if kept >= 0 and self.keep_goal == "preferred" and probs[choice] <= probs[kept]:
            return kept
        return choice


def held_goal(observation: dict) -> int:
    """The index of the valid viewpoint that is the last chosen goal again, -1 where none is."""
    current = (observation["viewpoints"][:, CURRENT_GOAL_COLUMN] > 0.5) & (
        observation["action_mask"] > 0
    )
    indices = np.flatnonzero(current)
    return int(indices[0]) if len(indices) else -1


def trained_keeping(state: dict) -> tuple[str, int | None]:
    """How the checkpoint's actors kept their goals in training: actors.keep_goal ("never" for a
    checkpoint from before the option) and, holding, actors.recheck_decisions (None: held to the
    end). `--planner l2e` plays a policy as it trained."""
    actors = state.get("extra", {}).get("config", {}).get("actors", {})
    keep_goal = check_keep_goal(str(actors.get("keep_goal", "never")))
    recheck = actors.get("recheck_decisions")
    if recheck is None or keep_goal != "reached":
        return keep_goal, None
    if isinstance(recheck, bool) or not isinstance(recheck, int) or recheck < 1:
        raise ValueError(
            f"the checkpoint's actors.recheck_decisions is not a whole number >= 1: {recheck!r}"
        )
    return keep_goal, recheck
