"""Behaviour cloning: agreement with an expert whose choice is not the nearest viewpoint, measured
on held-out episodes that share no state with the training demonstrations."""

import functools
from dataclasses import replace

import pytest
import torch

from l2e.actors.actor import ExpertActor
from l2e.actors.rollout import EnvRunner
from l2e.common.messages import rollout_to_batch
from l2e.learner.bc import BCConfig, bc_loss
from l2e.learner.learner import Learner, LearnerConfig
from tests.conftest import SIM, TINY


def _state_keys(buffer) -> set[bytes]:
    n = len(buffer)
    return {
        buffer.obs["image"][k].tobytes() + buffer.obs["viewpoints"][k].tobytes() for k in range(n)
    }


@functools.cache
def _demonstrations(expert_name: str, episodes: int, holdout_from: int) -> tuple:
    """Rollouts of the expert in 80 s episodes of furnished_home_2 (a held-out flag each)."""
    sim = replace(SIM, home="furnished_home_2", time_budget_s=80.0)
    runner = EnvRunner(sim, ("furnished_home_2",), seed=1)
    expert, out = ExpertActor(expert_name), []
    while runner.episode < episodes:
        holdout = runner.episode >= holdout_from
        out.append((rollout_to_batch(runner.collect(1, expert.act, demo=True)), holdout))
    return tuple(out)


def _cloned(expert_name: str, episodes: int = 5, holdout_from: int = 4):
    config = LearnerConfig(model=replace(TINY, hidden_dim=64), bc=BCConfig(batch_size=64, lr=3e-3),
                           replay_capacity=3000, threads=1, seed=0)  # fmt: skip
    learner = Learner(config, 32, SIM.viewpoints.max_viewpoints)
    for batch, holdout in _demonstrations(expert_name, episodes, holdout_from):
        learner.add_demonstrations(batch, holdout=holdout)
    return learner


def test_bc_learns_an_expert_that_does_not_pick_the_nearest_viewpoint():
    learner = _cloned("nfig")
    held_out = learner.holdout.action[: len(learner.holdout)]
    assert len(held_out) > 50
    assert (held_out != 0).mean() > 0.3  # NF+IG often prefers a farther, larger frontier
    before_loss, before = _holdout_loss(learner), learner.holdout_agreement()
    for _ in range(400):
        learner.bc_step()
    after_loss, after = _holdout_loss(learner), learner.holdout_agreement()
    nearest_always = (held_out == 0).mean()  # what copying NF would score
    # the state features carry NF+IG's score, so even a random network often agrees with it;
    # the cross-entropy on held-out states tells learning apart
    assert after >= 0.9 and after >= before and after > nearest_always + 0.5
    assert after_loss < 0.5 * before_loss


def _holdout_loss(learner) -> float:
    n = len(learner.holdout)
    obs = {k: torch.from_numpy(v[:n]) for k, v in learner.holdout.obs.items()}
    with torch.no_grad():
        loss, _ = bc_loss(learner.model, obs, torch.from_numpy(learner.holdout.action[:n]))
    return loss.item()


def test_held_out_episodes_share_no_state_with_the_training_demonstrations():
    learner = _cloned("nfig")
    train, held = _state_keys(learner.demos), _state_keys(learner.holdout)
    assert train and held and not train & held
    assert len(learner.replay) == len(learner.demos) + len(learner.holdout)  # both kept for SAC


def test_the_bc_loss_is_the_cross_entropy_of_the_experts_choice():
    learner = _cloned("nf", episodes=1, holdout_from=1)
    n = min(len(learner.demos), 16)
    obs = {k: torch.from_numpy(v[:n]) for k, v in learner.demos.obs.items()}
    action = torch.from_numpy(learner.demos.action[:n])
    loss, agreement = bc_loss(learner.model, obs, action)
    with torch.no_grad():
        logits = learner.model.policy_logits(learner.model.world(obs), obs)
        expected = -torch.log_softmax(logits, dim=1)[torch.arange(n), action].mean()
        argmax_agrees = (logits.argmax(dim=1) == action).float().mean()
    assert abs(loss.item() - expected.item()) < 1e-5
    assert float(agreement) == float(argmax_agrees)


