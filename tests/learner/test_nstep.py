import numpy as np
import pytest

from l2e.learner.nstep import NStepWindow, Transition


def _state(t: int) -> dict:
    return {"robot": np.array([t], np.float32)}


def _stream(rewards, done_at=None, start=0):
    for k, reward in enumerate(rewards):
        t = start + k
        yield Transition(_state(t), t, reward, _state(t + 1), done_at == t)


def test_n_step_sums_discounted_rewards_and_bootstraps_n_on():
    window = NStepWindow(n=3, gamma=0.5)
    out = [t for step in _stream([1.0, 2.0, 4.0, 8.0]) for t in window.push(step)]
    assert [t.action for t in out] == [0, 1]  # the last two wait for more steps
    assert out[0].reward == pytest.approx(1 + 0.5 * 2 + 0.25 * 4)
    assert out[1].reward == pytest.approx(2 + 0.5 * 4 + 0.25 * 8)
    assert [t.horizon for t in out] == [3, 3]
    assert out[0].next_obs["robot"][0] == 3 and not out[0].done


def test_an_episode_end_flushes_shorter_horizons_without_bootstrap():
    window = NStepWindow(n=3, gamma=0.5)
    out = [t for step in _stream([1.0, 2.0, 4.0, 8.0], done_at=3) for t in window.push(step)]
    assert [t.action for t in out] == [0, 1, 2, 3]
    assert [t.horizon for t in out] == [3, 3, 2, 1]
    assert all(t.done for t in out[2:]) and out[3].reward == 8.0


def test_a_gap_in_the_stream_flushes_with_bootstrap():
    window = NStepWindow(n=3, gamma=0.5)
    out = [t for step in _stream([1.0, 1.0]) for t in window.push(step)]
    out += window.push(next(_stream([5.0], start=10)))  # steps 2..9 were lost
    assert [(t.action, t.horizon, t.done) for t in out] == [(0, 2, False), (1, 1, False)]
    assert out[0].next_obs["robot"][0] == 2  # never joined across the gap


def test_n_step_one_is_the_plain_stream():
    window = NStepWindow(n=1, gamma=0.5)
    steps = list(_stream([1.0, 2.0, 3.0]))
    assert [window.push(s)[0] for s in steps] == steps
    with pytest.raises(ValueError, match="n_step must be at least 1, got 0"):
        NStepWindow(n=0, gamma=0.5)
