"""The discrete SAC losses on hand-made batches: each term recomputed by hand from the networks."""

import copy
import math

import numpy as np
import pytest
import torch

from l2e.common.model import L2EModel, masked_policy
from l2e.explore.state import ROBOT_FEATURES, VIEWPOINT_FEATURES
from l2e.learner.sac import SACConfig, polyak_update, sac_losses
from tests.conftest import TINY

K = 5


def _obs(valid: list[int], seed: int) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    b = len(valid)
    mask = torch.zeros(b, K, dtype=torch.int8)
    for row, n in enumerate(valid):
        mask[row, :n] = 1
    return {
        "image": torch.randint(0, 6, (b, 1, 32, 32), generator=g, dtype=torch.uint8),
        "robot": torch.randn(b, ROBOT_FEATURES, generator=g),
        "viewpoints": torch.randn(b, K, VIEWPOINT_FEATURES, generator=g) * mask.unsqueeze(2),
        "action_mask": mask,
    }


def _setup(done: list[float], horizon: list[float] | None = None, seed: int = 0):
    """A model, a target that differs from it, and a 4-row batch with rewards 1, 2, 3, 4."""
    torch.manual_seed(seed)
    model = L2EModel(TINY)
    target = copy.deepcopy(model)
    with torch.no_grad():  # a target network that is not the online one, as after many updates
        for param in target.parameters():
            param.add_(0.1 * torch.randn_like(param))
    batch = {
        "obs": _obs([5, 3, 2, 4], seed=1),
        "next_obs": _obs([2, 5, 1, 3], seed=2),
        "action": torch.tensor([4, 0, 1, 2]),
        "reward": torch.tensor([1.0, 2.0, 3.0, 4.0]),
        "done": torch.tensor(done),
    }
    if horizon is not None:
        batch["horizon"] = torch.tensor(horizon)
    return model, target, batch


def _q_taken(model, batch):
    obs = batch["obs"]
    q1, q2 = model.q_values(model.world(obs), obs)
    action = batch["action"].unsqueeze(1)
    return q1.gather(1, action).squeeze(1), q2.gather(1, action).squeeze(1)


def _soft_next_value(model, target, batch, alpha: float) -> torch.Tensor:
    """sum over the next state's valid viewpoints of pi(a') (min Q_target(a') - alpha log pi(a'))"""
    next_obs = batch["next_obs"]
    probs, log_pi = masked_policy(model.policy_logits(model.world(next_obs), next_obs))
    q1, q2 = target.q_values(target.world(next_obs), next_obs)
    values = []
    for row in range(len(batch["reward"])):
        valid = next_obs["action_mask"][row].bool()
        soft = probs[row, valid] * (torch.min(q1, q2)[row, valid] - alpha * log_pi[row, valid])
        values.append(soft.sum())
    return torch.stack(values)


def _critic_loss(model, target_value, batch) -> float:
    q1, q2 = _q_taken(model, batch)
    return float(((q1 - target_value) ** 2).mean() + ((q2 - target_value) ** 2).mean())


@torch.no_grad()
def test_terminal_targets_are_the_scaled_reward_alone():
    config = SACConfig(reward_scale=0.5, gamma=0.9)
    model, target, batch = _setup(done=[1.0, 1.0, 1.0, 1.0])
    log_alpha = torch.tensor(math.log(0.2))
    qf_loss, *_ = sac_losses(model, target, log_alpha, batch, config)
    assert float(qf_loss) == pytest.approx(
        _critic_loss(model, 0.5 * batch["reward"], batch), rel=1e-5
    )


@torch.no_grad()
def test_non_terminal_targets_bootstrap_the_soft_value_of_the_next_state():
    config = SACConfig(reward_scale=0.5, gamma=0.9)
    model, target, batch = _setup(done=[0.0, 1.0, 0.0, 0.0])
    alpha = 0.2
    qf_loss, *_ = sac_losses(model, target, torch.tensor(math.log(alpha)), batch, config)
    bootstrap = (
        torch.tensor([1.0, 0.0, 1.0, 1.0]) * 0.9 * _soft_next_value(model, target, batch, alpha)
    )
    expected = _critic_loss(model, 0.5 * batch["reward"] + bootstrap, batch)
    assert float(qf_loss) == pytest.approx(expected, rel=1e-5)
    # and the bootstrap matters: ignoring `done` or the next value gives another loss
    assert abs(expected - _critic_loss(model, 0.5 * batch["reward"], batch)) > 1e-3


