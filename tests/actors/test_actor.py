"""The Actor: weights it loads are the weights it acts with."""

import numpy as np
import pytest
import torch

from l2e.actors.actor import Actor
from l2e.common.messages import decode_weights, encode_weights, policy_state, weights_digest
from l2e.learner.learner import Learner, LearnerConfig
from tests.conftest import TINY, _obs


def test_loaded_weights_change_the_actors_outputs_to_the_learners():
    learner = Learner(LearnerConfig(model=TINY, pretrain=False, threads=1, seed=3), 32, 6)
    actor = Actor(TINY, seed=0)
    obs = {k: v.numpy() for k, v in _obs(1, 6, [4], seed=5).items()}
    before = actor.probabilities(obs)
    served = decode_weights(encode_weights(learner.weights()))  # through the wire format
    actor.load(served)
    with torch.no_grad():
        t = {k: torch.from_numpy(v) for k, v in obs.items()}
        logits = learner.model.policy_logits(learner.model.world(t), t)
        expected = torch.softmax(logits, dim=1)[0].numpy()
    np.testing.assert_allclose(actor.probabilities(obs), expected, rtol=1e-5, atol=1e-7)
    assert not np.allclose(before, expected)  # the fresh actor's own weights differ
    assert actor.version == served.version
    assert weights_digest(policy_state(actor.model)) == weights_digest(served.state)


def test_the_digest_tells_weights_apart():
    state = {"a": np.zeros(3, np.float32), "b": np.ones((2, 2), np.float32)}
    same = {"b": np.ones((2, 2), np.float32), "a": np.zeros(3, np.float32)}
    assert weights_digest(state) == weights_digest(same)
    assert weights_digest(state) != weights_digest(dict(state, a=np.full(3, 1e-6, np.float32)))
    assert weights_digest(state) != weights_digest(dict(state, b=np.ones(4, np.float32)))


def test_the_tour_planner_demonstrates_through_the_env():
    from l2e.actors.actor import ExpertActor
    from l2e.explore.tour import TourPlanner
    from l2e.sim.env import ExplorationEnv, SimConfig

    env = ExplorationEnv(SimConfig(home="furnished_home_1", time_budget_s=10.0))
    observation, _ = env.reset(seed=2)
    expert = ExpertActor("tour")
    reference = TourPlanner()
    for _ in range(4):
        action = expert.act(observation, env)
        assert action == reference.select(env.decision.viewpoints, observation, env.decision)
        observation, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break


def test_greedy_and_temperature_zero_take_the_argmax_and_sampling_follows_the_seed():
    obs = {k: v.numpy()[0] for k, v in _obs(1, 6, [5], seed=7).items()}  # one state
    actor = Actor(TINY, seed=0)
    best = int(np.argmax(actor.probabilities(obs)))
    assert actor.act(obs, greedy=True) == best and actor.act(obs, temperature=0) == best
    draws = [Actor(TINY, seed=s) for s in (4, 4, 5)]
    for actor_ in draws:  # the same network: every Actor(TINY) starts from torch's seed
        actor_.model.load_state_dict(actor.model.state_dict())
    sequences = [[a.act(obs) for _ in range(30)] for a in draws]
    assert sequences[0] == sequences[1] != sequences[2]
    assert set(sequences[0]) <= set(range(5)) and len(set(sequences[0])) > 1


def test_the_nf_expert_picks_the_nearest_slot_without_the_env_and_the_others_need_it():
    from l2e.actors.actor import ExpertActor

    obs = {k: v.numpy()[0] for k, v in _obs(1, 6, [4], seed=1).items()}
    nf = ExpertActor("nf")
    assert nf.act(obs) == 0 and nf.version == 0
    nf.load(None)  # the expert ignores weights
    with pytest.raises(ValueError, match="needs the env"):
        ExpertActor("nfig").act(obs)


def test_by_default_the_actor_samples_the_policys_own_distribution():
    from l2e.common.policy import draw

    obs = {k: v.numpy()[0] for k, v in _obs(1, 6, [5], seed=9).items()}
    torch.manual_seed(0)
    actor = Actor(TINY, seed=11)
    with torch.no_grad():  # a decided policy, so that a temperature other than 1 shows
        actor.model.policy.net[-1].weight.mul_(30.0)
    probs = actor.probabilities(obs)  # temperature 1: the softmax of the logits
    assert 0.05 < probs.max() < 0.95
    reference = np.random.default_rng(11)
    assert [actor.act(obs) for _ in range(40)] == [draw(probs, obs, reference) for _ in range(40)]


def test_an_actor_that_keeps_its_goal_acts_by_the_rule_it_was_given():
    from l2e.common.policy import CURRENT_GOAL_COLUMN, draw

    obs = {k: v.numpy()[0] for k, v in _obs(1, 6, [5], seed=9).items()}
    torch.manual_seed(0)
    weights = Actor(TINY).model.state_dict()
    with pytest.raises(ValueError, match="unknown goal keeping 'sometimes'"):
        Actor(TINY, keep_goal="sometimes")
    actors = {
        rule: Actor(TINY, seed=11, keep_goal=rule) for rule in ("never", "reached", "preferred")
    }
    for actor in actors.values():
        actor.model.load_state_dict(weights)
        with torch.no_grad():
            actor.model.policy.net[-1].weight.mul_(30.0)
    probs = actors["never"].probabilities(obs)
    held = int(np.argsort(probs[:5])[2])  # a goal some draws are likelier than, some less
    obs["viewpoints"][:, CURRENT_GOAL_COLUMN] = 0.0
    obs["viewpoints"][held, CURRENT_GOAL_COLUMN] = 1.0
    probs = actors["never"].probabilities(obs)
    reference = np.random.default_rng(11)
    drawn = [draw(probs, obs, reference) for _ in range(60)]
    assert [actors["never"].act(obs) for _ in range(60)] == drawn  # the paper's: every draw
    assert {actors["reached"].act(obs) for _ in range(20)} == {held}
    # preferred: the same draws, each kept over unless the policy likes it more than the goal
    expected = [d if probs[d] > probs[held] else held for d in drawn]
    assert [actors["preferred"].act(obs) for _ in range(60)] == expected
    assert held in expected and set(expected) != {held}
