"""EnvRunner: steps an env with an actor and hands out transitions in batches.

The same runner feeds the learner in one process (`--serial`) and over zenoh (`l2e actor`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, replace

from l2e.actors.seeds import episode_seed
from l2e.common.messages import Rollout, rollout_from_rows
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
    """One env, one actor; `collect(n)` returns n transitions as a Rollout.

    runner = EnvRunner(sim_config, homes=("furnished_home_2",), seed=0)
    rollout = runner.collect(16, act=lambda obs, env: actor.act(obs))
    rollout.finished                                  # summaries of the episodes that ended
    """

    def __init__(
        self, sim: SimConfig, homes: tuple[str, ...], seed: int, actor_id: int = 0
    ) -> None:
        if not homes:
            raise ValueError("at least one training home is needed")
        for home in homes:
            check_home_spec(home)
        self.env = ExplorationEnv(replace(sim, home=homes[0], coverage_every_step=False))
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
        seed = episode_seed(self.seed, self.actor_id, self.episode)
        self.observation, _ = self.env.reset(seed=seed, options={"home": home})
        self.episode_steps = 0

    def collect(self, n: int, act, policy_version: int = 0, demo: bool = False) -> Rollout:
        """Step n times; the Rollout (the wire format) of those steps and the episodes that ended
        in them. next_obs[t] is the same object as obs[t + 1] unless an episode ended, so each
        state is stored once."""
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
        return rollout_from_rows(
            rows["obs"], rows["next_obs"], actor_id=self.actor_id, episode=self.episode,
            policy_version=policy_version, action=rows["action"], reward=rows["reward"],
            done=rows["done"], demo=demo, finished=[asdict(f) for f in finished],
        )  # fmt: skip
