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

DEFAULT_CHECKPOINT = "l2e_default.pt"
"""the checkpoint shipped in l2e/checkpoints/"""
TEMPERATURE_KEY = "temperature"
"""where a checkpoint's `extra` records the sampling temperature model selection chose"""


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