@torch.no_grad()
def test_n_step_targets_discount_by_gamma_to_the_horizon():
    config = SACConfig(reward_scale=1.0, gamma=0.9, n_step=3)
    model, target, batch = _setup(done=[0.0, 0.0, 0.0, 0.0], horizon=[3.0, 1.0, 2.0, 3.0])
    alpha = 0.05
    qf_loss, *_ = sac_losses(model, target, torch.tensor(math.log(alpha)), batch, config)
    discount = 0.9 ** batch["horizon"]
    expected = _critic_loss(
        model, batch["reward"] + discount * _soft_next_value(model, target, batch, alpha), batch
    )
    assert float(qf_loss) == pytest.approx(expected, rel=1e-5)


@torch.no_grad()
def test_the_actor_loss_counts_only_valid_viewpoints_and_uses_the_online_critics():
    config = SACConfig()
    model, target, batch = _setup(done=[0.0, 0.0, 0.0, 0.0])
    alpha = 0.3
    _, actor_loss, _, metrics = sac_losses(
        model, target, torch.tensor(math.log(alpha)), batch, config
    )
    obs = batch["obs"]
    world = model.world(obs)
    probs, log_pi = masked_policy(model.policy_logits(world, obs))
    q1, q2 = model.q_values(world, obs)
    per_state, entropies = [], []
    for row in range(4):
        valid = obs["action_mask"][row].bool()
        p, lp, q = probs[row, valid], log_pi[row, valid], torch.min(q1, q2)[row, valid]
        assert float(probs[row, ~valid].sum()) == 0.0  # masked viewpoints have probability 0
        per_state.append((p * (alpha * lp - q)).sum())
        entropies.append(-(p * lp).sum())
    assert float(actor_loss) == pytest.approx(float(torch.stack(per_state).mean()), rel=1e-5)
    assert metrics["losses/entropy"] == pytest.approx(
        float(torch.stack(entropies).mean()), rel=1e-5
    )
    # the target entropy is kappa * log(valid viewpoints) per state: valid 5, 3, 2, 4
    expected_target = config.target_entropy_scale * np.mean(np.log([5, 3, 2, 4]))
    assert metrics["losses/target_entropy"] == pytest.approx(expected_target, rel=1e-5)


@pytest.mark.parametrize("kappa, alpha_should", [(0.99, "rise"), (0.01, "fall")])
def test_alpha_rises_when_the_entropy_is_below_target_and_falls_above(kappa, alpha_should):
    config = SACConfig(target_entropy_scale=kappa)
    model, target, batch = _setup(done=[0.0, 0.0, 0.0, 0.0])
    with torch.no_grad():  # a nearly deterministic policy: entropy far below 0.99 log(valid)
        last = model.policy.net[-1]
        if alpha_should == "rise":
            last.weight.mul_(200.0)
        else:  # a uniform policy: entropy log(valid), above 0.01 log(valid)
            last.weight.zero_()
            last.bias.zero_()
    log_alpha = torch.tensor(math.log(0.1), requires_grad=True)
    _, _, alpha_loss, _ = sac_losses(model, target, log_alpha, batch, config)
    alpha_loss.backward()
    # gradient descent moves log_alpha against its gradient
    assert (log_alpha.grad < 0) if alpha_should == "rise" else (log_alpha.grad > 0)


def test_without_entropy_alpha_is_zero_and_has_no_loss():
    model, target, batch = _setup(done=[0.0, 0.0, 0.0, 0.0])
    _, _, alpha_loss, metrics = sac_losses(
        model, target, torch.tensor(0.0), batch, SACConfig(entropy=False)
    )
    assert alpha_loss is None and metrics["losses/alpha"] == 0.0


def test_the_critic_loss_reaches_the_encoder_and_the_actor_loss_does_not():
    model, target, batch = _setup(done=[0.0, 0.0, 0.0, 0.0])
    qf_loss, actor_loss, _, _ = sac_losses(model, target, torch.tensor(-2.0), batch, SACConfig())
    encoder = next(model.encoder.parameters())
    (actor_grad,) = torch.autograd.grad(actor_loss, [encoder], retain_graph=True, allow_unused=True)
    assert actor_grad is None
    (critic_grad,) = torch.autograd.grad(qf_loss, [encoder])
    assert critic_grad.abs().sum() > 0


def test_polyak_update_moves_the_target_by_tau():
    model, target, _ = _setup(done=[0.0])
    before = [p.clone() for p in target.parameters()]
    polyak_update(model, target, tau=0.25)
    for old, new, online in zip(before, target.parameters(), model.parameters(), strict=True):
        torch.testing.assert_close(new, 0.75 * old + 0.25 * online)
        # the fused update is the per-tensor multiply and add, bit for bit
        assert torch.equal(new, old.mul(0.75).add(online, alpha=0.25))


