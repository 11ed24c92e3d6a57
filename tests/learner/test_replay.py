"""The replay buffer fed through the n-step window by a real episode stream."""

from dataclasses import replace

import numpy as np
import pytest

from l2e.actors.actor import ExpertActor
from l2e.actors.rollout import EnvRunner
from l2e.common.messages import rollout_to_batch
from l2e.learner.learner import Learner, LearnerConfig
from l2e.learner.sac import SACConfig
from tests.conftest import SIM, TINY


def test_n_step_replay_holds_discounted_returns_of_a_real_episode_stream():
    config = LearnerConfig(model=TINY, pretrain=False, replay_capacity=500, threads=1,
                           sac=SACConfig(batch_size=16, n_step=3, gamma=0.9))  # fmt: skip
    learner = Learner(config, 32, SIM.viewpoints.max_viewpoints)
    runner = EnvRunner(replace(SIM, time_budget_s=20.0), ("empty_home_1",), seed=2)
    expert, rewards, dones = ExpertActor(), [], []
    for _ in range(5):  # several messages per episode, and an episode end
        batch = rollout_to_batch(runner.collect(6, expert.act))
        learner.add(batch, source=7)
        rewards += batch.reward.tolist()
        dones += batch.done.tolist()
    replay, n = learner.replay, len(learner.replay)
    assert n == len(rewards) - 2 * (not dones[-1])  # the last two wait for more steps
    end = dones.index(1.0)
    for t in range(end + 1):
        horizon = min(3, end + 1 - t)
        assert replay.horizon[t] == horizon and replay.done[t] == (t + horizon > end)
        expected = sum(0.9**k * rewards[t + k] for k in range(horizon))
        assert replay.reward[t] == pytest.approx(expected, rel=1e-5)
    assert np.isfinite(learner.sac_step()["losses/qf_loss"])


def test_the_replay_saves_and_loads_back_what_it_holds(tmp_path):
    from l2e.learner.replay import ReplayBuffer

    buffer = ReplayBuffer(capacity=10, image_size_px=8, max_viewpoints=4)
    spec_obs = {k: v[0] for k, v in buffer.obs.items()}
    for n in range(13):  # wraps around: the last 10 are kept
        obs = {k: np.full_like(v, n % 5) for k, v in spec_obs.items()}
        buffer.add(obs, n % 4, float(n), obs, n == 12)
    buffer.save(tmp_path / "replay.npz")
    again = ReplayBuffer(capacity=10, image_size_px=8, max_viewpoints=4)
    assert again.load(tmp_path / "replay.npz") == 10
    assert again.reward.tolist() == [float(n) for n in range(3, 13)]  # oldest first
    assert [int(again.obs["image"][k].max()) for k in range(10)] == [n % 5 for n in range(3, 13)]
    smaller = ReplayBuffer(capacity=4, image_size_px=8, max_viewpoints=4)
    assert smaller.load(tmp_path / "replay.npz") == 4
    assert smaller.reward.tolist() == [9.0, 10.0, 11.0, 12.0]  # the newest that fit
    with pytest.raises(ValueError, match="image is uint8"):
        ReplayBuffer(capacity=10, image_size_px=16, max_viewpoints=4).load(tmp_path / "replay.npz")
