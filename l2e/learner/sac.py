"""Discrete Soft Actor-Critic: the losses of one batch and the Polyak update of the targets (the
optimizer steps are `Learner.sac_step`; the maths reads like CleanRL's sac_atari.py).

The encoder is shared: the critics train it, the actor sees it detached. The soft value is the
exact expectation over the policy's probabilities (no sampling). The target entropy is per state:
kappa * log(number of valid viewpoints there), positive wherever there is a choice.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch.nn import functional as F

from l2e.common.config import check_ranges
from l2e.common.model import L2EModel, masked_policy


@dataclass(frozen=True)
class SACConfig:
    """Discrete SAC hyper-parameters."""

    batch_size: int = 128
    """transitions per gradient step"""
    gamma: float = 0.98
    """discount per decision (1 s): a horizon of about 50 s"""
    reward_scale: float = 0.5
    """rewards are explored m2 per decision (0 to about 4) times this"""
    n_step: int = 1
    """decisions per TD target: rewards summed over n decisions, then gamma ** n bootstrapping"""
    merge_held_goal: bool = False
    """the seconds in which the actors held their goal join the decision before them: each
    transition goes from one decision to the next (learner.nstep.HeldGoalWindow). Only for actors
    that keep their goal until it is reached (actors.keep_goal: reached); demonstrations stay
    one step each, since the expert decides every second"""
    tau: float = 0.005
    """Polyak factor of the target networks"""
    critic_lr: float = 3e-4
    actor_lr: float = 3e-4
    alpha_lr: float = 3e-4
    initial_alpha: float = 0.05
    target_entropy_scale: float = 0.8
    """kappa: target entropy = kappa * log(valid viewpoints in the state)"""
    entropy: bool = True
    """False fixes alpha at 0 (Table II's `no entropy` ablation)"""
    critic_warmup_updates: int = 0
    """the first updates train the critics only, with the policy and alpha held: with a cloned
    policy head (bc.keep_policy_head) the critics first learn its values, so the first policy
    steps follow a Q that means something instead of a random one"""

    def __post_init__(self) -> None:
        check_ranges(self, "sac", batch_size=(1, 1 << 16), reward_scale=(0, 1e6), tau=(1e-6, 1.0),
                     critic_lr=(1e-9, 1.0), actor_lr=(1e-9, 1.0), alpha_lr=(1e-9, 1.0), initial_alpha=(1e-9, 1e3),
                     target_entropy_scale=(0, 1), n_step=(1, 1000))  # fmt: skip
        if not 0 < self.gamma <= 1:
            raise ValueError(f"sac.gamma must be in (0, 1], got {self.gamma}")
        if self.merge_held_goal and self.n_step != 1:
            raise ValueError(
                f"sac.merge_held_goal makes each transition one decision long; it takes n_step 1, "
                f"got {self.n_step}"
            )
        if self.critic_warmup_updates < 0:
            raise ValueError(
                f"sac.critic_warmup_updates must be 0 or more, got {self.critic_warmup_updates}"
            )


def sac_losses(
    model: L2EModel, target: L2EModel, log_alpha: torch.Tensor, batch, config: SACConfig
):
    """(critic loss, actor loss, alpha loss or None, metrics) for one batch of tensors."""
    alpha = log_alpha.exp().detach() if config.entropy else torch.zeros(())
    obs, next_obs = batch["obs"], batch["next_obs"]
    reward = batch["reward"] * config.reward_scale
    done = batch["done"]
    discount = config.gamma ** batch["horizon"] if "horizon" in batch else config.gamma

    with torch.no_grad():
        # one palette lookup for both passes over s': the colours hold no parameters
        next_colours = model.encoder.colours(next_obs["image"])
        next_world = model.world(next_obs, next_colours)
        next_probs, next_log_pi = masked_policy(model.policy_logits(next_world, next_obs))
        target_world = target.world(next_obs, next_colours)
        qf1_next_target, qf2_next_target = target.q_values(target_world, next_obs)
        # use action probabilities instead of sampling: the expectation is exact for discrete actions
        min_qf_next_target = next_probs * (
            torch.min(qf1_next_target, qf2_next_target) - alpha * next_log_pi
        )
        # masked entries have probability 0, so only viewpoints valid in the next state count
        next_q_value = reward + (1.0 - done) * discount * min_qf_next_target.sum(dim=1)

    world = model.world(obs)
    qf1_values, qf2_values = model.q_values(world, obs)
    action = batch["action"].long().unsqueeze(1)
    qf1_a_values = qf1_values.gather(1, action).squeeze(1)
    qf2_a_values = qf2_values.gather(1, action).squeeze(1)
    qf_loss = F.mse_loss(qf1_a_values, next_q_value) + F.mse_loss(qf2_a_values, next_q_value)

    # the actor sees the encoder's output detached: only the critics train the shared encoder
    probs, log_pi = masked_policy(model.policy_logits(world.detach(), obs))
    min_qf_values = torch.min(qf1_values, qf2_values).detach()
    actor_loss = (probs * (alpha * log_pi - min_qf_values)).sum(dim=1).mean()

    entropy = -(probs * log_pi).sum(dim=1)
    valid = obs["action_mask"].float().sum(dim=1).clamp(min=1.0)
    target_entropy = config.target_entropy_scale * torch.log(valid)
    alpha_loss = None
    if config.entropy:
        alpha_loss = (log_alpha.exp() * (entropy - target_entropy).detach()).mean()

    metrics = {
        "losses/qf_loss": qf_loss.item() / 2,
        "losses/actor_loss": actor_loss.item(),
        "losses/alpha": float(alpha),
        "losses/entropy": entropy.mean().item(),
        "losses/target_entropy": target_entropy.mean().item(),
        "losses/qf1_values": qf1_a_values.mean().item(),
    }
    return qf_loss, actor_loss, alpha_loss, metrics


SAC_METRICS = ("losses/qf_loss", "losses/actor_loss", "losses/alpha", "losses/entropy",
               "losses/target_entropy", "losses/qf1_values")  # fmt: skip
"""the names `sac_losses` reports, in its order (a log's schema lists them before the first update)"""


@torch.no_grad()
def polyak_update(model: L2EModel, target: L2EModel, tau: float) -> None:
    """target <- (1 - tau) target + tau model, all tensors in two fused calls (the same
    multiply and add per element as a loop over them, bit for bit; 116 tensors in the attention
    model, where the loop cost about 2 ms per update)."""
    params, targets = list(model.parameters()), list(target.parameters())
    if len(params) != len(targets):
        raise ValueError(f"model has {len(params)} parameter tensors, target {len(targets)}")
    torch._foreach_mul_(targets, 1.0 - tau)
    torch._foreach_add_(targets, params, alpha=tau)