def test_alphas_gradient_is_alpha_times_the_entropy_gap_averaged():
    config = SACConfig(target_entropy_scale=0.5)
    model, target, batch = _setup(done=[0.0, 0.0, 0.0, 0.0])
    log_alpha = torch.tensor(math.log(0.1), requires_grad=True)
    _, _, alpha_loss, _ = sac_losses(model, target, log_alpha, batch, config)
    alpha_loss.backward()
    obs = batch["obs"]
    with torch.no_grad():
        probs, log_pi = masked_policy(model.policy_logits(model.world(obs), obs))
        entropy = -(probs * log_pi).sum(dim=1)
        gap = entropy - 0.5 * torch.log(torch.tensor([5.0, 3.0, 2.0, 4.0]))
    assert log_alpha.grad.item() == pytest.approx(0.1 * gap.mean().item(), rel=1e-5)


def test_a_state_with_one_viewpoint_asks_for_no_entropy_and_the_critic_metric_is_the_mean_mse():
    model, target, batch = _setup(done=[0.0, 0.0, 0.0, 0.0])
    batch["obs"] = _obs([1, 1, 1, 1], seed=1)
    batch["action"] = torch.zeros(4, dtype=torch.long)
    qf_loss, _, _, metrics = sac_losses(model, target, torch.tensor(-2.0), batch, SACConfig())
    assert metrics["losses/target_entropy"] == 0.0  # kappa log 1: nothing to choose
    assert metrics["losses/entropy"] == pytest.approx(0.0, abs=1e-6)
    assert metrics["losses/qf_loss"] == pytest.approx(qf_loss.item() / 2)  # per critic
    q1, _ = _q_taken(model, batch)
    assert metrics["losses/qf1_values"] == pytest.approx(q1.mean().item(), rel=1e-5)


def test_the_config_is_immutable():
    with pytest.raises(AttributeError):
        SACConfig().gamma = 0.5


RANGES = {  # each field's accepted range, both ends included
    "batch_size": (1, 1 << 16), "reward_scale": (0.0, 1e6), "tau": (1e-6, 1.0), "critic_lr": (1e-9, 1.0),
    "actor_lr": (1e-9, 1.0), "alpha_lr": (1e-9, 1.0), "initial_alpha": (1e-9, 1e3),
    "target_entropy_scale": (0.0, 1.0), "n_step": (1, 1000), "critic_warmup_updates": (0, 10**9),
    "gamma": (1e-9, 1.0),
}  # fmt: skip


@pytest.mark.parametrize("field", sorted(RANGES))
def test_each_field_takes_its_range_ends_and_refuses_what_lies_beyond(field):
    low, high = RANGES[field]
    below = low - 1 if isinstance(low, int) else (low / 2 if low > 0 else -1e-12)
    above = high + 1 if isinstance(high, int) else high * 1.000001
    if field == "gamma":
        below = 0.0  # gamma's range is (0, 1]
    SACConfig(**{field: low})
    if field not in ("critic_warmup_updates",):
        SACConfig(**{field: high})
    with pytest.raises(ValueError, match=field):
        SACConfig(**{field: below})
    if field == "gamma":
        with pytest.raises(ValueError, match=field):
            SACConfig(gamma=-0.5)
    if field != "critic_warmup_updates":  # no upper bound
        with pytest.raises(ValueError, match=field):
            SACConfig(**{field: above})


def test_the_shipped_yaml_with_todays_defaults_is_the_shipped_policys_sac_config():
    """`make train` (deploy/train_mix_plans.yaml over the defaults) trains the shipped policy's SAC."""
    from dataclasses import asdict

    from l2e.runs.run_config import load_run_config

    shipped = torch.load("l2e/checkpoints/l2e_default.pt", weights_only=True)["extra"]["config"]
    config = asdict(load_run_config("deploy/train_mix_plans.yaml", ()).learner.sac)
    # fields added since are at the value that trains as before
    added = {key: config.pop(key) for key in set(config) - set(shipped["learner"]["sac"])}
    assert config == shipped["learner"]["sac"] and added == {"merge_held_goal": False}
    defaults = asdict(SACConfig())
    assert (
        defaults["batch_size"],
        defaults["reward_scale"],
        defaults["critic_warmup_updates"],
    ) == (128, 0.5, 0)


def test_polyak_refuses_a_target_with_parameters_the_model_lacks():
    model, target, _ = _setup(done=[0.0])
    target.extra = torch.nn.Linear(2, 2)  # registered last: every other parameter pairs up
    with pytest.raises(ValueError):
        polyak_update(model, target, tau=0.5)
