"""The network both sides share (Sec. II-D): image encoder + robot MLP -> world feature; a scoring
net per head over [world feature, viewpoint feature] for each of the K viewpoints.

K is a batch-like dimension: each viewpoint is scored by the same MLP, so the scores permute with
the viewpoints and any K works. Only the valid (unmasked) viewpoints are run through the MLP.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn
from torch.nn import functional as F

from l2e.explore.state import (
    BASE_VIEWPOINT_FEATURES,
    PALETTE_RGB,
    ROBOT_FEATURES,
    VIEWPOINT_FEATURES,
)

MASKED_LOGIT = -1e8
"""finite, so softmax gives exactly 0 and p * log p stays 0 (no NaN) for padded viewpoints"""


@dataclass(frozen=True)
class ModelConfig:
    """Network sizes; the defaults are sized for CPU training."""

    encoder: str = "small_cnn"
    """`small_cnn` (CPU default) or `efficientnet_b0` (the paper's; needs efficientnet-pytorch)"""
    image_feature_dim: int = 256
    robot_feature_dim: int = 64
    hidden_dim: int = 256
    """the scoring net's two hidden layers; the paper's 512 runs 6.5 SAC updates/s at batch 128
    on 2 CPU cores against 9.4 for 256 (bench/learner_speed.py), so 256 is the CPU default"""
    cnn_channels: tuple[int, ...] = (16, 32, 64, 64)
    viewpoint_features: int = BASE_VIEWPOINT_FEATURES
    """how many leading columns of the viewpoint features the scoring net reads: 17 (NF+IG's
    score included), or all 22 with the lookahead columns (l2e.explore.state)"""

    def __post_init__(self) -> None:
        if self.encoder not in ("small_cnn", "efficientnet_b0"):
            raise ValueError(f"unknown encoder '{self.encoder}' (small_cnn or efficientnet_b0)")
        if not 1 <= self.viewpoint_features <= VIEWPOINT_FEATURES:
            raise ValueError(
                f"viewpoint_features must be in 1..{VIEWPOINT_FEATURES}, "
                f"got {self.viewpoint_features}"
            )


class SmallCNN(nn.Module):
    """Strided convolutions; global average and max pooling of every stage (multi-stage pooling)."""

    def __init__(self, channels: tuple[int, ...], out_dim: int) -> None:
        super().__init__()
        # a 4x4 patchifying first layer: a map pixel is a few cells, and the cost is 4x lower
        layers = [nn.Conv2d(3, channels[0], 4, stride=4)]
        for previous, width in zip(channels[:-1], channels[1:], strict=True):
            layers.append(nn.Conv2d(previous, width, 3, stride=2, padding=1))
        self.stages = nn.ModuleList(layers)
        self.project = nn.Linear(2 * sum(channels), out_dim)

    def forward(self, rgb_BCHW: torch.Tensor) -> torch.Tensor:
        pooled, x = [], rgb_BCHW
        for stage in self.stages:
            x = F.relu(stage(x))
            pooled += [x.mean(dim=(2, 3)), x.amax(dim=(2, 3))]
        return F.relu(self.project(torch.cat(pooled, dim=1)))


class EfficientNetB0(nn.Module):
    """The paper's backbone, untrained (BC pretrains it); pooled features of several blocks."""

    def __init__(self, out_dim: int) -> None:
        super().__init__()
        try:
            from efficientnet_pytorch import EfficientNet
        except ImportError as error:
            raise ValueError(
                "encoder 'efficientnet_b0' needs `pip install efficientnet-pytorch`"
            ) from error
        self.net = EfficientNet.from_name("efficientnet-b0")
        self.project = nn.Linear(16 + 24 + 40 + 112 + 320 + 1280, out_dim)

    def forward(self, rgb_BCHW: torch.Tensor) -> torch.Tensor:
        endpoints = self.net.extract_endpoints(rgb_BCHW)
        pooled = [endpoints[f"reduction_{k}"].mean(dim=(2, 3)) for k in range(1, 7)]
        return F.relu(self.project(torch.cat(pooled, dim=1)))


class WorldEncoder(nn.Module):
    """Image (palette indices) + robot features -> the world feature vector."""

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        self.image = (
            SmallCNN(config.cnn_channels, config.image_feature_dim)
            if config.encoder == "small_cnn"
            else EfficientNetB0(config.image_feature_dim)
        )
        self.robot = nn.Sequential(
            nn.Linear(ROBOT_FEATURES, config.robot_feature_dim),
            nn.ReLU(),
            nn.Linear(config.robot_feature_dim, config.robot_feature_dim),
            nn.ReLU(),
        )
        self.register_buffer("palette", torch.tensor(PALETTE_RGB, dtype=torch.float32) / 255.0)
        self.out_dim = config.image_feature_dim + config.robot_feature_dim

    def forward(self, image_BHW: torch.Tensor, robot_BF: torch.Tensor) -> torch.Tensor:
        rgb = self.palette[image_BHW.long()].permute(0, 3, 1, 2)  # expand palette indices to RGB
        return torch.cat([self.image(rgb), self.robot(robot_BF)], dim=1)


class ScoringHead(nn.Module):
    """One score per viewpoint from [world feature, viewpoint feature], 2 hidden ReLU layers."""

    def __init__(self, world_dim: int, hidden_dim: int, viewpoint_features: int) -> None:
        super().__init__()
        self.viewpoint_features = viewpoint_features
        self.net = nn.Sequential(
            nn.Linear(world_dim + viewpoint_features, hidden_dim),
            nn.ReLU(),
            nn.Linear(hidden_dim, hidden_dim),
            nn.ReLU(),
            nn.Linear(hidden_dim, 1),
        )

    def forward(self, world_BW, viewpoints_BKF, mask_BK) -> torch.Tensor:
        """Scores (B, K); masked entries are 0 and never computed."""
        b, k, _ = viewpoints_BKF.shape
        batch_index, slot_index = mask_BK.nonzero(as_tuple=True)
        read = viewpoints_BKF[batch_index, slot_index, : self.viewpoint_features]
        rows = torch.cat([world_BW[batch_index], read], dim=1)
        scores = world_BW.new_zeros(b, k)
        scores[batch_index, slot_index] = self.net(rows).squeeze(1)
        return scores


class L2EModel(nn.Module):
    """Encoder, policy head and twin Q heads.

    world = model.world(obs)                      # (B, W)
    logits = model.policy_logits(world, obs)      # (B, K), masked entries at MASKED_LOGIT
    q1, q2 = model.q_values(world, obs)           # (B, K) each
    """

    def __init__(self, config: ModelConfig | None = None) -> None:
        super().__init__()
        self.config = config or ModelConfig()
        self.encoder = WorldEncoder(self.config)
        self.policy, self.qf1, self.qf2 = self._head(), self._head(), self._head()

    def world(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        return self.encoder(obs["image"], obs["robot"])

    def policy_logits(self, world_BW, obs) -> torch.Tensor:
        mask = obs["action_mask"].bool()
        scores = self.policy(world_BW, obs["viewpoints"], mask)
        return scores.masked_fill(~mask, MASKED_LOGIT)

    def q_values(self, world_BW, obs) -> tuple[torch.Tensor, torch.Tensor]:
        mask = obs["action_mask"].bool()
        return self.qf1(world_BW, obs["viewpoints"], mask), self.qf2(
            world_BW, obs["viewpoints"], mask
        )

    def reset_heads(self, policy: bool = True) -> None:
        """Sec. II-E: after behaviour cloning only the encoder is kept; heads start afresh (the
        critics always, the policy unless `policy` is False)."""
        device = next(self.parameters()).device
        if policy:
            self.policy = self._head().to(device)
        self.qf1, self.qf2 = self._head().to(device), self._head().to(device)

    def _head(self) -> ScoringHead:
        return ScoringHead(
            self.encoder.out_dim, self.config.hidden_dim, self.config.viewpoint_features
        )


def masked_policy(logits_BK: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(probs, log_probs); masked entries have probability exactly 0."""
    return F.softmax(logits_BK, dim=1), F.log_softmax(logits_BK, dim=1)


def obs_to_torch(obs: dict, device: str | torch.device = "cpu") -> dict[str, torch.Tensor]:
    """A single observation (numpy, unbatched) or a batch, as tensors with a batch dimension."""
    out = {}
    for key, value in obs.items():
        tensor = torch.as_tensor(value, device=device)
        if tensor.dim() == {"image": 2, "robot": 1, "viewpoints": 2, "action_mask": 1}[key]:
            tensor = tensor.unsqueeze(0)
        out[key] = tensor.float() if key in ("robot", "viewpoints") else tensor
    return out
