"""The network both sides share (Sec. II-D): image encoder + robot MLP -> world feature; a scoring
net per head over [world feature, viewpoint feature] for each of the K viewpoints.

K is a batch-like dimension: each viewpoint is scored by the same MLP, so the scores permute with
the viewpoints and any K works. Only the valid (unmasked) viewpoints are run through the MLP.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import torch
from torch import nn
from torch.nn import functional as F

from l2e.explore.state import (
    BASE_VIEWPOINT_FEATURES,
    PALETTE_MASK,
    PALETTE_RGB,
    PATH_BIT,
    POSITION_COLUMNS,
    ROBOT_FEATURES,
    TOUR_COLUMNS,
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
    local_features: bool = False
    """also give each viewpoint's score the encoder's first three feature maps sampled where the
    viewpoint is in the image: what the map looks like around it, which global pooling loses"""
    path_channel: bool = False
    """read the image's path bit (`StateConfig.path_in_image`) as a fourth input channel"""
    tour_features: bool = False
    """also read the tour columns of the viewpoint features (`StateConfig.tour_features` fills
    them): each viewpoint's place on the shortest tour and the cost of going there first, which
    a network scoring one viewpoint at a time cannot work out"""

    scoring: str = "mlp"
    """`mlp`: each viewpoint scored on its own features and the world vector (the paper's scoring
    net); `attention`: the viewpoints first attend to each other (a small transformer encoder over
    the viewpoint tokens, ARiADNE-style), so a score can depend on the other viewpoints: where they
    are, how many lie beyond this one"""
    token_dim: int = 64
    """`attention` only: the width of a viewpoint token"""
    attention_layers: int = 2
    attention_heads: int = 4
    attention_relative: bool = False
    """`attention` only: each head also adds a learned bias to its attention logits from the two
    viewpoints' relative position (their offset and distance in metres, from the forward/left
    columns): ARiADNE's attention reads the graph's geometry the same way. Without it a token
    must work out from its own features where the others lie"""

    def __post_init__(self) -> None:
        if self.scoring not in ("mlp", "attention"):
            raise ValueError(f"unknown scoring '{self.scoring}' (mlp or attention)")
        if self.scoring == "attention":
            if self.token_dim < 1 or self.attention_layers < 1 or self.attention_heads < 1:
                raise ValueError(
                    "token_dim, attention_layers and attention_heads must be at least 1, got "
                    f"{self.token_dim}, {self.attention_layers}, {self.attention_heads}"
                )
            if self.token_dim % self.attention_heads:
                raise ValueError(
                    f"token_dim ({self.token_dim}) must be a multiple of attention_heads "
                    f"({self.attention_heads})"
                )
        if self.attention_relative and self.scoring != "attention":
            raise ValueError("attention_relative needs scoring 'attention'")
        if self.encoder not in ("small_cnn", "efficientnet_b0"):
            raise ValueError(f"unknown encoder '{self.encoder}' (small_cnn or efficientnet_b0)")
        if not 1 <= self.viewpoint_features <= POSITION_COLUMNS.start:
            raise ValueError(
                f"viewpoint_features must be in 1..{POSITION_COLUMNS.start}, "
                f"got {self.viewpoint_features}"
            )
        if (self.local_features or self.path_channel) and self.encoder != "small_cnn":
            raise ValueError("local_features and path_channel need encoder 'small_cnn'")

    @property
    def local_dim(self) -> int:
        return sum(self.cnn_channels[:LOCAL_STAGES]) if self.local_features else 0


LOCAL_STAGES = 3
"""the stages sampled for local features: 4, 8 and 16 px per cell at stride 4, 8, 16"""


class WorldFeatures(NamedTuple):
    """What the encoder gives the heads: one vector per state, and with `local_features` one per
    viewpoint slot (B, K, L)."""

    vector: torch.Tensor
    local: torch.Tensor | None = None

    def detach(self) -> WorldFeatures:
        return WorldFeatures(
            self.vector.detach(), None if self.local is None else self.local.detach()
        )


