"""Learner: replay, behaviour cloning then discrete SAC updates, weights and checkpoints.

It does not know how transitions arrive: the serial run and the learner process both call `add`
with the Batch of a decoded Rollout.

    learner = Learner(config, image_size_px=128, max_viewpoints=32)
    learner.add_demonstrations(batch)     # the expert's transitions (NF unless bc.expert), also in replay
    metrics = learner.bc_step()           # ... then learner.finish_bc()
    metrics = learner.sac_step()
    weights = learner.weights()           # Weights(version, state) for the actors
"""

from __future__ import annotations

import copy
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from l2e.common.config import check_ranges
from l2e.common.messages import Weights, policy_state
from l2e.common.model import L2EModel, ModelConfig
from l2e.common.policy import TEMPERATURE_KEY
from l2e.common.spec import Batch
from l2e.learner.bc import BCConfig, bc_agreement, bc_loss
from l2e.learner.nstep import HeldGoalWindow, NStepWindow
from l2e.learner.replay import ReplayBuffer
from l2e.learner.sac import SAC_METRICS, SACConfig, polyak_update, sac_losses

SAC_STEP_METRICS = (*SAC_METRICS, "losses/critic_warmup")
"""the names `Learner.sac_step` reports"""


@dataclass(frozen=True)
class LearnerConfig:
    """Everything the learner needs; the actors never see it."""

    model: ModelConfig = field(default_factory=ModelConfig)
    sac: SACConfig = field(default_factory=SACConfig)
    bc: BCConfig = field(default_factory=BCConfig)
    replay_capacity: int = 20_000
    """transitions kept; the bytes this takes are printed at start"""
    pretrain: bool = True
    """False skips behaviour cloning (Table II's `no pretraining`: a random encoder)"""
    seed: int | None = None
    """None: the run's seed (RunConfig.seed, through runs.run_config.seeded_learner; 0 for a
    Learner on its own)"""
    threads: int = 2
    device: str = "cpu"
    """where the networks train: `cpu`, or `cuda` / `cuda:N` (the replay stays in host memory;
    each sampled batch goes to the device from pinned memory)"""
    compile: bool = False
    """torch.compile the image encoder (in place, so checkpoints keep their names): its gradient
    pass runs about 1.4x faster on a CPU, after a compile of about 30 s that inductor caches on
    disk for the next run (bench/learner_speed.py)"""

    def __post_init__(self) -> None:
        check_ranges(self, "learner", replay_capacity=(1, 1 << 26), threads=(1, 1024))
        if self.seed is not None and not 0 <= self.seed < 2**32:
            raise ValueError(f"learner.seed must be in [0, 2**32), got {self.seed}")
        kind, _, index = self.device.partition(":")
        if kind not in ("cpu", "cuda") or (index and not (kind == "cuda" and index.isdigit())):
            raise ValueError(f"learner.device must be cpu, cuda or cuda:N, got '{self.device}'")


def to_tensors(batch: Batch, device: torch.device | None = None) -> dict:
    """A sampled batch as tensors on `device` (from pinned memory for a GPU)."""
    cuda = device is not None and device.type == "cuda"

    def tensor(array):
        out = torch.from_numpy(np.ascontiguousarray(array))
        return out.pin_memory().to(device, non_blocking=True) if cuda else out

    def obs(d):
        return {k: tensor(v) for k, v in d.items()}

    return {
        "obs": obs(batch.obs),
        "next_obs": obs(batch.next_obs),
        "action": tensor(batch.action),
        "reward": tensor(batch.reward),
        "done": tensor(batch.done),
        **({} if batch.horizon is None else {"horizon": tensor(batch.horizon)}),
    }


