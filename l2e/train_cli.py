"""The `l2e train` command."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def resolve_run_config(args: argparse.Namespace):
    from l2e.common.config import apply_overrides, load_config
    from l2e.common.run_config import RunConfig

    config = load_config(RunConfig(), args.config)
    overrides: dict = {}
    if args.steps is not None:
        overrides.setdefault("schedule", {})["sac_env_steps"] = args.steps
    if args.demo_episodes is not None:
        overrides.setdefault("learner", {}).setdefault("bc", {})["demo_episodes"] = (
            args.demo_episodes
        )
    if args.bc_updates is not None:
        overrides.setdefault("learner", {}).setdefault("bc", {})["updates"] = args.bc_updates
    if args.no_pretrain:
        overrides.setdefault("learner", {})["pretrain"] = False
    if args.no_entropy:
        overrides.setdefault("learner", {}).setdefault("sac", {})["entropy"] = False
    if args.seed is not None:
        overrides["seed"] = args.seed
        overrides.setdefault("learner", {})["seed"] = args.seed
    if args.name:
        overrides["run_name"] = args.name
    return apply_overrides(config, overrides)


def cmd_train(args: argparse.Namespace) -> int:
    from l2e.learner.serial import run_serial

    config = resolve_run_config(args)
    if not args.serial:
        raise ValueError(
            "only `l2e train --serial` exists so far; the distributed run is `l2e launch`"
        )
    run_dir = Path(args.runs) / config.run_name
    summary = run_serial(config, run_dir, resume=args.resume, progress=not args.quiet)
    print(json.dumps(summary))
    print(f"checkpoint: {run_dir / 'checkpoint.pt'}")
    return 0


def add_train_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "config", nargs="?", help="YAML overrides of RunConfig (sim, learner, schedule)"
    )
    parser.add_argument("--config", dest="config", help=argparse.SUPPRESS)
    parser.add_argument(
        "--name", help="run name: files go to RUNS/NAME (default from the config: l2e)"
    )
    parser.add_argument("--runs", default="runs", help="folder of runs")
    parser.add_argument("--steps", type=int, help="SAC environment steps")
    parser.add_argument("--demo-episodes", type=int, help="NF demonstration episodes for BC")
    parser.add_argument("--bc-updates", type=int, help="behaviour-cloning gradient steps")
    parser.add_argument(
        "--no-pretrain", action="store_true", help="skip BC: a random encoder (ablation)"
    )
    parser.add_argument("--no-entropy", action="store_true", help="alpha fixed at 0 (ablation)")
    parser.add_argument("--seed", type=int)
    parser.add_argument(
        "--resume", action="store_true", help="continue from RUNS/NAME/checkpoint.pt"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress display")


def cmd_export(args: argparse.Namespace) -> int:
    """A small checkpoint for acting only: model weights and config, no optimizer or target."""
    import os
    import tempfile

    import torch

    state = torch.load(args.checkpoint, map_location="cpu", weights_only=True)
    if not isinstance(state, dict) or "model" not in state:
        raise ValueError(f"{args.checkpoint}: not an l2e checkpoint")
    small = {"model": state["model"], "phase": state.get("phase"), "version": state.get("version", 0),
             "bc_updates": state.get("bc_updates", 0), "sac_updates": state.get("sac_updates", 0),
             "extra": {"config": state.get("extra", {}).get("config", {})}}  # fmt: skip
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    handle, temp = tempfile.mkstemp(dir=out.parent, suffix=".tmp")
    os.close(handle)
    torch.save(small, temp)
    os.replace(temp, out)
    print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB)")
    return 0


def add_train_command(sub) -> None:
    export = sub.add_parser("export", help="write a small acting-only copy of a checkpoint")
    export.add_argument("checkpoint")
    export.add_argument("out")
    export.set_defaults(func=cmd_export)

    train = sub.add_parser(
        "train", help="train L2E: NF demonstrations, behaviour cloning, discrete SAC"
    )
    train.add_argument("--serial", action="store_true", help="actor and learner in one process")
    add_train_args(train)
    train.set_defaults(func=cmd_train)