class _SpatialMax(torch.autograd.Function):
    """`x.amax(dim=(2, 3))` of a channels-last map, reduced on a contiguous copy.

    The convolutions hand on channels-last maps (the colours are channels-last), and torch's max
    over a 16-channel channels-last map takes a slow reduction (2.1 ms at batch 128, 24 x 24),
    3x slower than on a contiguous copy. The gradient is amax's own, computed here on the
    channels-last input so that it keeps the layout the convolutions' gradient pass expects:
    `grad / ties * (x == max)`, the same bits as `x.amax`'s (tests/common/test_model.py). Autograd
    then adds the map's three gradients (max, mean, next stage) in another order than with
    `x.amax`, so training drifts from the plain op in the last bits (docs/learning.md)."""

    @staticmethod
    def forward(ctx, x_BCHW: torch.Tensor) -> torch.Tensor:
        peak_BC = x_BCHW.contiguous().amax(dim=(2, 3))
        ctx.save_for_backward(x_BCHW, peak_BC)
        return peak_BC

    @staticmethod
    def backward(ctx, grad_BC: torch.Tensor) -> torch.Tensor:
        x_BCHW, peak_BC = ctx.saved_tensors
        at_peak = x_BCHW == peak_BC[:, :, None, None]
        ties = at_peak.contiguous().sum(dim=(2, 3), keepdim=True)
        return grad_BC[:, :, None, None] / ties * at_peak


def spatial_max(x_BCHW: torch.Tensor) -> torch.Tensor:
    """The max of each channel over the map (B, C); see _SpatialMax."""
    return _SpatialMax.apply(x_BCHW)


class SmallCNN(nn.Module):
    """Strided convolutions; global average and max pooling of every stage (multi-stage pooling)."""

    def __init__(self, channels: tuple[int, ...], out_dim: int, in_channels: int = 3) -> None:
        super().__init__()
        # a 4x4 patchifying first layer: a map pixel is a few cells, and the cost is 4x lower
        layers = [nn.Conv2d(in_channels, channels[0], 4, stride=4)]
        for previous, width in zip(channels[:-1], channels[1:], strict=True):
            layers.append(nn.Conv2d(previous, width, 3, stride=2, padding=1))
        self.stages = nn.ModuleList(layers)
        self.project = nn.Linear(2 * sum(channels), out_dim)

    def forward(self, rgb_BCHW: torch.Tensor, positions_BK2: torch.Tensor | None = None):
        """(B, out_dim) and, given positions (row, column in 0-1), the first LOCAL_STAGES maps
        sampled there (B, K, L); else None."""
        pooled, local, x = [], [], rgb_BCHW
        # grid_sample wants (x = column, y = row) in -1..1
        grid = None if positions_BK2 is None else (positions_BK2.flip(-1) * 2 - 1).unsqueeze(2)
        for index, stage in enumerate(self.stages):
            x = F.relu(stage(x))
            peak = spatial_max(x) if index == 0 else x.amax(dim=(2, 3))
            pooled += [x.mean(dim=(2, 3)), peak]
            if grid is not None and index < LOCAL_STAGES:
                sampled = F.grid_sample(x, grid, mode="bilinear", align_corners=False)
                local.append(sampled.squeeze(3).transpose(1, 2))  # (B, K, C)
        vector = F.relu(self.project(torch.cat(pooled, dim=1)))
        return vector, (torch.cat(local, dim=2) if local else None)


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

    def forward(self, rgb_BCHW: torch.Tensor, positions_BK2: torch.Tensor | None = None):
        """(B, out_dim), and None: local features need the small CNN (ModelConfig refuses them)."""
        endpoints = self.net.extract_endpoints(rgb_BCHW)
        pooled = [endpoints[f"reduction_{k}"].mean(dim=(2, 3)) for k in range(1, 7)]
        return F.relu(self.project(torch.cat(pooled, dim=1))), None


