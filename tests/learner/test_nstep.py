import numpy as np
import pytest

from l2e.common.policy import CURRENT_GOAL_COLUMN
from l2e.learner.nstep import HeldGoalWindow, NStepWindow, Transition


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


def _step(t: int, action: int, held: int | None, reward: float = 1.0, done=False) -> Transition:
    """A step at time t whose observation marks viewpoint `held` as the last goal (None: none)."""

    def obs(at: int) -> dict:
        viewpoints = np.zeros((4, CURRENT_GOAL_COLUMN + 1), np.float32)
        if held is not None and at == t:
            viewpoints[held, CURRENT_GOAL_COLUMN] = 1.0
        return {"robot": np.array([at], np.float32), "viewpoints": viewpoints,
                "action_mask": np.ones(4, np.float32)}  # fmt: skip

    return Transition(obs(t), action, reward, obs(t + 1), done)


def test_held_goal_seconds_join_the_decision_before_them():
    window = HeldGoalWindow(gamma=0.5)
    steps = [_step(0, 2, None, 1.0), _step(1, 2, 2, 2.0), _step(2, 2, 2, 4.0),
             _step(3, 1, None, 8.0), _step(4, 1, 1, 16.0, done=True)]  # fmt: skip
    out = [[(t.action, t.reward, t.horizon, t.done) for t in window.push(s)] for s in steps]
    # nothing comes out while the goal is held; the next decision closes the transition
    assert out[:3] == [[], [], []]
    assert out[3] == [(2, 1 + 0.5 * 2 + 0.25 * 4, 3, False)]
    assert out[4] == [(1, 8 + 0.5 * 16, 2, True)] and len(window) == 0


def test_a_new_choice_despite_a_held_goal_or_a_gap_starts_a_new_transition():
    window = HeldGoalWindow(gamma=0.5)
    out = window.push(_step(5, 3, 3))  # the stream starts mid-hold: a transition of its own
    out += window.push(_step(6, 0, 3))  # the goal was valid, but the step went elsewhere
    out += window.push(_step(7, 0, 0))
    out += window.push(_step(20, 0, 0))  # steps 8..19 were lost: bootstrap from step 8
    assert [(t.action, t.horizon, t.done) for t in out] == [(3, 1, False), (0, 2, False)]
    assert out[1].next_obs["robot"][0] == 8 and len(window) == 1
    # an invalid held goal (masked) is no goal: the step is a decision
    masked = _step(21, 0, 0)
    masked.obs["action_mask"][0] = 0.0
    assert [t.horizon for t in window.push(masked)] == [1]


def test_a_capped_hold_closes_its_transition_where_the_actors_draw_again():
    # actors.recheck_decisions 3: the actor draws after holding two decisions, and may draw the
    # same goal; that step looks held, but it starts a transition of its own
    window = HeldGoalWindow(gamma=0.5, max_steps=3)
    steps = [_step(t, 2, None if t == 0 else 2, float(2**t)) for t in range(7)]
    out = [t for s in steps for t in window.push(s)]
    assert [(t.obs["robot"][0], t.horizon) for t in out] == [(0, 3), (3, 3)]
    assert out[0].reward == pytest.approx(1 + 0.5 * 2 + 0.25 * 4)
    assert len(window) == 1  # step 6 opened the third
    # a new choice before the cap still closes early
    out = window.push(_step(7, 1, 2))
    assert [(t.obs["robot"][0], t.horizon) for t in out] == [(6, 1)]
    with pytest.raises(ValueError, match="at least 1 step, got 0"):
        HeldGoalWindow(gamma=0.5, max_steps=0)
