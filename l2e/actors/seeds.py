"""Where an actor's randomness comes from: one run seed, split by actor and by episode.

    actor = Actor(model_config, seed=actor_seed(run_seed, actor_id))        # its policy samples
    env.reset(seed=episode_seed(run_seed, actor_id, episode))                 # its start poses

Distinct primes keep the streams of different actors and episodes apart; the formulas are those
every run in docs/results_log.md used, so their episodes repeat.
"""

from __future__ import annotations


def actor_seed(run_seed: int, actor_id: int) -> int:
    """The seed of actor `actor_id`'s action sampling."""
    return run_seed * 7919 + actor_id


def episode_seed(run_seed: int, actor_id: int, episode: int) -> int:
    """The reset seed of an actor's `episode`-th episode (start pose, drawn home)."""
    return run_seed * 100_003 + actor_id * 10_007 + episode
