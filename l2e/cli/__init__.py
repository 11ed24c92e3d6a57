"""The `l2e` command: argparse only, each subcommand turning its flags into a config and one call.

homes and config here; explore and bench in `explore.py`; train, export and pick-epoch in `train.py`;
actor, learner, launch, router and inspect in `distributed.py`."""

from __future__ import annotations

import argparse
import sys

from l2e.common.config import ConfigError


def _cmd_homes(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.table import Table

    from l2e.sim.home_source import resolve_home
    from l2e.sim.homes import BUILTIN_HOMES
    from l2e.sim.raster import rasterize
    from l2e.sim.render import render_home

    if args.render_all:
        for name in BUILTIN_HOMES:
            path = render_home(resolve_home(name), f"{args.render_all}/{name}.png")
            print(f"wrote {path}")
        return 0
    if args.render:
        name, out = args.render
        print(f"wrote {render_home(resolve_home(name), out)}")
        return 0
    table = Table(title="l2e homes (built-in; also a HouseExpo .json path or generated:SEED)")
    for column in ("name", "free m2", "budget s", "rooms", "furniture pieces"):
        table.add_column(column, justify="left" if column == "name" else "right")
    for name in BUILTIN_HOMES:
        plan = resolve_home(name)
        raster = rasterize(plan)
        table.add_row(
            name,
            f"{raster.reachable_free_m2:.1f}",
            f"{plan.time_budget_s:.0f}",
            str(len(plan.rooms)),
            str(len(plan.furniture)),
        )
    Console().print(table)
    return 0


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="l2e",
        description="Learning to Explore: viewpoint-based home exploration, baselines and training.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    homes = sub.add_parser("homes", help="list the built-in homes, or draw one")
    homes.add_argument(
        "--render",
        nargs=2,
        metavar=("HOME", "OUT_PNG"),
        help="draw HOME (name, .json or generated:SEED)",
    )
    homes.add_argument("--render-all", metavar="DIR", help="draw every built-in home into DIR")
    homes.set_defaults(func=_cmd_homes)

    from l2e.cli.explore import add_explore_commands

    add_explore_commands(sub)

    from l2e.cli.train import add_train_command

    add_train_command(sub)

    from l2e.cli.distributed import add_distributed_commands

    add_distributed_commands(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = make_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, ConfigError, FileNotFoundError) as error:
        print(f"l2e {args.command}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"l2e {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
