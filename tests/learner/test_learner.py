"""The Learner: SAC on a problem with a known answer, checkpoints."""

from dataclasses import replace

import numpy as np
import torch

from l2e.learner.learner import Learner, LearnerConfig, to_tensors
from l2e.learner.sac import SACConfig
from tests.conftest import TINY, _bandit_batch


def test_sac_learns_a_decision_with_a_known_best_viewpoint():
    k = 4
    config = LearnerConfig(model=replace(TINY, hidden_dim=64), pretrain=False, replay_capacity=4000, threads=1,
                           sac=SACConfig(batch_size=64, reward_scale=1.0, critic_lr=1e-3, actor_lr=1e-3))  # fmt: skip
    learner = Learner(config, 32, k)
    rng = np.random.default_rng(0)
    learner.add(_bandit_batch(4000, k, rng)[0])
    for _ in range(600):
        metrics = learner.sac_step()
    test, best = _bandit_batch(256, k, rng)
    obs = to_tensors(test)["obs"]
    with torch.no_grad():
        probs = torch.softmax(
            learner.model.policy_logits(learner.model.world(obs), obs), dim=1
        ).numpy()
    chosen = probs[np.arange(256), best]
    assert chosen.mean() > 0.6  # far above 1/k = 0.25
    assert (probs.argmax(axis=1) == best).mean() > 0.8
    assert np.isfinite(metrics["losses/qf_loss"]) and metrics["losses/alpha"] > 0


def test_checkpoint_round_trip_gives_identical_outputs(tmp_path):
    config = LearnerConfig(
        model=TINY, pretrain=False, replay_capacity=500, sac=SACConfig(batch_size=16), threads=1
    )
    learner = Learner(config, 32, 4)
    batch, _ = _bandit_batch(200, 4, np.random.default_rng(1))
    learner.add(batch)
    for _ in range(3):
        learner.sac_step()
    path = learner.save(tmp_path / "ckpt.pt")
    restored = Learner(config, 32, 4)
    restored.load(path)
    obs = to_tensors(batch)["obs"]
    with torch.no_grad():
        for a, b in [(learner.model, restored.model), (learner.target, restored.target)]:
            wa, wb = a.world(obs), b.world(obs)
            torch.testing.assert_close(
                a.policy_logits(wa, obs), b.policy_logits(wb, obs), rtol=0, atol=0
            )
            torch.testing.assert_close(
                a.q_values(wa, obs)[0], b.q_values(wb, obs)[0], rtol=0, atol=0
            )
    assert restored.sac_updates == 3
    assert not list(tmp_path.glob("*.tmp"))  # the temp file was renamed
