"""Behaviour cloning from a rule-based expert (NF in the paper): cross-entropy over the valid
viewpoints (Sec. II-E)."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch.nn import functional as F

from l2e.common.config import check_ranges
from l2e.common.model import L2EModel
from l2e.explore.tour import RULES

EXPERTS = tuple(name for name in RULES if name != "rs")
"""the rules that may demonstrate (RS is no expert): NF (the paper's), IG, NF+IG and the tour"""


@dataclass(frozen=True)
class BCConfig:
    """Demonstrations and the behaviour-cloning fit."""

    demo_episodes: int = 8
    """expert episodes collected before training"""
    expert: str = "nf"
    """the rule that demonstrates: `nf` (the paper's), `ig` or `nfig` (the strongest baseline)"""
    keep_policy_head: bool = False
    """False re-initializes every head after cloning (Sec. II-E: only the encoder is kept); True
    keeps the cloned policy head, so SAC starts from the expert's behaviour, not a random one"""
    updates: int = 1500
    """gradient steps on the demonstrations"""
    batch_size: int = 64
    lr: float = 1e-3
    holdout_fraction: float = 0.2
    """share of demonstration episodes kept out to measure agreement with the expert"""

    def __post_init__(self) -> None:
        check_ranges(self, "bc", demo_episodes=(1, 1 << 20), updates=(0, 1 << 30), batch_size=(1, 1 << 16),
                     lr=(1e-9, 1.0), holdout_fraction=(0, 0.9))  # fmt: skip
        if self.expert not in EXPERTS:
            raise ValueError(
                f"learner.bc.expert must be one of {', '.join(EXPERTS)}, got '{self.expert}'"
            )

    def first_holdout_episode(self) -> int:
        """Demonstration episodes from this index on are held out (none with a single episode)."""
        if self.demo_episodes <= 1:
            return self.demo_episodes
        return self.demo_episodes - max(1, round(self.demo_episodes * self.holdout_fraction))


def bc_loss(model: L2EModel, obs: dict, expert_action: torch.Tensor):
    """(loss, agreement): masked logits make padded viewpoints impossible choices."""
    logits = model.policy_logits(model.world(obs), obs)
    loss = F.cross_entropy(logits, expert_action.long())
    agreement = (logits.argmax(dim=1) == expert_action).float().mean()
    return loss, agreement


@torch.no_grad()
def bc_agreement(
    model: L2EModel, obs: dict, expert_action: torch.Tensor, chunk: int = 256
) -> float:
    """Fraction of states where the policy's argmax equals the expert's choice."""
    agree, total = 0.0, 0
    n = len(expert_action)
    for start in range(0, n, chunk):
        part = {k: v[start : start + chunk] for k, v in obs.items()}
        logits = model.policy_logits(model.world(part), part)
        agree += (logits.argmax(dim=1) == expert_action[start : start + chunk]).float().sum().item()
        total += len(logits)
    return agree / max(total, 1)
