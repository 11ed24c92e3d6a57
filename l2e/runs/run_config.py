"""RunConfig: one training run's sections (sim, learner, schedule, actors, transport, logging)."""

from __future__ import annotations

import re
import socket
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path

from l2e.common.config import INF, check_ranges, load_config
from l2e.common.policy import KEEP_GOAL
from l2e.common.transport import TransportConfig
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
    """homes the actors train in (one per episode, cycled); `generated` draws a new home and
    `plans:FOLDER#train` a random plan of that half of a folder (l2e/sim/home_source.py)"""
    eval_homes: tuple[str, ...] = ("furnished_home_2",)
    eval_seeds: tuple[int, ...] = (1000, 1001)
    """start-pose seeds of the greedy evaluation episodes, kept apart from training seeds"""

    def __post_init__(self) -> None:
        check_ranges(self, "schedule", sac_env_steps=(1, INF), epoch_env_steps=(1, INF),
                     updates_per_step=(1e-3, 1e3), min_replay=(1, INF), weights_every_updates=(1, INF))  # fmt: skip
        if not self.train_homes:
            raise ValueError("schedule.train_homes must name at least one home")


@dataclass(frozen=True)
class ActorsConfig:
    """The actor processes."""

    count: int = 1
    """actor processes `l2e launch` starts (the scaling knob)"""
    steps_per_rollout: int = 8
    """env steps per published Rollout"""
    window: int = 2
    """rollouts in flight per actor (sent, not yet taken by the learner): the back-pressure"""
    on_learner_lost: str = "continue"
    """`continue` stepping (buffering rollouts) or `wait` while the learner is away"""
    max_unsent_rollouts: int = 64
    """bounded buffer of rollouts kept while the learner is away; the oldest are dropped"""
    log_maps_every: int = 1
    """log the occupancy map, pose and viewpoints to MCAP every N steps (1: every step)"""
    max_restarts: int = 5
    """the launcher restarts a crashed actor this many times, with a doubling back-off"""
    keep_goal: str = "never"
    """when the acting policy keeps its last goal over a new draw: never (the paper's: a decision
    every second), reached or preferred (common.policy.KEEP_GOAL; the rules of `--planner
    l2e-hold` and `l2e-better`). A checkpoint records it, and `--planner l2e` plays it so"""
    recheck_decisions: int | None = None
    """with keep_goal: reached, the policy draws again after holding a goal this many decisions
    (common.policy.GoalKeeper; `--planner l2e-hold/N`); the learner's held-goal merge
    (learner.sac.merge_held_goal) ends its transitions there too, so a recheck that keeps the same
    goal is a decision of its own. None: hold until reached, gone or blacklisted"""

    def __post_init__(self) -> None:
        if self.keep_goal not in KEEP_GOAL:
            raise ValueError(
                f"actors.keep_goal must be one of {', '.join(KEEP_GOAL)}, got '{self.keep_goal}'"
            )
        if self.recheck_decisions is not None:
            if self.keep_goal != "reached":
                raise ValueError(
                    "actors.recheck_decisions needs actors.keep_goal: reached "
                    f"(got '{self.keep_goal}')"
                )
            check_ranges(self, "actors", recheck_decisions=(1, INF))
        if self.on_learner_lost not in ("continue", "wait"):
            raise ValueError(
                f"actors.on_learner_lost must be continue or wait, got '{self.on_learner_lost}'"
            )
        check_ranges(self, "actors", count=(0, MAX_ACTORS), steps_per_rollout=(1, 4096), window=(1, 1024),
                     max_unsent_rollouts=(1, 1 << 20), log_maps_every=(1, INF), max_restarts=(0, 1000))  # fmt: skip


@dataclass(frozen=True)
class LearnerLoopConfig:
    """The learner process around the Learner object."""

    queue_capacity: int = 64
    """bounded subscriber queue; the actors' credit windows keep it from filling (when full, zenoh
    blocks: congestion control Block, nothing dropped)"""
    checkpoint_period_s: float = 30.0
    replay_checkpoint_period_s: float = 300.0
    """the replay is saved (runs/<id>/replay.npz) at most this often, and at shutdown: a kill -9
    loses at most this long of transitions, a resume gets the rest back"""
    status_period_s: float = 1.0
    max_updates_per_poll: int = 4
    """updates between two looks at the queue, so the loop stays responsive"""
    max_rejects_per_poll: int = 256
    """rejected messages drained in one pass before the loop goes on"""
    max_message_bytes: int = 8 << 20
    """the largest rollout message the learner takes; a bigger one is dropped on arrival and
    counted (a rollout of 8 steps at 128 px is about 30 KB)"""
    queue_bytes: int = 256 << 20
    """unread rollout messages held at most (runs/edge_queue.py): the learner's memory bound
    under a flood"""

    def __post_init__(self) -> None:
        check_ranges(self, "learner_loop", queue_capacity=(1, 1 << 16), checkpoint_period_s=(0.1, INF),
                     replay_checkpoint_period_s=(0.1, INF), status_period_s=(0.01, 3600),
                     max_updates_per_poll=(1, 1 << 16), max_rejects_per_poll=(1, 1 << 20),
                     max_message_bytes=(1 << 16, 1 << 30), queue_bytes=(1 << 16, 1 << 34))  # fmt: skip
        if self.max_message_bytes > self.queue_bytes:
            raise ValueError(
                f"learner_loop.max_message_bytes {self.max_message_bytes} exceeds queue_bytes {self.queue_bytes}"
            )