class Learner:
    def __init__(
        self,
        config: LearnerConfig,
        image_size_px: int,
        max_viewpoints: int,
        held_goal_steps: int | None = None,
    ) -> None:
        """`held_goal_steps`: with learner.sac.merge_held_goal, the most steps one merged
        transition spans (actors.recheck_decisions: the actors draw again after so many)."""
        self.config = config
        self.held_goal_steps = held_goal_steps
        seed = 0 if config.seed is None else config.seed  # RunConfig fills in the run's seed
        torch.manual_seed(seed)
        torch.set_num_threads(config.threads)
        self.rng = np.random.default_rng(seed)
        self.device = torch.device(config.device)
        if self.device.type == "cuda" and not torch.cuda.is_available():
            raise ValueError(f"learner.device is '{config.device}' but torch finds no CUDA device")
        self.model = L2EModel(config.model).to(self.device)
        if config.compile:
            self.model.encoder.image.compile()
        self.replay = ReplayBuffer(config.replay_capacity, image_size_px, max_viewpoints)
        self.demos = ReplayBuffer(config.replay_capacity, image_size_px, max_viewpoints)
        self.holdout = ReplayBuffer(config.replay_capacity, image_size_px, max_viewpoints)
        self._windows: dict[int, NStepWindow | HeldGoalWindow] = {}
        self.bc_optimizer = torch.optim.Adam(self.model.parameters(), lr=config.bc.lr, foreach=True)
        self.version = 0
        self.bc_updates = 0
        self.sac_updates = 0
        self.phase = "bc" if config.pretrain else "sac"
        if not config.pretrain:
            self._start_sac()

    # --- data ------------------------------------------------------------------------------
    def add(self, batch: Batch, source: int = 0) -> None:
        """Transitions of one actor (`source`), in the order it stepped them."""
        self.replay.add_batch(batch, self._window(source))

    def add_demonstrations(self, batch: Batch, holdout: bool = False, source: int = 0) -> None:
        """Expert transitions: cloned in the BC phase, and kept in replay for SAC."""
        (self.holdout if holdout else self.demos).add_batch(batch)
        # the expert decides every second: its steps are never merged as held goals
        window = None if self.config.sac.merge_held_goal else self._window(source)
        self.replay.add_batch(batch, window)

    def _window(self, source: int) -> NStepWindow | HeldGoalWindow | None:
        c = self.config.sac
        if c.n_step == 1 and not c.merge_held_goal:
            return None
        if source not in self._windows:
            self._windows[source] = (
                HeldGoalWindow(c.gamma, self.held_goal_steps)
                if c.merge_held_goal
                else NStepWindow(c.n_step, c.gamma)
            )
        return self._windows[source]

    # --- behaviour cloning -----------------------------------------------------------------
    def bc_step(self) -> dict:
        assert self.phase == "bc", "bc_step() after finish_bc()"
        batch = to_tensors(self.demos.sample(self.config.bc.batch_size, self.rng), self.device)
        loss, agreement = bc_loss(self.model, batch["obs"], batch["action"])
        self.bc_optimizer.zero_grad()
        loss.backward()
        self.bc_optimizer.step()
        self.bc_updates += 1
        return {"bc/loss": loss.item(), "bc/train_agreement": agreement.item()}

    def holdout_agreement(self) -> float | None:
        if len(self.holdout) == 0:
            return None
        n = len(self.holdout)
        obs = {k: torch.from_numpy(v[:n]).to(self.device) for k, v in self.holdout.obs.items()}
        action = torch.from_numpy(self.holdout.action[:n]).to(self.device)
        return bc_agreement(self.model, obs, action)

    def finish_bc(self) -> None:
        """Keep the pretrained encoder, re-initialize the heads (Sec. II-E; the policy head is
        kept with bc.keep_policy_head), start SAC."""
        self.model.reset_heads(policy=not self.config.bc.keep_policy_head)
        self._start_sac()

    # --- SAC -------------------------------------------------------------------------------
    def _start_sac(self) -> None:
        c = self.config.sac
        self.phase = "sac"
        self.target = copy.deepcopy(self.model).requires_grad_(False)
        if self.config.compile:
            self.target.encoder.image.compile()
        critic_params = [
            *self.model.encoder.parameters(),
            *self.model.qf1.parameters(),
            *self.model.qf2.parameters(),
        ]
        self.critic_optimizer = torch.optim.Adam(critic_params, lr=c.critic_lr, foreach=True)
        self.actor_optimizer = torch.optim.Adam(
            self.model.policy.parameters(), lr=c.actor_lr, foreach=True
        )
        self.log_alpha = torch.tensor(
            float(np.log(c.initial_alpha)), requires_grad=True, device=self.device
        )
        self.alpha_optimizer = torch.optim.Adam([self.log_alpha], lr=c.alpha_lr, foreach=True)

    def sac_step(self) -> dict:
        assert self.phase == "sac", "call finish_bc() before sac_step()"
        c = self.config.sac
        batch = to_tensors(self.replay.sample(c.batch_size, self.rng), self.device)
        qf_loss, actor_loss, alpha_loss, metrics = sac_losses(
            self.model, self.target, self.log_alpha, batch, c
        )
        self.critic_optimizer.zero_grad()
        qf_loss.backward()
        self.critic_optimizer.step()
        warming_up = self.sac_updates < c.critic_warmup_updates
        metrics["losses/critic_warmup"] = float(warming_up)
        if not warming_up:
            self.actor_optimizer.zero_grad()
            actor_loss.backward()
            self.actor_optimizer.step()
        if alpha_loss is not None and not warming_up:
            self.alpha_optimizer.zero_grad()
            alpha_loss.backward()
            self.alpha_optimizer.step()
        polyak_update(self.model, self.target, c.tau)
        self.sac_updates += 1
        return metrics

    # --- weights and checkpoints -----------------------------------------------------------
    def weights(self) -> Weights:
        """The acting part (encoder + policy head) under a new version number."""
        self.version += 1
        return Weights(self.version, policy_state(self.model))

    def save(self, path: str | Path, extra: dict | None = None) -> Path:
        """Everything to resume: model, target, optimizers, counters (written atomically)."""
        state = self._acting_state(extra)
        if self.phase == "bc":
            state["bc_optimizer"] = self.bc_optimizer.state_dict()
        if self.phase == "sac":
            state |= {
                "target": self.target.state_dict(),
                "log_alpha": self.log_alpha.detach().clone(),
                "critic_optimizer": self.critic_optimizer.state_dict(),
                "actor_optimizer": self.actor_optimizer.state_dict(),
                "alpha_optimizer": self.alpha_optimizer.state_dict(),
            }
        return atomic_save(state, path)

    def save_policy(self, path: str | Path, extra: dict | None = None) -> Path:
        """An acting-only copy (model and config, no optimizers or target): epoch snapshots."""
        return atomic_save(self._acting_state(extra), path)

    def _acting_state(self, extra: dict | None) -> dict:
        return {key: getattr(self, key) for key in ACTING_KEYS[1:]} | {
            "model": self.model.state_dict(),
            "extra": extra or {},
        }

    def load(self, path: str | Path) -> dict:
        state = torch.load(path, map_location="cpu", weights_only=True)
        self.model.load_state_dict(state["model"])
        self.version, self.bc_updates, self.sac_updates = (
            state["version"],
            state["bc_updates"],
            state["sac_updates"],
        )
        if state["phase"] == "bc" and "bc_optimizer" in state:
            self.bc_optimizer.load_state_dict(state["bc_optimizer"])
        if state["phase"] == "sac":
            self._start_sac()
            self.target.load_state_dict(state["target"])
            with torch.no_grad():
                self.log_alpha.copy_(state["log_alpha"])
            self.critic_optimizer.load_state_dict(state["critic_optimizer"])
            self.actor_optimizer.load_state_dict(state["actor_optimizer"])
            self.alpha_optimizer.load_state_dict(state["alpha_optimizer"])
        return state["extra"]


def atomic_save(state: dict, path: str | Path) -> Path:
    """torch.save to a temp file beside `path`, then rename over it: a crash leaves the old file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    os.close(handle)
    torch.save(state, temp)
    os.replace(temp, path)
    return path


ACTING_KEYS = ("model", "phase", "version", "bc_updates", "sac_updates")
"""what a PolicyPlanner reads from a checkpoint, besides the config in `extra`"""
ACTING_EXTRA_KEYS = (TEMPERATURE_KEY,)
"""what else of `extra` it reads: the sampling temperature model selection chose"""


def acting_copy(state: dict) -> dict:
    """The part of a training checkpoint a PolicyPlanner needs."""
    extra = state.get("extra", {})
    kept = {k: extra[k] for k in ACTING_EXTRA_KEYS if k in extra}
    return {k: state[k] for k in ACTING_KEYS if k in state} | {
        "extra": {"config": extra.get("config", {})} | kept
    }


def epoch_snapshot(run_dir: str | Path, epoch: int) -> Path:
    """Where the acting-only policy after SAC epoch `epoch` is kept, for `l2e pick-epoch`."""
    return Path(run_dir) / "epochs" / f"epoch-{epoch:03d}.pt"
