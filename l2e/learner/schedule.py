"""UpdateSchedule: when the learner updates, for serial and distributed training alike.

schedule = UpdateSchedule(updates_per_step=1.0, min_replay=256)
for _ in range(schedule.due(sac_env_steps, learner.sac_updates, len(learner.replay))):
    learner.sac_step()
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class UpdateSchedule:
    """`updates_per_step` SAC updates per SAC environment step, none before the replay holds
    `min_replay` transitions (after a resume the replay starts empty, so it fills again first)."""

    updates_per_step: float
    min_replay: int

    def __post_init__(self) -> None:
        if not self.updates_per_step > 0:
            raise ValueError(f"updates_per_step must be positive, got {self.updates_per_step}")
        if self.min_replay < 1:
            raise ValueError(f"min_replay must be at least 1, got {self.min_replay}")

    def due(self, sac_env_steps: int, sac_updates: int, replay_size: int) -> int:
        """Updates owed to the data so far (0 when the learner has caught up)."""
        if replay_size < self.min_replay:
            return 0
        return max(int(sac_env_steps * self.updates_per_step) - sac_updates, 0)
