"""Windows that turn one actor's stream of 1-step transitions into multi-step transitions.

NStepWindow: a decision's effect on the explored area shows a few seconds later, when the robot
gets there; with 1-step targets that credit crawls back one decision per target-network update. An
n-step transition carries the discounted sum of n rewards and bootstraps from the state n
decisions on.

HeldGoalWindow: where the actors keep their goal until it is reached (actors.keep_goal: reached),
the seconds in which a goal was held were not decisions. Merged into the decision before them, the
transition goes from one decision to the next (a semi-MDP: the seconds' rewards summed, gamma **
seconds bootstrapping), so SAC learns values for the decisions the policy makes, and its soft
value at the next state is the policy's choice there, as it will be played.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from l2e.common.policy import held_goal


@dataclass
class Transition:
    obs: dict
    action: int
    reward: float
    next_obs: dict
    done: bool
    horizon: int = 1
    """decisions between obs and next_obs: the target bootstraps with gamma ** horizon"""


class NStepWindow:
    """Per actor: push 1-step transitions in order, get back the n-step ones that are complete.

    window = NStepWindow(n=3, gamma=0.98)
    for t in window.push(Transition(obs, action, reward, next_obs, done)): replay.add(t)

    An episode's end flushes the window (shorter horizons, no bootstrap). A transition that does not
    continue the last one (a lost message, a restarted actor) flushes it with bootstrapping.
    """

    def __init__(self, n: int, gamma: float) -> None:
        if n < 1:
            raise ValueError(f"n_step must be at least 1, got {n}")
        self.n, self.gamma = n, gamma
        self._pending: deque[Transition] = deque()

    def push(self, step: Transition) -> list[Transition]:
        out = []
        if self._pending and not _continues(self._pending[-1].next_obs, step.obs):
            out += self._flush()
        self._pending.append(step)
        if step.done:
            return out + self._flush()
        if len(self._pending) == self.n:
            out.append(combine(self.gamma, list(self._pending)))
            self._pending.popleft()
        return out

    def _flush(self) -> list[Transition]:
        steps = list(self._pending)
        self._pending.clear()
        return [combine(self.gamma, steps[k:]) for k in range(len(steps))]


class HeldGoalWindow:
    """Per actor: push 1-step transitions in order, get back decision-to-decision transitions.

    window = HeldGoalWindow(gamma=0.98)
    for t in window.push(Transition(obs, action, reward, next_obs, done)): replay.add(t)

    A step whose action is the held goal of its observation (common.policy.held_goal: the last
    goal, still a valid viewpoint) joins the transition before it; any other step starts a new one.
    An episode's end or a gap in the stream (as NStepWindow) closes the open transition.

    `max_steps` N (actors.recheck_decisions): the actors draw again after a goal was held N - 1
    decisions, and may draw the same goal; that step looks held but was a decision, so a
    transition closes once it spans N steps and the recheck starts its own.
    """

    def __init__(self, gamma: float, max_steps: int | None = None) -> None:
        if max_steps is not None and max_steps < 1:
            raise ValueError(f"a held-goal transition spans at least 1 step, got {max_steps}")
        self.gamma, self.max_steps = gamma, max_steps
        self._pending: list[Transition] = []

    def push(self, step: Transition) -> list[Transition]:
        out = []
        if self._pending and not self._joins(step):
            out.append(self._close())
        self._pending.append(step)
        if step.done:
            out.append(self._close())
        return out

    def _joins(self, step: Transition) -> bool:
        """The step continues the open transition with its goal held, and the transition is not
        yet as long as a hold may last."""
        full = self.max_steps is not None and len(self._pending) >= self.max_steps
        return not full and _continues(self._pending[-1].next_obs, step.obs) and _held(step)

    def _close(self) -> Transition:
        merged = combine(self.gamma, self._pending)
        self._pending = []
        return merged

    def __len__(self) -> int:
        """steps waiting for the next decision"""
        return len(self._pending)


def combine(gamma: float, steps: list[Transition]) -> Transition:
    """One transition from consecutive steps: the first's state and action, the discounted sum of
    their rewards, the last's next state and end."""
    reward = sum(gamma**k * s.reward for k, s in enumerate(steps))
    last = steps[-1]
    return Transition(steps[0].obs, steps[0].action, reward, last.next_obs, last.done, len(steps))


def _held(step: Transition) -> bool:
    """The step drove on to the goal its observation marks as held: no decision was made."""
    return held_goal(step.obs) == step.action >= 0


def _continues(next_obs: dict, obs: dict) -> bool:
    """The robot features hold the pose and the elapsed time: equal only for the same state."""
    return np.array_equal(next_obs["robot"], obs["robot"])
