"""The config arguments every command shares: one file (with its `base:` chain) and `--set`."""

from __future__ import annotations

import argparse

CONFIG_HELP = (
    "run config YAML: overrides of RunConfig, `base: FILE` to vary another config "
    "(default: the built-in l2e/runs/default.yaml)"
)


def add_config_args(
    parser: argparse.ArgumentParser, positional: bool = True, help: str = CONFIG_HELP
) -> None:
    """CONFIG (positional, or --config) and repeatable --set section.key=value."""
    if positional:
        # SUPPRESS: an absent positional must not overwrite a --config given before it
        parser.add_argument("config", nargs="?", default=argparse.SUPPRESS, help=help)
        parser.add_argument("--config", dest="config", default=None, help=argparse.SUPPRESS)
    else:
        parser.add_argument("--config", help=help)
    parser.add_argument(
        "--set", dest="sets", action="append", default=[], metavar="SECTION.KEY=VALUE",
        help="override one field after the file, e.g. --set schedule.sac_env_steps=600 (repeatable; values are YAML)",
    )  # fmt: skip


def run_config(args: argparse.Namespace, flags: dict | None = None):
    """The RunConfig of `args.config` and `args.sets`, then the command's own flags (a nested
    mapping of overrides, e.g. {"schedule": {"sac_env_steps": 600}})."""
    from l2e.common.config import apply_overrides
    from l2e.runs.run_config import load_run_config

    config = load_run_config(args.config, tuple(args.sets))
    return apply_overrides(config, flags) if flags else config


def sim_config(args: argparse.Namespace):
    """The `sim:` section of the run config, for `l2e explore` and `l2e bench`. With neither a
    file nor `--set`, SimConfig's own defaults (224 px images: evaluation renders at a learned
    planner's training size anyway)."""
    from l2e.sim.env import SimConfig

    if args.config is None and not args.sets:
        return SimConfig()
    # the run config's modules bring torch and zenoh (2.4 s): only for a file or --set
    from l2e.common.config import load_config
    from l2e.runs.run_config import RunConfig

    return load_config(RunConfig(sim=SimConfig()), args.config, tuple(args.sets)).sim


def parse_seeds(text: str) -> list[int]:
    """`--seeds` of `l2e bench` and the bench scripts: a count (10: 0..9), a list (0,3,5) or a
    range (0-9); ValueError with one line for anything else."""
    try:
        if "," in text or "-" in text.lstrip("-"):
            seeds: list[int] = []
            for part in text.split(","):
                if "-" in part.lstrip("-"):
                    lo, hi = part.split("-")
                    seeds += list(range(int(lo), int(hi) + 1))
                else:
                    seeds.append(int(part))
            return seeds
        count = int(text)
    except ValueError:
        raise ValueError(
            f"--seeds expects a count (10), a list (0,3,5) or a range (0-9), got '{text}'"
        ) from None
    if count < 1:
        raise ValueError(f"--seeds must be at least 1, got {count}")
    return list(range(count))


def positive(text: str) -> float:
    """An argparse type: a number above 0, or one line naming the value."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be a number > 0, got '{text}'")
    return value
