"""Actor: chooses viewpoints with the latest weights it has (or a rule-based expert while
demonstrating)."""

from __future__ import annotations

import numpy as np

from l2e.common.messages import Weights
from l2e.common.model import ModelConfig
from l2e.common.policy import GoalKeeper, Policy
from l2e.explore.planners import NearestFrontier
from l2e.explore.tour import RULES


class Actor(Policy):
    """Chooses viewpoints with the latest weights it has.

    observation, _ = env.reset(seed=seed)
    action = actor.act(observation)
    actor.load(weights)   # whenever new Weights arrive

    `keep_goal` (actors.keep_goal, common.policy.KEEP_GOAL) keeps the last goal over some draws,
    as `--planner l2e-hold` / `l2e-better` do in evaluation: the transition records the goal the
    robot drove to, which is what off-policy SAC learns from. `recheck_decisions`
    (actors.recheck_decisions) draws again after so many decisions holding, as `l2e-hold/N` does.
    """

    def __init__(
        self,
        model_config: ModelConfig | None = None,
        seed: int = 0,
        keep_goal: str = "never",
        recheck_decisions: int | None = None,
    ) -> None:
        super().__init__(model_config)
        self.rng = np.random.default_rng(seed)
        self.keeper = GoalKeeper(keep_goal, recheck_decisions)

    def act(self, observation: dict, greedy: bool = False, temperature: float = 1.0) -> int:
        if greedy or temperature == 0:  # T 0 is the limit of sharpening: the argmax
            return int(np.argmax(self.probabilities(observation)))
        return self.keeper.choose(
            observation, lambda o: self.probabilities(o, temperature), True, self.rng
        )


class ExpertActor:
    """A rule-based expert behind the Actor interface, for the demonstration phase: NF (the
    paper's) unless `expert` names another rule (learner.bc.expert), the tour planner included."""

    version = 0

    def __init__(self, expert: str = "nf") -> None:
        self.expert = RULES[expert]()

    def act(self, observation: dict, env=None) -> int:
        # viewpoints are sorted by distance, so NF's choice is slot 0; ask the rule when the env
        # is known (the others need the viewpoints themselves)
        if env is not None and env.decision.viewpoints:
            return self.expert.select(env.decision.viewpoints, observation, env.decision)
        if not isinstance(self.expert, NearestFrontier):
            raise ValueError(f"the {self.expert.name} expert needs the env to choose")
        return 0

    def load(self, weights: Weights) -> None:  # the expert ignores weights
        pass