class WorldEncoder(nn.Module):
    """Image (palette indices) + robot features -> the world feature vector."""

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        self.image = (
            SmallCNN(config.cnn_channels, config.image_feature_dim, 3 + config.path_channel)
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
        self.path_channel = config.path_channel
        self.out_dim = config.image_feature_dim + config.robot_feature_dim

    def colours(self, image_B1HW: torch.Tensor) -> torch.Tensor:
        """The CNN's input (B, 3 or 4, H, W): palette indices to RGB, and the path bit as a
        channel. It holds no parameters, so a pass of the target network over the same images
        can take the online network's (`sac_losses` does, saving one lookup per update)."""
        pixels = image_B1HW.squeeze(1)
        # palette indices to RGB: an embedding lookup (index_select) is 3x faster than advanced
        # indexing, with the same values (bench/learner_speed.py)
        rgb = F.embedding((pixels & PALETTE_MASK).long(), self.palette).permute(0, 3, 1, 2)
        if self.path_channel:
            rgb = torch.cat([rgb, (pixels & PATH_BIT).unsqueeze(1).float() / PATH_BIT], dim=1)
        return rgb

    def forward(self, image_B1HW, robot_BF, positions_BK2=None, colours=None) -> WorldFeatures:
        """`colours`, when given, is `self.colours(image_B1HW)` computed already."""
        rgb = self.colours(image_B1HW) if colours is None else colours
        image, local = self.image(rgb, positions_BK2)
        return WorldFeatures(torch.cat([image, self.robot(robot_BF)], dim=1), local)


class ViewpointInputs:
    """What a scoring head reads of each viewpoint: its leading `viewpoint_features` columns, the
    tour columns when asked, then the encoder's local features when it gives them; for rows
    (N, F) or slots (B, K, F) alike."""

    def __init__(self, viewpoint_features: int, tour_features: bool, local_dim: int) -> None:
        self.viewpoint_features = viewpoint_features
        self.tour_features = tour_features
        tour_dim = TOUR_COLUMNS.stop - TOUR_COLUMNS.start if tour_features else 0
        self.dim = viewpoint_features + tour_dim + local_dim

    def __call__(self, viewpoints: torch.Tensor, local: torch.Tensor | None) -> torch.Tensor:
        parts = [viewpoints[..., : self.viewpoint_features]]
        if self.tour_features:
            parts.append(viewpoints[..., TOUR_COLUMNS])
        if local is not None:
            parts.append(local)
        return torch.cat(parts, dim=-1)


def slot_rows(tensor_BK_, packed_slots_N: torch.Tensor) -> torch.Tensor:
    """The rows (N, ...) of a (B, K, ...) tensor at `packed_slots_N` (b * K + k), by
    `index_select`: the same values as indexing with (b, k), and a gradient pass that is an
    `index_add` where advanced indexing's is an accumulating `index_put`, several times slower on
    a CPU (bench/learner_speed.py); the sums come out bit for bit the same."""
    return tensor_BK_.flatten(0, 1).index_select(0, packed_slots_N)


class ScoringHead(nn.Module):
    """One score per viewpoint from [world feature, viewpoint feature (, local feature)], 2 hidden
    ReLU layers."""

    def __init__(
        self,
        world_dim: int,
        hidden_dim: int,
        viewpoint_features: int,
        local_dim: int = 0,
        tour_features: bool = False,
    ) -> None:
        super().__init__()
        self.inputs = ViewpointInputs(viewpoint_features, tour_features, local_dim)
        self.net = nn.Sequential(
            nn.Linear(world_dim + self.inputs.dim, hidden_dim),
            nn.ReLU(),
            nn.Linear(hidden_dim, hidden_dim),
            nn.ReLU(),
            nn.Linear(hidden_dim, 1),
        )

    def forward(self, world: WorldFeatures, viewpoints_BKF, mask_BK) -> torch.Tensor:
        """Scores (B, K); masked entries are 0 and never computed."""
        b, k, _ = viewpoints_BKF.shape
        batch_index, slot_index = mask_BK.nonzero(as_tuple=True)
        local = (
            None if world.local is None else slot_rows(world.local, batch_index * k + slot_index)
        )
        rows = self.inputs(viewpoints_BKF[batch_index, slot_index], local)
        # The first layer on [world, viewpoint] rows is split in two: the world's part once per
        # state, then added to each of its viewpoints' rows, not once per viewpoint (the same
        # sums, about 10x fewer multiply-adds in this layer at 12 valid viewpoints per state)
        first = self.net[0]
        world_dim = world.vector.shape[1]
        per_state = F.linear(world.vector, first.weight[:, :world_dim], first.bias)
        per_row = F.linear(rows, first.weight[:, world_dim:])
        # index_select, not per_state[batch_index]: the same rows, and its gradient pass sums
        # them with index_add, not indexing's slow index_put: 6-15 % per SAC update (slot_rows)
        hidden = self.net[1:](per_state.index_select(0, batch_index) + per_row)
        scores = world.vector.new_zeros(b, k)
        scores[batch_index, slot_index] = hidden.squeeze(1)
        return scores


RELATIVE_COLUMNS = slice(0, 2)
"""the viewpoint columns that place it relative to the robot: forward and left, in units of
RELATIVE_SCALE_M (l2e.explore.state.VIEWPOINT_FEATURE_NAMES)"""
RELATIVE_SCALE_M = 5.0
PAIR_SCALE_M = 5.0
"""pair offsets enter the bias net in units of 5 m, the scale of a room"""


class AttentionScoringHead(nn.Module):
    """Scores that see every viewpoint at once: each valid viewpoint becomes a token (its features
    through a small MLP, plus the world vector's projection), the tokens attend to each other
    through a pre-norm transformer encoder, and an MLP scores each token. Padded slots are never
    attended to, so they change nothing; self-attention without positional encodings is
    permutation-equivariant, so the scores still permute with the viewpoints (the paper's
    order-invariant scoring) and any K works."""

    def __init__(
        self,
        world_dim: int,
        viewpoint_features: int,
        local_dim: int = 0,
        tour_features: bool = False,
        token_dim: int = 64,
        layers: int = 2,
        heads: int = 4,
        relative: bool = False,
    ) -> None:
        super().__init__()
        self.heads = heads
        self.inputs = ViewpointInputs(viewpoint_features, tour_features, local_dim)
        # (dx, dy, distance) of a pair -> one bias per head, shared by the layers
        self.pair_bias = (
            nn.Sequential(nn.Linear(3, 16), nn.ReLU(), nn.Linear(16, heads)) if relative else None
        )
        self.embed = nn.Sequential(
            nn.Linear(self.inputs.dim, token_dim),
            nn.ReLU(),
            nn.Linear(token_dim, token_dim),
        )
        self.world = nn.Linear(world_dim, token_dim)
        layer = nn.TransformerEncoderLayer(
            token_dim, heads, dim_feedforward=2 * token_dim, dropout=0.0, batch_first=True,
            norm_first=True,
        )  # fmt: skip
        self.attention = nn.TransformerEncoder(layer, layers, enable_nested_tensor=False)
        # the world is in every token already: the score reads the token alone (an MLP over
        # [token, world] rows of hidden_dim made the head 2.7x slower than the MLP head)
        self.score = nn.Sequential(
            nn.Linear(token_dim, token_dim), nn.ReLU(), nn.Linear(token_dim, 1)
        )

    def forward(self, world: WorldFeatures, viewpoints_BKF, mask_BK) -> torch.Tensor:
        """Scores (B, K); masked entries are 0."""
        # slots past the last valid one in the whole batch are padding in every state: no token
        # attends to them and their scores are 0, so they are cut before the transformer, whose
        # cost is linear in the slots (K_max 32, about 12 valid in a typical state)
        k_max = mask_BK.shape[1]
        valid_slots = mask_BK.any(dim=0).nonzero()
        k = int(valid_slots[-1]) + 1 if len(valid_slots) else 1
        viewpoints_BKF, mask_BK = viewpoints_BKF[:, :k], mask_BK[:, :k]
        local = None if world.local is None else world.local[:, :k]
        b = mask_BK.shape[0]
        # a state without any valid viewpoint (a terminal next state) attends to its first slot,
        # so that no softmax runs over nothing; its scores are masked below all the same
        ignored = ~mask_BK
        ignored[:, 0] &= mask_BK.any(dim=1)
        # the tokens that take part, packed (N, D): every per-token layer (embedding, norms,
        # projections, feed-forward, score) runs on them alone, not on the padding slots; only
        # the attention itself runs on (B, K) slots, padded keys excluded by the mask
        rows, slots = (~ignored).nonzero(as_tuple=True)
        packed_slots = rows * k + slots  # each token's place among the (B * K) slots
        local = None if local is None else slot_rows(local, packed_slots)
        tokens = self.embed(self.inputs(viewpoints_BKF[rows, slots], local))
        tokens = tokens + self.world(world.vector).index_select(0, rows)
        if self.pair_bias is None:
            attend = ~ignored[:, None, None, :]  # (B, 1, 1, K): True where a key takes part
        else:
            attend = self._pair_mask(viewpoints_BKF, ignored)
        for layer in self.attention.layers:
            # nn.TransformerEncoderLayer with norm_first, ReLU and no dropout, on packed tokens;
            # its parameters are the ones used, so checkpoints and the module's own forward agree
            # (tests/common/test_model.py compares the two)
            tokens = tokens + self._self_attention(
                layer, layer.norm1(tokens), packed_slots, b, k, attend
            )
            tokens = tokens + layer.linear2(F.relu(layer.linear1(layer.norm2(tokens))))
        packed = self.score(tokens).squeeze(1)
        scores = packed.new_zeros(b, k_max).index_put((rows, slots), packed)
        return scores.masked_fill(F.pad(~mask_BK, (0, k_max - k), value=True), 0.0)

    def _self_attention(self, layer, tokens_ND, packed_slots, b: int, k: int, attend):
        """Multi-head self-attention of packed tokens: the projections on the N tokens, the
        scaled dot products on their (B, K) slots"""
        attention = layer.self_attn
        d = tokens_ND.shape[1]
        qkv_N3D = F.linear(tokens_ND, attention.in_proj_weight, attention.in_proj_bias)
        qkv_BK3D = qkv_N3D.new_zeros(b * k, 3 * d).index_copy(0, packed_slots, qkv_N3D)
        q, key, value = qkv_BK3D.view(b, k, 3, self.heads, d // self.heads).permute(2, 0, 3, 1, 4)
        out_BHKd = F.scaled_dot_product_attention(q, key, value, attn_mask=attend)
        out_ND = slot_rows(out_BHKd.transpose(1, 2).reshape(b, k, d), packed_slots)
        return attention.out_proj(out_ND)

    def _pair_mask(self, viewpoints_BKF: torch.Tensor, ignored_BK: torch.Tensor) -> torch.Tensor:
        """(B, heads, K, K) float attention mask: each pair's learned bias, and -inf where the
        key is an ignored slot"""
        offsets_m = viewpoints_BKF[..., RELATIVE_COLUMNS] * RELATIVE_SCALE_M  # (B, K, 2)
        pair_BKK2 = offsets_m.unsqueeze(1) - offsets_m.unsqueeze(2)  # [b, i, j] = j - i
        distance_BKK1 = pair_BKK2.norm(dim=3, keepdim=True)
        bias_BKKH = self.pair_bias(torch.cat([pair_BKK2, distance_BKK1], dim=3) / PAIR_SCALE_M)
        bias_BHKK = bias_BKKH.permute(0, 3, 1, 2)
        return bias_BHKK.masked_fill(ignored_BK[:, None, None, :], float("-inf"))


class L2EModel(nn.Module):
    """Encoder, policy head and twin Q heads.

    world = model.world(obs)                      # WorldFeatures: (B, W) (and (B, K, L))
    logits = model.policy_logits(world, obs)      # (B, K), masked entries at MASKED_LOGIT
    q1, q2 = model.q_values(world, obs)           # (B, K) each
    """

    def __init__(self, config: ModelConfig | None = None) -> None:
        super().__init__()
        self.config = config or ModelConfig()
        self.encoder = WorldEncoder(self.config)
        self.policy, self.qf1, self.qf2 = self._head(), self._head(), self._head()

    def world(
        self, obs: dict[str, torch.Tensor], colours: torch.Tensor | None = None
    ) -> WorldFeatures:
        """`colours`: `encoder.colours(obs["image"])` when the caller has it (the same palette)."""
        positions = obs["viewpoints"][..., POSITION_COLUMNS] if self.config.local_features else None
        return self.encoder(obs["image"], obs["robot"], positions, colours)

    def policy_logits(self, world, obs) -> torch.Tensor:
        mask = obs["action_mask"].bool()
        scores = self.policy(world, obs["viewpoints"], mask)
        return scores.masked_fill(~mask, MASKED_LOGIT)

    def q_values(self, world, obs) -> tuple[torch.Tensor, torch.Tensor]:
        mask = obs["action_mask"].bool()
        return self.qf1(world, obs["viewpoints"], mask), self.qf2(world, obs["viewpoints"], mask)

    def reset_heads(self, policy: bool = True) -> None:
        """Sec. II-E: after behaviour cloning only the encoder is kept; heads start afresh (the
        critics always, the policy unless `policy` is False)."""
        device = next(self.parameters()).device
        if policy:
            self.policy = self._head().to(device)
        self.qf1, self.qf2 = self._head().to(device), self._head().to(device)

    def _head(self) -> nn.Module:
        config = self.config
        if config.scoring == "attention":
            return AttentionScoringHead(
                self.encoder.out_dim, config.viewpoint_features, config.local_dim,
                config.tour_features, config.token_dim, config.attention_layers,
                config.attention_heads, config.attention_relative,
            )  # fmt: skip
        return ScoringHead(
            self.encoder.out_dim, config.hidden_dim, config.viewpoint_features, config.local_dim,
            config.tour_features,
        )  # fmt: skip


def masked_policy(logits_BK: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(probs, log_probs); masked entries have probability exactly 0."""
    return F.softmax(logits_BK, dim=1), F.log_softmax(logits_BK, dim=1)


def obs_to_torch(obs: dict, device: str | torch.device = "cpu") -> dict[str, torch.Tensor]:
    """A single observation (numpy, unbatched) or a batch, as tensors with a batch dimension."""
    out = {}
    for key, value in obs.items():
        tensor = torch.as_tensor(value, device=device)
        if tensor.dim() == {"image": 3, "robot": 1, "viewpoints": 2, "action_mask": 1}[key]:
            tensor = tensor.unsqueeze(0)
        out[key] = tensor.float() if key in ("robot", "viewpoints") else tensor
    return out
