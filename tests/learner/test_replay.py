"""The replay buffer fed through the n-step window by a real episode stream."""

import itertools
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from l2e.actors.actor import Actor, ExpertActor
from l2e.actors.rollout import EnvRunner
from l2e.common.messages import rollout_to_batch
from l2e.common.policy import held_goal
from l2e.learner.learner import Learner, LearnerConfig
from l2e.learner.replay import transitions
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


def _buffer(capacity: int):
    from l2e.learner.replay import ReplayBuffer

    return ReplayBuffer(capacity=capacity, image_size_px=8, max_viewpoints=4)


def _fill(buffer, count: int, start: int = 0):
    template = {k: v[0] for k, v in buffer.obs.items()}
    for n in range(start, start + count):
        obs = {k: np.full_like(v, n % 5) for k, v in template.items()}
        buffer.add(obs, n % 4, float(n), obs, n % 7 == 6, horizon=1 + n % 3)


def test_a_replay_holds_at_least_one_transition():
    with pytest.raises(ValueError, match="at least 1, got 0"):
        _buffer(0)
    one = _buffer(1)
    _fill(one, 3)
    assert len(one) == 1 and one.reward.tolist() == [2.0]


def test_the_ring_keeps_the_newest_and_samples_only_what_it_holds():
    buffer = _buffer(6)
    _fill(buffer, 4, start=1)  # rewards 1-4; the empty slots hold 0
    assert len(buffer) == 4
    rng = np.random.default_rng(0)
    drawn = buffer.sample(200, rng)
    assert set(drawn.reward.tolist()) == {1.0, 2.0, 3.0, 4.0}  # never an empty slot, each held one
    _fill(buffer, 5, start=5)  # 9 in all: 1, 2, 3 overwritten
    assert len(buffer) == 6 and sorted(buffer.reward.tolist()) == [4.0, 5.0, 6.0, 7.0, 8.0, 9.0]
    drawn = buffer.sample(300, rng)
    assert set(drawn.reward.tolist()) == {4.0, 5.0, 6.0, 7.0, 8.0, 9.0}
    for k, reward in enumerate(drawn.reward):  # every column of a row comes from one transition
        n = int(reward)
        assert drawn.action[k] == n % 4 and drawn.done[k] == float(n % 7 == 6)
        assert drawn.horizon[k] == 1 + n % 3 and int(drawn.obs["image"][k].max()) == n % 5
    with pytest.raises(AssertionError):
        _buffer(3).sample(1, rng)


def test_nbytes_counts_every_array():
    buffer = _buffer(5)
    per_state = sum(v[0].nbytes for v in buffer.obs.values())
    assert buffer.nbytes == 5 * (2 * per_state + 8 + 4 + 4 + 4)


def test_a_loaded_replay_goes_on_filling_after_what_it_loaded(tmp_path):
    buffer = _buffer(10)
    _fill(buffer, 4)
    buffer.save(tmp_path / "replay.npz")
    again = _buffer(6)
    assert again.load(tmp_path / "replay.npz") == 4
    _fill(again, 3, start=100)
    assert (
        again.reward.tolist() == [102.0, 1.0, 2.0, 3.0, 100.0, 101.0] and len(again) == 6
    )  # wrapped
    assert again.horizon.tolist()[:4] == [1.0, 2.0, 3.0, 1.0]


def _tampered(tmp_path, **changes):
    """A 3-transition replay of a 4-slot buffer saved, then saved again with some arrays changed
    (each change maps the saved array to the one written)."""
    buffer = _buffer(4)
    _fill(buffer, 3)
    with np.load(buffer.save(tmp_path / "replay.npz")) as saved:
        arrays = dict(saved)
    for name, change in changes.items():
        arrays[name] = change(arrays[name])
    np.savez(tmp_path / "bad.npz", **arrays)  # numpy pickles object arrays
    return tmp_path / "bad.npz"


def test_a_saved_replay_that_lies_about_its_size_is_refused(tmp_path):
    path = _tampered(tmp_path, size=lambda _: np.array(5))
    with pytest.raises(ValueError, match="action"):
        _buffer(4).load(path)


def test_a_batch_goes_in_row_by_row_as_one_step_transitions():
    from l2e.common.spec import Batch

    source = _buffer(5)
    _fill(source, 5)
    batch = Batch(
        obs={k: v.copy() for k, v in source.obs.items()}, action=source.action.copy(),
        reward=source.reward.copy(), next_obs={k: v.copy() for k, v in source.next_obs.items()},
        done=source.done.copy(),
    )  # fmt: skip
    target = _buffer(5)
    target.add_batch(batch)
    assert target.reward.tolist() == source.reward.tolist()
    assert target.done.tolist() == source.done.tolist()
    assert target.horizon.tolist() == [1.0] * 5  # one step each without a window


def test_a_full_ring_of_any_size_saves_oldest_first(tmp_path):
    buffer = _buffer(300)  # a full ring wrapped part way
    _fill(buffer, 307)
    again = _buffer(300)
    assert again.load(buffer.save(tmp_path / "replay.npz")) == 300
    assert again.reward.tolist() == [float(n) for n in range(7, 307)]


def test_a_replay_saved_at_another_image_size_is_refused_either_way(tmp_path):
    from l2e.learner.replay import ReplayBuffer

    large = ReplayBuffer(capacity=4, image_size_px=16, max_viewpoints=4)
    _fill(large, 2)
    path = large.save(tmp_path / "large.npz")
    with pytest.raises(ValueError, match="image is uint8"):
        _buffer(4).load(path)  # 16 px into 8 px