MAX_ACTORS = 4096
RUN_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,99}")
"""a run's name is a folder under runs/ and a zenoh key segment: no slashes, wildcards or dots first"""


def _training_sim() -> SimConfig:
    return replace(SimConfig(), state=StateConfig(image_size_px=128))


@dataclass(frozen=True)
class RunConfig:
    """The resolved config saved beside each run's checkpoints."""

    sim: SimConfig = field(default_factory=_training_sim)
    """the env; training renders 128 px images (the paper's 224 costs 3x on a CPU)"""
    learner: LearnerConfig = field(default_factory=LearnerConfig)
    schedule: ScheduleConfig = field(default_factory=ScheduleConfig)
    actors: ActorsConfig = field(default_factory=ActorsConfig)
    learner_loop: LearnerLoopConfig = field(default_factory=LearnerLoopConfig)
    transport: TransportConfig = field(default_factory=TransportConfig)
    """the learner's section: where it listens; actors connect to `actor_transport`"""
    actor_transport: TransportConfig = field(default_factory=TransportConfig)
    run_name: str = "l2e"
    seed: int = 0

    def __post_init__(self) -> None:
        check_run_name(self.run_name)
        if not 0 <= self.seed < 2**32:
            raise ValueError(f"seed must be in [0, 2**32), got {self.seed}")

        in_flight = self.actors.count * self.actors.window
        if in_flight > self.learner_loop.queue_capacity:
            raise ValueError(
                f"actors.count x actors.window = {in_flight} rollouts may be in flight, more than "
                f"learner_loop.queue_capacity ({self.learner_loop.queue_capacity}): a full queue "
                "stalls zenoh and closes the actors' links; raise the capacity or lower the window"
            )
        drawn, read = self.sim.state.path_in_image, self.learner.model.path_channel
        if drawn != read:
            raise ValueError(
                f"sim.state.path_in_image is {drawn} but learner.model.path_channel is {read}: "
                "set both, or neither"
            )
        merged, kept = self.learner.sac.merge_held_goal, self.actors.keep_goal
        if merged and kept != "reached":
            raise ValueError(
                f"learner.sac.merge_held_goal needs actors.keep_goal: reached (got '{kept}'): "
                "only then is a second with the goal held not a decision"
            )
        filled, read = self.sim.state.tour_features, self.learner.model.tour_features
        if filled != read:
            raise ValueError(
                f"sim.state.tour_features is {filled} but learner.model.tour_features is {read}: "
                "set both, or neither"
            )


def seeded_learner(config: RunConfig) -> LearnerConfig:
    """The learner's section with its seed: its own if set, else the run's (one field sets both)."""
    if config.learner.seed is not None:
        return config.learner
    return replace(config.learner, seed=config.seed)


def check_run_name(name: str) -> str:
    """A run name (or --run-id): letters, digits, `_`, `-`, `.`, not first; at most 100."""
    if not isinstance(name, str) or not RUN_NAME.fullmatch(name):
        raise ValueError(
            f"run name {name!r} must be 1-100 letters, digits, '_', '-' or '.' (not first): "
            "it names a folder under runs/ and the run's zenoh keys"
        )
    return name


def default_config_path() -> Path:
    """The built-in default run (l2e/runs/default.yaml, installed with the package)."""
    return Path(str(resources.files("l2e") / "runs" / "default.yaml"))


def load_run_config(
    path: str | Path | None = None, sets: list[str] | tuple[str, ...] = ()
) -> RunConfig:
    """The one resolver: RunConfig's defaults, the file (the built-in default if none) with its
    `base:` chain, then `--set section.key=value` flags."""
    return load_config(RunConfig(), path or default_config_path(), sets)


def pins_no_port(config: RunConfig) -> bool:
    """Peer to peer with neither a listen nor a connect endpoint: `l2e launch` picks the port."""
    learner, actors = config.transport, config.actor_transport
    return (
        learner.mode == "peer" and not learner.listen and not learner.connect
        and actors.mode == "peer" and not actors.listen and not actors.connect
    )  # fmt: skip


def with_free_port(config: RunConfig, host: str = "127.0.0.1") -> RunConfig:
    """The learner listens on a port the OS has just handed out on `host`; the actors connect to
    it. (The port is free when chosen; the learner binds it a moment later.)"""
    with socket.socket() as probe:
        probe.bind((host, 0))
        port = probe.getsockname()[1]
    endpoint = f"tcp/{host}:{port}"
    return replace(
        config,
        transport=replace(config.transport, listen=(endpoint,)),
        actor_transport=replace(config.actor_transport, connect=(endpoint,)),
    )
