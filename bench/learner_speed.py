"""Learner speed: SAC updates/s at batch 128, before and after each speedup in the same run, and
inference per decision.

    python bench/learner_speed.py [--image 96] [--threads 1,2] [--repeats 20] [--out bench/results]

Variants, each a fresh Learner on the same random batches (96 px palette images by default, the
training size of deploy/train_mix_plans.yaml; K_max = 32 with 12 valid viewpoints, a typical state):
- `before`: the palette looked up by advanced indexing and the scoring nets' first layer on whole
  [world, viewpoint] rows, as until 2026-12-16 (re-created here by patching the model), and
  unfused as below;
- `now`: the embedding lookup and the split first layer (the same numbers; tests/common/test_model.py);
- `now + compile`: `learner.compile: true` (its compile time is reported apart);
- `now, attention head`: `model.scoring: attention` (2 layers, 64-wide tokens, 4 heads), the
  viewpoints attending to each other before they are scored (#26's lever), without compile;
- `now, attention + relative`: the same with `model.attention_relative: true`, each head's
  attention biased by the pairs' offsets and distances;
- `unfused` and `unfused, attention head`: as the learner ran until 2026-12-24 (each network's
  own palette lookup of s', Polyak and Adam one tensor at a time), and indexed as below, the same
  numbers bit for bit;
- `indexed`, `indexed + compile` and `indexed, attention head`: as at commit 4bfa57c (the heads
  gather rows by advanced indexing, whose gradient pass is an accumulating index_put, and the
  first stage's max pooled on its channels-last map); `now` gathers with index_select (the same
  bits) and pools that max on a contiguous copy (the same values; gradients differ in the last
  bits, from the order autograd sums a map's gradients in);
- `now, attention + compile`: the attention head with the image encoder compiled, as the
  attention configs train (deploy/experiments/train_mix_plans_attention.yaml).
Each rate is the best of three timed blocks (the machine is shared: the best is the least disturbed).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

sys.path.insert(0, str(Path(__file__).parent))
from common import add_out, report  # noqa: E402

from l2e.actors.actor import Actor  # noqa: E402
from l2e.common import model as model_module  # noqa: E402
from l2e.common.model import ModelConfig, WorldFeatures  # noqa: E402
from l2e.common.spec import Batch  # noqa: E402
from l2e.explore.state import PALETTE_MASK, PATH_BIT, VIEWPOINT_FEATURES  # noqa: E402
from l2e.learner import learner as learner_module  # noqa: E402
from l2e.learner.learner import Learner, LearnerConfig  # noqa: E402

K, VALID = 32, 12


def random_batch(n: int, rng, image_px: int = 96) -> Batch:
    mask = np.zeros((n, K), np.int8)
    mask[:, :VALID] = 1
    obs = {
        "image": rng.integers(0, 6, (n, 1, image_px, image_px), dtype=np.uint8),
        "robot": rng.normal(size=(n, 8)).astype(np.float32),
        "viewpoints": (rng.normal(size=(n, K, VIEWPOINT_FEATURES)) * mask[:, :, None]).astype(
            np.float32
        ),
        "action_mask": mask,
    }
    action = rng.integers(0, VALID, n)
    return Batch(obs, action, rng.random(n).astype(np.float32), obs, np.zeros(n, np.float32))


def _before_encoder(self, image_B1HW, robot_BF, positions_BK2=None, colours=None):
    pixels = image_B1HW.long().squeeze(1)
    rgb = self.palette[pixels & PALETTE_MASK].permute(0, 3, 1, 2)
    if self.path_channel:
        rgb = torch.cat([rgb, (pixels & PATH_BIT).unsqueeze(1).float() / PATH_BIT], dim=1)
    image, local = self.image(rgb, positions_BK2)
    return WorldFeatures(torch.cat([image, self.robot(robot_BF)], dim=1), local)


def _before_head(self, world, viewpoints_BKF, mask_BK):
    b, k, _ = viewpoints_BKF.shape
    batch_index, slot_index = mask_BK.nonzero(as_tuple=True)
    parts = [
        world.vector[batch_index],
        viewpoints_BKF[batch_index, slot_index, : self.inputs.viewpoint_features],
    ]
    if world.local is not None:
        parts.append(world.local[batch_index, slot_index])
    scores = world.vector.new_zeros(b, k)
    scores[batch_index, slot_index] = self.net(torch.cat(parts, dim=1)).squeeze(1)
    return scores


@contextlib.contextmanager
def before():
    """The model as it computed until this change (same results, slower)."""
    saved = model_module.WorldEncoder.forward, model_module.ScoringHead.forward
    model_module.WorldEncoder.forward, model_module.ScoringHead.forward = (
        _before_encoder,
        _before_head,
    )
    try:
        yield
    finally:
        model_module.WorldEncoder.forward, model_module.ScoringHead.forward = saved


def _indexed_cnn(self, rgb_BCHW, positions_BK2=None):
    pooled, local, x = [], [], rgb_BCHW
    grid = None if positions_BK2 is None else (positions_BK2.flip(-1) * 2 - 1).unsqueeze(2)
    for index, stage in enumerate(self.stages):
        x = F.relu(stage(x))
        pooled += [x.mean(dim=(2, 3)), x.amax(dim=(2, 3))]
        if grid is not None and index < model_module.LOCAL_STAGES:
            sampled = F.grid_sample(x, grid, mode="bilinear", align_corners=False)
            local.append(sampled.squeeze(3).transpose(1, 2))
    vector = F.relu(self.project(torch.cat(pooled, dim=1)))
    return vector, (torch.cat(local, dim=2) if local else None)


def _indexed_head(self, world, viewpoints_BKF, mask_BK):
    b, k, _ = viewpoints_BKF.shape
    batch_index, slot_index = mask_BK.nonzero(as_tuple=True)
    local = None if world.local is None else world.local[batch_index, slot_index]
    rows = self.inputs(viewpoints_BKF[batch_index, slot_index], local)
    first = self.net[0]
    world_dim = world.vector.shape[1]
    per_state = F.linear(world.vector, first.weight[:, :world_dim], first.bias)
    per_row = F.linear(rows, first.weight[:, world_dim:])
    hidden = self.net[1:](per_state[batch_index] + per_row)
    scores = world.vector.new_zeros(b, k)
    scores[batch_index, slot_index] = hidden.squeeze(1)
    return scores


def _indexed_attention(self, world, viewpoints_BKF, mask_BK):
    k_max = mask_BK.shape[1]
    valid_slots = mask_BK.any(dim=0).nonzero()
    k = int(valid_slots[-1]) + 1 if len(valid_slots) else 1
    viewpoints_BKF, mask_BK = viewpoints_BKF[:, :k], mask_BK[:, :k]
    local = None if world.local is None else world.local[:, :k]
    b = mask_BK.shape[0]
    ignored = ~mask_BK
    ignored[:, 0] &= mask_BK.any(dim=1)
    rows, slots = (~ignored).nonzero(as_tuple=True)
    local = None if local is None else local[rows, slots]
    tokens = self.embed(self.inputs(viewpoints_BKF[rows, slots], local))
    tokens = tokens + self.world(world.vector)[rows]
    if self.pair_bias is None:
        attend = ~ignored[:, None, None, :]
    else:
        attend = self._pair_mask(viewpoints_BKF, ignored)
    for layer in self.attention.layers:
        attention, normed = layer.self_attn, layer.norm1(tokens)
        d = normed.shape[1]
        qkv_N3D = F.linear(normed, attention.in_proj_weight, attention.in_proj_bias)
        qkv_BK3D = qkv_N3D.new_zeros(b, k, 3 * d).index_put((rows, slots), qkv_N3D)
        q, key, value = qkv_BK3D.view(b, k, 3, self.heads, d // self.heads).permute(2, 0, 3, 1, 4)
        out_BHKd = F.scaled_dot_product_attention(q, key, value, attn_mask=attend)
        tokens = tokens + attention.out_proj(out_BHKd.transpose(1, 2).reshape(b, k, d)[rows, slots])
        tokens = tokens + layer.linear2(F.relu(layer.linear1(layer.norm2(tokens))))
    packed = self.score(tokens).squeeze(1)
    scores = packed.new_zeros(b, k_max).index_put((rows, slots), packed)
    return scores.masked_fill(F.pad(~mask_BK, (0, k_max - k), value=True), 0.0)


@contextlib.contextmanager
def indexed():
    """The model as at 4bfa57c: rows gathered by advanced indexing, the first stage's max
    reduced on its channels-last map (the same values)."""
    classes = model_module.SmallCNN, model_module.ScoringHead, model_module.AttentionScoringHead
    saved = [cls.forward for cls in classes]
    for cls, forward in zip(
        classes, (_indexed_cnn, _indexed_head, _indexed_attention), strict=True
    ):
        cls.forward = forward
    try:
        yield
    finally:
        for cls, forward in zip(classes, saved, strict=True):
            cls.forward = forward


_ENCODER_FORWARD = model_module.WorldEncoder.forward
"""the encoder as it is, which takes colours computed by another network"""


def _own_colours_encoder(self, image_B1HW, robot_BF, positions_BK2=None, colours=None):
    """Each network looks its colours up itself, as until 2026-12-24."""
    return _ENCODER_FORWARD(self, image_B1HW, robot_BF, positions_BK2)


@torch.no_grad()
def _loop_polyak(model, target, tau):
    """Polyak one tensor at a time, as until 2026-12-24."""
    for param, target_param in zip(model.parameters(), target.parameters(), strict=True):
        target_param.mul_(1.0 - tau).add_(param, alpha=tau)


@contextlib.contextmanager
def unfused():
    """The learner as it ran until 2026-12-24: a palette lookup per network, Polyak and Adam one
    tensor at a time (the same numbers, bit for bit; the Adams are set back in `unfuse_adam`)."""
    saved = model_module.WorldEncoder.forward, learner_module.polyak_update
    model_module.WorldEncoder.forward, learner_module.polyak_update = (
        _own_colours_encoder,
        _loop_polyak,
    )
    try:
        yield
    finally:
        model_module.WorldEncoder.forward, learner_module.polyak_update = saved


def unfuse_adam(learner: Learner) -> None:
    for optimizer in (learner.critic_optimizer, learner.actor_optimizer, learner.alpha_optimizer):
        for group in optimizer.param_groups:
            group["foreach"] = False


def rate(fn, repeats: int) -> float:
    """Calls per second: the best of three blocks of `repeats` calls."""
    fn()
    best = 0.0
    for _ in range(3):
        start = time.perf_counter()
        for _ in range(repeats):
            fn()
        best = max(best, repeats / (time.perf_counter() - start))
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--image", type=int, default=96, help="image side in px")
    parser.add_argument("--threads", default="1,2", help="torch threads to try, comma separated")
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--batch", type=int, default=128)
    args = add_out(parser).parse_args()
    rng = np.random.default_rng(0)
    data = random_batch(1024, rng, args.image)
    rows = []
    for threads in [int(t) for t in args.threads.split(",")]:
        variants = ("before", "unfused", "indexed", "now", "indexed + compile", "now + compile",
                    "unfused, attention head", "indexed, attention head", "now, attention head",
                    "now, attention + compile", "now, attention + relative")  # fmt: skip
        for variant in variants:
            model = ModelConfig(
                scoring="attention" if "attention" in variant else "mlp",
                attention_relative="relative" in variant,
            )
            config = LearnerConfig(model=model, threads=threads, replay_capacity=1024,
                                   compile=variant.endswith("compile"))  # fmt: skip
            config = replace(config, sac=replace(config.sac, batch_size=args.batch))
            patches = {
                "before": (unfused, indexed, before),
                "unfused": (unfused, indexed),
                "indexed": (indexed,),
            }.get(variant.split(",")[0].split(" +")[0], ())
            with contextlib.ExitStack() as stack:
                for patch in patches:
                    stack.enter_context(patch())
                learner = Learner(config, args.image, K)
                learner.add_demonstrations(data)
                learner.finish_bc()
                if unfused in patches:
                    unfuse_adam(learner)
                start = time.perf_counter()
                learner.sac_step()  # compiles, when it does
                first_s = time.perf_counter() - start
                sac = rate(learner.sac_step, args.repeats)
                actor = Actor(model)
                observation = {k: v[0] for k, v in random_batch(1, rng, args.image).obs.items()}
                inference_ms = 1e3 / rate(lambda a=actor, o=observation: a.act(o, greedy=True), 50)
            rows.append([variant, threads, sac, 1e3 / sac, first_s, inference_ms])
            print(rows[-1], flush=True)
    baseline = {r[1]: r[2] for r in rows if r[0] == "before"}
    rows = [[*r[:3], r[2] / baseline[r[1]], *r[3:]] for r in rows]
    report("learner_speed",
           ["variant", "threads", "SAC updates/s", "x before", "ms per update", "first update s",
            "inference ms/decision"],
           rows, {"torch": torch.__version__, "image_px": args.image, "batch": args.batch},
           out_dir=args.out)  # fmt: skip


if __name__ == "__main__":
    main()
