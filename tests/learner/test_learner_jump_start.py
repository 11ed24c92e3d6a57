"""Starting SAC from a rule: another expert, the cloned policy head kept, critic-only warm-up."""

from dataclasses import replace

import numpy as np
import pytest
import torch

from l2e.actors.actor import ExpertActor
from l2e.actors.rollout import EnvRunner
from l2e.common.config import apply_overrides
from l2e.common.messages import rollout_to_batch
from l2e.explore.state import VIEWPOINT_FEATURE_NAMES
from l2e.learner.bc import BCConfig
from l2e.learner.learner import Learner, LearnerConfig, to_tensors
from l2e.learner.sac import SACConfig
from l2e.runs.run_config import RunConfig
from tests.conftest import SIM, TINY, _bandit_batch

NFIG_PICK = VIEWPOINT_FEATURE_NAMES.index("is NF+IG pick")


def _policy_logits(learner: Learner, obs: dict) -> torch.Tensor:
    with torch.no_grad():
        return learner.model.policy_logits(learner.model.world(obs), obs)


def _same(params_a, params_b) -> bool:
    return all(torch.equal(a, b) for a, b in zip(list(params_a), list(params_b), strict=True))


def test_nfig_demonstrates_nfig_choices_and_bc_clones_them():
    config = LearnerConfig(model=replace(TINY, hidden_dim=64), replay_capacity=2000, threads=1,
                           bc=BCConfig(batch_size=64, lr=3e-3, expert="nfig"))  # fmt: skip
    learner = Learner(config, 32, SIM.viewpoints.max_viewpoints)
    runner = EnvRunner(SIM, ("empty_home_1",), seed=3)
    expert = ExpertActor("nfig")
    actions, picks = [], []
    while runner.episode < 4:
        batch = rollout_to_batch(runner.collect(1, expert.act))
        learner.add_demonstrations(batch, holdout=runner.episode >= 3)
        rows = np.arange(len(batch.action))
        actions += list(batch.action)
        picks += list(batch.obs["viewpoints"][rows, batch.action, NFIG_PICK])
    assert np.all(np.array(picks) == 1.0)  # every demonstrated action is NF+IG's pick
    assert np.any(np.array(actions) != 0)  # ... and not always the nearest viewpoint (NF's)
    for _ in range(300):
        learner.bc_step()
    assert learner.holdout_agreement() >= 0.9


@pytest.mark.parametrize("keep", [False, True])
def test_finishing_bc_keeps_the_cloned_policy_head_only_when_asked(keep):
    config = LearnerConfig(model=TINY, replay_capacity=500, threads=1,
                           bc=BCConfig(batch_size=16, keep_policy_head=keep))  # fmt: skip
    learner = Learner(config, 32, 4)
    batch, _ = _bandit_batch(64, 4, np.random.default_rng(0))
    learner.add_demonstrations(batch)
    for _ in range(3):
        learner.bc_step()
    obs = to_tensors(batch)["obs"]
    cloned_logits = _policy_logits(learner, obs)
    cloned_q = learner.model.qf1.net[0].weight.clone()
    learner.finish_bc()
    assert torch.equal(_policy_logits(learner, obs), cloned_logits) == keep
    assert not torch.equal(learner.model.qf1.net[0].weight, cloned_q)  # critics always start afresh


def test_critic_warmup_holds_the_policy_and_alpha_then_releases_them():
    config = LearnerConfig(model=TINY, pretrain=False, replay_capacity=500, threads=1,
                           sac=SACConfig(batch_size=16, critic_warmup_updates=3))  # fmt: skip
    learner = Learner(config, 32, 4)
    batch, _ = _bandit_batch(200, 4, np.random.default_rng(1))
    learner.add(batch)
    obs = to_tensors(batch)["obs"]
    policy_before, alpha_before = _policy_logits(learner, obs), learner.log_alpha.item()
    q_before = learner.model.qf1.net[-1].weight.clone()
    for _ in range(3):
        metrics = learner.sac_step()
        assert metrics["losses/critic_warmup"] == 1.0
    # the encoder moved with the critics, so compare the policy head's own parameters
    learner_head = [p.clone() for p in learner.model.policy.parameters()]
    fresh = Learner(config, 32, 4)
    assert _same(learner_head, fresh.model.policy.parameters())
    assert learner.log_alpha.item() == alpha_before
    assert not torch.equal(learner.model.qf1.net[-1].weight, q_before)
    assert learner.sac_step()["losses/critic_warmup"] == 0.0
    assert not torch.equal(_policy_logits(learner, obs), policy_before)
    assert not _same(learner_head, learner.model.policy.parameters())


@pytest.mark.parametrize(
    "overrides, named",
    [
        ({"learner": {"bc": {"expert": "rs"}}}, "'rs'"),
        ({"learner": {"bc": {"expert": "NF+IG"}}}, "'NF\\+IG'"),
        ({"learner": {"sac": {"critic_warmup_updates": -5}}}, "-5"),
        ({"learner": {"sac": {"gamma": 1.5}}}, "sac.gamma must be in \\(0, 1\\], got 1.5"),
        ({"learner": {"sac": {"gamma": 0}}}, "got 0"),
    ],
)
def test_bad_jump_start_settings_are_refused_by_name(overrides, named):
    with pytest.raises(ValueError, match=named):
        apply_overrides(RunConfig(sim=SIM), overrides)
