"""NStepWindow: turns one actor's stream of 1-step transitions into n-step transitions.

A decision's effect on the explored area shows a few seconds later, when the robot gets there; with
1-step targets that credit crawls back one decision per target-network update. An n-step
transition carries the discounted sum of n rewards and bootstraps from the state n decisions on.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np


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
            out.append(self._combine(list(self._pending)))
            self._pending.popleft()
        return out

    def _flush(self) -> list[Transition]:
        steps = list(self._pending)
        self._pending.clear()
        return [self._combine(steps[k:]) for k in range(len(steps))]

    def _combine(self, steps: list[Transition]) -> Transition:
        reward = sum(self.gamma**k * s.reward for k, s in enumerate(steps))
        last = steps[-1]
        return Transition(
            steps[0].obs, steps[0].action, reward, last.next_obs, last.done, len(steps)
        )


def _continues(next_obs: dict, obs: dict) -> bool:
    """The robot features hold the pose and the elapsed time: equal only for the same state."""
    return np.array_equal(next_obs["robot"], obs["robot"])
