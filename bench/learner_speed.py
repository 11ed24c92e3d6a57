"""Learner speed: SAC and BC updates/s at batch 64 and 128 per encoder, inference per decision.

    python bench/learner_speed.py [--threads 2]
Target for the default encoder on 2 cores: >= 8 SAC updates/s at batch 128, <= 2 ms inference.
Data: random 128 px palette images, K_max = 32 with 12 valid viewpoints (a typical state).
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).parent))
from common import report  # noqa: E402

from l2e.actors.actor import Actor  # noqa: E402
from l2e.common.model import ModelConfig  # noqa: E402
from l2e.common.spec import Batch  # noqa: E402
from l2e.explore.state import VIEWPOINT_FEATURES  # noqa: E402
from l2e.learner.learner import Learner, LearnerConfig  # noqa: E402

IMAGE, K, VALID = 128, 32, 12


def random_batch(n: int, rng) -> Batch:
    mask = np.zeros((n, K), np.int8)
    mask[:, :VALID] = 1
    obs = {
        "image": rng.integers(0, 6, (n, IMAGE, IMAGE), dtype=np.uint8),
        "robot": rng.normal(size=(n, 8)).astype(np.float32),
        "viewpoints": (rng.normal(size=(n, K, VIEWPOINT_FEATURES)) * mask[:, :, None]).astype(
            np.float32
        ),
        "action_mask": mask,
    }
    action = rng.integers(0, VALID, n)
    return Batch(obs, action, rng.random(n).astype(np.float32), obs, np.zeros(n, np.float32))


def rate(fn, repeats: int) -> float:
    fn()
    start = time.perf_counter()
    for _ in range(repeats):
        fn()
    return repeats / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    encoders = [("small_cnn", 256, False), ("small_cnn", 256, True), ("small_cnn", 512, False)]
    try:
        import efficientnet_pytorch  # noqa: F401

        encoders.append(("efficientnet_b0", 512, False))
    except ImportError:
        print(
            "efficientnet-pytorch not installed: skipping efficientnet_b0 (pip install '.[effnet]')"
        )
    rows = []
    for encoder, hidden, local in encoders:
        model = ModelConfig(encoder=encoder, hidden_dim=hidden, local_features=local)
        repeats = 3 if encoder == "efficientnet_b0" else 20
        for batch_size in (64, 128):
            config = LearnerConfig(model=model, threads=args.threads, replay_capacity=1024)
            config = replace(config, sac=replace(config.sac, batch_size=batch_size),
                             bc=replace(config.bc, batch_size=batch_size))  # fmt: skip
            learner = Learner(config, IMAGE, K)
            learner.add_demonstrations(random_batch(1024, rng))
            bc = rate(learner.bc_step, repeats)
            learner.finish_bc()
            sac = rate(learner.sac_step, repeats)
            actor = Actor(model)
            observation = {k: v[0] for k, v in random_batch(1, rng).obs.items()}
            inference_ms = 1e3 / rate(lambda a=actor, o=observation: a.act(o, greedy=True), 50)
            name = f"{encoder} (hidden {hidden}{', local features' if local else ''})"
            rows.append([name, batch_size, sac, bc, inference_ms])
            print(rows[-1], flush=True)
    report("learner_speed", ["encoder", "batch", "SAC updates/s", "BC updates/s", "inference ms/decision"],
           rows, {"threads": args.threads, "torch": torch.__version__})  # fmt: skip


if __name__ == "__main__":
    main()
