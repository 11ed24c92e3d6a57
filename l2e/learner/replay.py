"""ReplayBuffer: a numpy ring buffer of compact transitions (palette-index images), uniform sampling.

The next observation's mask is stored too, so the soft target uses only viewpoints valid there.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from l2e.common.spec import OBS_KEYS, Batch, ObservationSpec
from l2e.learner.nstep import HeldGoalWindow, NStepWindow, Transition


class ReplayBuffer:
    """Fixed capacity; the oldest transitions are overwritten.

    buffer = ReplayBuffer(capacity=20_000, image_size_px=128, max_viewpoints=32)
    buffer.add(obs, action, reward, next_obs, done)        # one transition, or
    buffer.add_batch(batch)                                # many (from an actor)
    batch = buffer.sample(128, rng)
    """

    def __init__(self, capacity: int, image_size_px: int, max_viewpoints: int) -> None:
        if capacity < 1:
            raise ValueError(f"replay capacity must be at least 1, got {capacity}")
        self.capacity = capacity
        spec = ObservationSpec(image_size_px, max_viewpoints)
        self.obs = spec.zeros(capacity)
        self.next_obs = spec.zeros(capacity)
        self.action = np.zeros(capacity, np.int64)
        self.reward = np.zeros(capacity, np.float32)
        self.done = np.zeros(capacity, np.float32)
        self.horizon = np.ones(capacity, np.float32)
        self.size = 0
        self._cursor = 0

    @property
    def nbytes(self) -> int:
        arrays = [*self.obs.values(), *self.next_obs.values(), self.action, self.reward, self.done]
        arrays.append(self.horizon)
        return sum(a.nbytes for a in arrays)

    def __len__(self) -> int:
        return self.size

    def add(self, obs, action: int, reward: float, next_obs, done: bool, horizon: int = 1) -> None:
        k = self._cursor
        for key in OBS_KEYS:
            self.obs[key][k] = obs[key]
            self.next_obs[key][k] = next_obs[key]
        self.action[k], self.reward[k], self.done[k] = action, reward, float(done)
        self.horizon[k] = horizon
        self._cursor = (k + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def add_batch(self, batch: Batch, window: NStepWindow | HeldGoalWindow | None = None) -> None:
        """Add a batch in order; through `window` (one per actor) as multi-step transitions."""
        for step in transitions(batch):
            for t in window.push(step) if window is not None else [step]:
                self.add(t.obs, t.action, t.reward, t.next_obs, t.done, t.horizon)

    def sample(self, batch_size: int, rng: np.random.Generator) -> Batch:
        assert self.size > 0, "sample() from an empty replay buffer"
        index = rng.integers(0, self.size, size=batch_size)
        return Batch(
            obs={k: v[index] for k, v in self.obs.items()},
            action=self.action[index],
            reward=self.reward[index],
            next_obs={k: v[index] for k, v in self.next_obs.items()},
            done=self.done[index],
            horizon=self.horizon[index],
        )

    # --- resuming ---------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """The filled part, oldest first, uncompressed .npy arrays in one .npz, written atomically
        (0600)."""
        path = Path(path)
        arrays = {
            "action": self.action,
            "reward": self.reward,
            "done": self.done,
            "horizon": self.horizon,
        }
        arrays |= {f"obs.{k}": v for k, v in self.obs.items()} | {
            f"next_obs.{k}": v for k, v in self.next_obs.items()
        }
        handle, temp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
        with os.fdopen(handle, "wb") as out:
            # a full ring starts at the cursor: roll it so the file runs oldest to newest
            shift = -self._cursor if self.size == self.capacity else 0
            np.savez(
                out,
                size=self.size,
                **{k: np.roll(v[: self.size], shift, axis=0) for k, v in arrays.items()},
            )
        os.replace(temp, path)
        return path

    def load(self, path: str | Path) -> int:
        """Refill from `save`'s file (no pickles) with the newest transitions that fit; returns how
        many. Raises ValueError for
        a file whose arrays do not match this buffer's shapes."""
        with np.load(path, allow_pickle=False) as saved:
            size = int(saved["size"])
            keep = min(size, self.capacity)
            targets = {
                "action": self.action,
                "reward": self.reward,
                "done": self.done,
                "horizon": self.horizon,
            }
            targets |= {f"obs.{k}": v for k, v in self.obs.items()}
            targets |= {f"next_obs.{k}": v for k, v in self.next_obs.items()}
            for name, target in targets.items():
                source = saved[name]
                if (
                    source.shape[1:] != target.shape[1:]
                    or source.dtype != target.dtype
                    or len(source) != size
                ):
                    raise ValueError(
                        f"{path}: {name} is {source.dtype}{source.shape}, expected {target.dtype}{target.shape}"
                    )
                target[:keep] = source[size - keep :]
            self.size, self._cursor = keep, keep % self.capacity
        return keep


def transitions(batch: Batch):
    """The batch's rows as 1-step Transitions, in order."""
    for n in range(len(batch.action)):
        yield Transition(
            {k: v[n] for k, v in batch.obs.items()},
            int(batch.action[n]),
            float(batch.reward[n]),
            {k: v[n] for k, v in batch.next_obs.items()},
            bool(batch.done[n]),
        )
