"""EnvRunner: steps an env with an actor and hands out transitions in batches.

The same runner feeds the learner in one process (`--serial`) and over zenoh (`l2e actor`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from l2e.learner.replay import OBS_KEYS, Batch
from l2e.sim.env import ExplorationEnv, SimConfig
from l2e.sim.home_source import check_home_spec


@dataclass
class EpisodeSummary:
    actor_id: int
    episode: int
    home: str
    explored_m2: float
    collisions: int
    steps: int
    policy_version: int


class EnvRunner:
    """One env, one actor; `collect(n)` returns n transitions as a Batch.

    runner = EnvRunner(sim_config, homes=("furnished_home_2",), seed=0)
    batch, finished = runner.collect(16, act=lambda obs, env: actor.act(obs))
    """

    def __init__(
        self, sim: SimConfig, homes: tuple[str, ...], seed: int, actor_id: int = 0
    ) -> None:
        if not homes:
            raise ValueError("at least one training home is needed")
        for home in homes:
            check_home_spec(home)
        self.env = ExplorationEnv(replace(sim, home=homes[0]))
        self.homes = homes
        self.seed = seed
        self.actor_id = actor_id
        self.episode = 0
        self.episode_steps = 0
        self.observation = None
        self.on_step: Callable | None = None
        """called as on_step(env, action, reward, info) after every env step (MCAP logging)"""

    def _reset(self) -> None:
        home = self.homes[self.episode % len(self.homes)]
        # distinct start poses per actor and episode
        seed = self.seed * 100_003 + self.actor_id * 10_007 + self.episode
        self.observation, _ = self.env.reset(seed=seed, options={"home": home})
        self.episode_steps = 0

    def collect(self, n: int, act, policy_version: int = 0):
        """Step n times; returns (Batch, finished episode summaries)."""
        rows, finished = self.collect_rows(n, act, policy_version)
        return stack(rows), finished

    def collect_rows(self, n: int, act, policy_version: int = 0):
        """Step n times; returns (rows of obs/action/reward/next_obs/done, finished summaries).
        next_obs[t] is the same object as obs[t + 1] unless an episode ended (see Rollout)."""
        rows: dict[str, list] = {k: [] for k in ("obs", "action", "reward", "next_obs", "done")}
        finished = []
        for _ in range(n):
            if self.observation is None:
                self._reset()
            action = act(self.observation, self.env)
            next_observation, reward, terminated, truncated, info = self.env.step(action)
            self.episode_steps += 1
            if self.on_step is not None:
                self.on_step(self.env, action, reward, info)
            done = terminated or truncated  # time is in the state, so the budget's end is terminal
            rows["obs"].append(self.observation)
            rows["action"].append(action)
            rows["reward"].append(reward)
            rows["next_obs"].append(next_observation)
            rows["done"].append(done)
            self.observation = next_observation
            if done:
                finished.append(
                    EpisodeSummary(
                        self.actor_id,
                        self.episode,
                        info["home"],
                        info["explored_m2"],
                        info["collisions"],
                        self.episode_steps,
                        policy_version,
                    )  # fmt: skip
                )
                self.episode += 1
                self.observation = None
        return rows, finished


def stack(rows: dict[str, list]) -> Batch:
    return Batch(
        obs={k: np.stack([o[k] for o in rows["obs"]]) for k in OBS_KEYS},
        action=np.asarray(rows["action"], dtype=np.int64),
        reward=np.asarray(rows["reward"], dtype=np.float32),
        next_obs={k: np.stack([o[k] for o in rows["next_obs"]]) for k in OBS_KEYS},
        done=np.asarray(rows["done"], dtype=np.float32),
    )
