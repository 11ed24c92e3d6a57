"""The Batch of transitions the actors, the messages and the replay share, and the observation
spec they all check it against (defined with the state features, in `l2e.explore.state`).

    spec = ObservationSpec(image_size_px=128, max_viewpoints=32)
    spec.shapes["viewpoints"]       # ((32, 24), np.float32)
    spec.check(states, leading=n)   # raises ValueError naming the first bad array
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from l2e.explore.state import OBS_KEYS, ObservationSpec

__all__ = ["OBS_KEYS", "Batch", "ObservationSpec"]


@dataclass
class Batch:
    """Transitions with a leading batch axis; `obs`/`next_obs` hold the OBS_KEYS."""

    obs: dict[str, np.ndarray]
    action: np.ndarray
    reward: np.ndarray
    next_obs: dict[str, np.ndarray]
    done: np.ndarray
    """1.0 where the episode ended (terminated or at the time budget): no bootstrap"""
    horizon: np.ndarray | None = None
    """decisions from obs to next_obs (n-step returns); None means 1 everywhere"""

    def __len__(self) -> int:
        return len(self.action)