def test_one_transition_is_enough_to_sample_and_add_defaults_to_one_step():
    buffer = _buffer(3)
    template = {k: v[0] for k, v in buffer.obs.items()}
    buffer.add(template, 2, 1.5, template, False)  # no horizon: a one-step transition
    drawn = buffer.sample(5, np.random.default_rng(1))
    assert drawn.reward.tolist() == [1.5] * 5 and drawn.horizon.tolist() == [1.0] * 5


@pytest.mark.parametrize("name, change", [
    ("reward", lambda a: a.astype(np.float64)), ("action", lambda a: a.astype(np.int32)),
    ("action", lambda a: np.concatenate([a, a[:1]])),  # a row more than the size says
])  # fmt: skip
def test_a_saved_replay_with_other_dtypes_or_rows_is_refused(tmp_path, name, change):
    path = _tampered(tmp_path, **{name: change})
    with pytest.raises(ValueError, match=name):
        _buffer(4).load(path)


class _Planted:
    """Unpickling one of these writes a file: the sign that a saved replay's pickle was run."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (Path.write_text, (Path(self.marker), "unpickled"))


def test_a_saved_replay_holding_a_pickle_is_refused_without_running_it(tmp_path):
    marker = tmp_path / "ran"
    path = _tampered(tmp_path, action=lambda _: np.array([_Planted(str(marker))] * 4, object))
    with pytest.raises(ValueError):
        _buffer(4).load(path)
    assert not marker.exists()


def test_merged_held_goals_replay_one_transition_per_decision_of_a_real_stream():
    # actors that keep their goal until it is reached (actors.keep_goal: reached): the replay
    # holds one transition per decision, its reward the discounted sum of the seconds driven
    config = LearnerConfig(model=TINY, pretrain=False, replay_capacity=500, threads=1,
                           sac=SACConfig(batch_size=16, gamma=0.9, merge_held_goal=True))  # fmt: skip
    learner = Learner(config, 32, SIM.viewpoints.max_viewpoints)
    runner = EnvRunner(replace(SIM, time_budget_s=40.0), ("empty_home_1",), seed=2)
    actor = Actor(TINY, seed=3, keep_goal="reached")
    steps = []
    for _ in range(8):  # several messages per episode, and an episode end
        batch = rollout_to_batch(runner.collect(6, lambda obs, env: actor.act(obs)))
        learner.add(batch, source=7)
        steps += list(transitions(batch))
    end = [s.done for s in steps].index(True)
    decided = [t for t in range(end + 1) if held_goal(steps[t].obs) != steps[t].action]
    assert 1 < len(decided) < end / 2  # most seconds drove on to a held goal
    replay = learner.replay
    starts = decided + [end + 1]
    for k, (t, stop) in enumerate(itertools.pairwise(starts)):
        assert replay.action[k] == steps[t].action and replay.horizon[k] == stop - t
        expected = sum(0.9**j * steps[t + j].reward for j in range(stop - t))
        assert replay.reward[k] == pytest.approx(expected, rel=1e-5)
        assert replay.done[k] == (stop == end + 1)
        assert np.array_equal(replay.next_obs["robot"][k], steps[stop - 1].next_obs["robot"])
    # demonstrations stay one step each: the expert decides every second
    before = len(replay)
    demo = rollout_to_batch(runner.collect(5, ExpertActor().act))
    learner.add_demonstrations(demo, source=8)
    assert len(replay) == before + 5 and replay.horizon[before : before + 5].tolist() == [1.0] * 5
    assert np.isfinite(learner.sac_step()["losses/qf_loss"])


def test_a_rechecking_actor_replays_one_transition_per_draw_of_a_real_stream():
    # actors.recheck_decisions 3: the actor draws at most every third second; the learner's
    # merge (held_goal_steps) closes each transition at the actor's next draw, even where the
    # draw keeps the same goal, so a transition is the policy's decision and nothing else
    config = LearnerConfig(model=TINY, pretrain=False, replay_capacity=500, threads=1,
                           sac=SACConfig(batch_size=16, gamma=0.9, merge_held_goal=True))  # fmt: skip
    learner = Learner(config, 32, SIM.viewpoints.max_viewpoints, held_goal_steps=3)
    runner = EnvRunner(replace(SIM, time_budget_s=40.0), ("empty_home_1",), seed=2)
    actor = Actor(TINY, seed=3, keep_goal="reached", recheck_decisions=3)
    drew = []  # whether the actor's policy drew at each step (its keeper counts the holds)

    def act(obs, env):
        action = actor.act(obs)
        drew.append(actor.keeper.held_decisions == 0)
        return action

    steps = []
    for _ in range(8):
        batch = rollout_to_batch(runner.collect(6, act))
        learner.add(batch, source=7)
        steps += list(transitions(batch))
    end = [s.done for s in steps].index(True)
    draws = [t for t in range(end + 1) if drew[t]]
    same = [t for t in draws if held_goal(steps[t].obs) == steps[t].action]
    assert same, "no recheck kept its goal: the stream tests nothing the plain merge misses"
    starts = draws + [end + 1]
    assert max(b - a for a, b in itertools.pairwise(starts)) <= 3
    replay = learner.replay
    for k, (t, stop) in enumerate(itertools.pairwise(starts)):
        assert replay.action[k] == steps[t].action and replay.horizon[k] == stop - t
        assert np.array_equal(replay.obs["robot"][k], steps[t].obs["robot"])
        assert replay.done[k] == (stop == end + 1)
