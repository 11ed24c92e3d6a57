"""RunConfig: one training run's sections (sim, learner, schedule, actors, transport, logging)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from l2e.explore.state import StateConfig
from l2e.learner.learner import LearnerConfig
from l2e.sim.env import SimConfig


@dataclass(frozen=True)
class ScheduleConfig:
    """How long each phase runs and how often the loop evaluates, publishes and saves."""

    sac_env_steps: int = 2400
    """environment steps (decisions) in the SAC phase"""
    epoch_env_steps: int = 240
    """one epoch: about 4 minutes of sim interaction at 1 Hz, as in the paper's Fig. 4"""
    updates_per_step: float = 1.0
    """SAC updates per environment step"""
    min_replay: int = 256
    """no SAC update before the replay holds this many transitions"""
    weights_every_updates: int = 50
    """publish new weights to the actors this often"""
    train_homes: tuple[str, ...] = ("furnished_home_2",)
    """homes the actors train in (one per episode, cycled); `generated` draws a new home"""
    eval_homes: tuple[str, ...] = ("furnished_home_2",)
    eval_seeds: tuple[int, ...] = (1000, 1001)
    """start-pose seeds of the greedy evaluation episodes, kept apart from training seeds"""


def _training_sim() -> SimConfig:
    return replace(SimConfig(), state=StateConfig(image_size_px=128))


@dataclass(frozen=True)
class RunConfig:
    """The resolved config saved beside each run's checkpoints."""

    sim: SimConfig = field(default_factory=_training_sim)
    """the env; training renders 128 px images (the paper's 224 costs 3x on a CPU)"""
    learner: LearnerConfig = field(default_factory=LearnerConfig)
    schedule: ScheduleConfig = field(default_factory=ScheduleConfig)
    run_name: str = "l2e"
    seed: int = 0
