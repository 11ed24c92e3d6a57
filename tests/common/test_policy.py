"""Policy: probabilities over the valid viewpoints only, temperature, the critics' values, draws."""

import numpy as np
import torch

from l2e.common.messages import Weights, policy_state
from l2e.common.model import L2EModel, obs_to_torch
from l2e.common.policy import Policy, draw
from tests.conftest import TINY, _obs


def _observation(valid=3, k=6, seed=1):
    return {key: value[0].numpy() for key, value in _obs(1, k, [valid], seed=seed).items()}


def test_probabilities_cover_only_the_valid_viewpoints():
    torch.manual_seed(0)
    policy = Policy(TINY)
    probs = policy.probabilities(_observation(valid=3))
    assert probs.shape == (6,) and np.all(probs[3:] == 0.0)
    assert np.isclose(probs.sum(), 1.0)


def test_a_lower_temperature_sharpens_and_keeps_the_ranking():
    torch.manual_seed(0)
    policy = Policy(TINY)
    observation = _observation(valid=5)
    warm, cool = policy.probabilities(observation), policy.probabilities(observation, 0.25)
    assert np.argsort(warm[:5]).tolist() == np.argsort(cool[:5]).tolist()
    assert cool.max() > warm.max()


def test_values_are_the_pessimistic_critic_and_minus_infinity_where_masked():
    torch.manual_seed(0)
    policy = Policy(TINY)
    observation = _observation(valid=4)
    values = policy.values(observation)
    obs = obs_to_torch(observation)
    with torch.no_grad():
        q1, q2 = policy.model.q_values(policy.model.world(obs), obs)
    np.testing.assert_allclose(values[:4], torch.minimum(q1, q2)[0, :4].numpy(), rtol=1e-6)
    assert np.all(np.isneginf(values[4:]))


def test_loading_weights_sets_the_version_and_the_outputs():
    torch.manual_seed(1)
    source = L2EModel(TINY)
    policy = Policy(TINY)
    policy.load(Weights(7, policy_state(source)))
    observation = _observation(valid=6)
    obs = obs_to_torch(observation)
    with torch.no_grad():
        expected = torch.softmax(source.policy_logits(source.world(obs), obs), dim=1)[0].numpy()
    assert policy.version == 7
    np.testing.assert_allclose(policy.probabilities(observation), expected, rtol=1e-5, atol=1e-7)


def test_a_draw_never_picks_a_masked_viewpoint():
    observation = {"action_mask": np.array([1, 0, 1, 0], dtype=np.int8)}
    probs = np.array([0.1, 0.7, 0.1, 0.1])  # most weight on a masked slot
    rng = np.random.default_rng(0)
    picks = {draw(probs, observation, rng) for _ in range(200)}
    assert picks == {0, 2}


def _holding_observation(current: int, valid=4, k=6):
    """An observation whose viewpoint `current` is the goal being driven to (-1: none)."""
    from l2e.common.policy import CURRENT_GOAL_COLUMN

    observation = _observation(valid=valid, k=k)
    observation["viewpoints"][:, CURRENT_GOAL_COLUMN] = 0.0
    if current >= 0:
        observation["viewpoints"][current, CURRENT_GOAL_COLUMN] = 1.0
    return observation


def test_holding_with_a_recheck_draws_again_after_n_decisions():
    from l2e.common.policy import GoalKeeper

    draws = []

    def distribution(observation):  # the policy's draw: always viewpoint 3
        draws.append(1)
        return np.eye(6)[3]

    keeper, rng = GoalKeeper("reached", recheck_decisions=3), np.random.default_rng(0)
    chosen = [keeper.choose(_holding_observation(-1), distribution, True, rng)]  # no goal: draws
    chosen += [keeper.choose(_holding_observation(1), distribution, True, rng) for _ in range(6)]
    # goal 1 is held for two decisions, the third draws again (3), and so on
    assert chosen == [3, 1, 1, 3, 1, 1, 3] and len(draws) == 3
    keeper.reset()
    assert keeper.choose(_holding_observation(1), distribution, True, rng) == 1
    forever = GoalKeeper("reached")
    assert {
        forever.choose(_holding_observation(1), distribution, True, rng) for _ in range(50)
    } == {1}
    assert len(draws) == 3  # holding to the end never asks the policy


def test_a_recheck_needs_holding_and_at_least_one_decision():
    import pytest

    from l2e.common.policy import GoalKeeper

    with pytest.raises(ValueError, match="needs goal keeping 'reached'"):
        GoalKeeper("preferred", recheck_decisions=3)
    with pytest.raises(ValueError, match="at least 1 decision"):
        GoalKeeper("reached", recheck_decisions=0)
    with pytest.raises(ValueError, match="unknown goal keeping 'sometimes'"):
        GoalKeeper("sometimes")