BC_RANGES = {"demo_episodes": (1, 1 << 20), "updates": (0, 1 << 30), "batch_size": (1, 1 << 16),
             "lr": (1e-9, 1.0), "holdout_fraction": (0.0, 0.9)}  # fmt: skip


def test_each_bc_field_takes_its_range_ends_and_refuses_what_lies_beyond():
    for field, (low, high) in BC_RANGES.items():
        BCConfig(**{field: low})
        BCConfig(**{field: high})
        below = low - 1 if isinstance(low, int) else (low / 2 if low > 0 else -1e-12)
        above = high + 1 if isinstance(high, int) else high * 1.000001
        for value in (below, above):
            with pytest.raises(ValueError, match=field):
                BCConfig(**{field: value})


def test_every_rule_but_random_may_demonstrate():
    from l2e.learner.bc import EXPERTS

    assert set(EXPERTS) == {"nf", "ig", "nfig", "tour"}
    for expert in EXPERTS:
        assert BCConfig(expert=expert).expert == expert
    with pytest.raises(ValueError, match="'rs'"):
        BCConfig(expert="rs")
    with pytest.raises(AttributeError):
        BCConfig().expert = "ig"  # configs are immutable


def test_the_held_out_episodes_are_the_last_fifth_and_at_least_one():
    cases = {(1, 0.2): 1, (2, 0.2): 1, (5, 0.2): 4, (8, 0.2): 6, (10, 0.0): 9, (10, 0.5): 5}
    for (episodes, fraction), first in cases.items():
        assert (
            BCConfig(demo_episodes=episodes, holdout_fraction=fraction).first_holdout_episode()
            == first
        )


def test_agreement_counts_argmax_matches_whatever_the_chunking():
    from l2e.common.model import L2EModel
    from l2e.learner.bc import bc_agreement
    from tests.conftest import _obs

    torch.manual_seed(0)
    model = L2EModel(TINY)
    obs = _obs(7, 6, [6, 3, 1, 4, 2, 6, 5], seed=4)  # valid viewpoints per state
    with torch.no_grad():
        argmax = model.policy_logits(model.world(obs), obs).argmax(dim=1)
    valid = [6, 3, 1, 4, 2, 6, 5]
    expert = argmax.clone()
    # the expert disagrees in two states: once with a higher index than the policy's, once lower
    higher = next(r for r in range(7) if argmax[r] + 1 < valid[r])
    lower = next(r for r in range(7) if argmax[r] > 0 and r != higher)
    expert[higher], expert[lower] = argmax[higher] + 1, argmax[lower] - 1
    assert int((expert == argmax).sum()) == 5
    expected = 5 / 7
    for chunk in (1, 2, 3, 256):
        assert bc_agreement(model, obs, expert, chunk=chunk) == expected
    _, agreement = bc_loss(model, obs, expert)
    assert agreement.item() == pytest.approx(expected)
    one = {k: v[:1] for k, v in obs.items()}
    assert bc_agreement(model, one, argmax[:1]) == 1.0
    none = {k: v[:0] for k, v in obs.items()}
    assert bc_agreement(model, none, argmax[:0]) == 0.0  # no states: no agreement, no error


def test_the_shipped_yaml_with_todays_defaults_is_the_shipped_policys_bc_config():
    from dataclasses import asdict

    from l2e.runs.run_config import load_run_config

    shipped = torch.load("l2e/checkpoints/l2e_default.pt", weights_only=True)["extra"]["config"]
    assert (
        asdict(load_run_config("deploy/train_mix_plans.yaml", ()).learner.bc)
        == shipped["learner"]["bc"]
    )
    defaults = BCConfig()
    assert (
        defaults.demo_episodes,
        defaults.expert,
        defaults.keep_policy_head,
        defaults.updates,
    ) == (8, "nf", False, 1500)
