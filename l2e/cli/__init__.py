"""The `l2e` command: argparse only, each subcommand turning its flags into a config and one call.

homes and config here; explore and bench in `explore.py`; train, export, pick-epoch and
pick-temperature in `train.py`; actor, learner, launch, router and inspect in `distributed.py`;
serve and sim-robot in `robot.py`."""

from __future__ import annotations

import argparse
import sys

from l2e.common.config import ConfigError


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Keeps descriptions as written and adds "(default: X)" to every option whose help does not
    name its default already (flags off by default and options without one say nothing)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (
            "default" in text
            or default is None
            or default is False
            or default is argparse.SUPPRESS
            or default in ([], ())
            or action.option_strings == []
            or isinstance(action, argparse._HelpAction | argparse._VersionAction)
        ):
            return text
        shown = ",".join(map(str, default)) if isinstance(default, list | tuple) else default
        return f"{text} (default: {shown})"


class ArgumentParser(argparse.ArgumentParser):
    """argparse with HelpFormatter for the command and every subcommand."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)


def version() -> str:
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed

    try:
        return installed("l2e")
    except PackageNotFoundError:  # run from a source tree that was not installed
        return "unknown (not installed)"


def _cmd_homes(args: argparse.Namespace) -> int:
    from rich.table import Table

    from l2e.common.terminal import console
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
    console().print(table)
    return 0


def make_parser() -> argparse.ArgumentParser:
    parser = ArgumentParser(
        prog="l2e",
        description="Learning to Explore: viewpoint-based home exploration, baselines and training.",
    )
    parser.add_argument("--version", action="version", version=f"l2e {version()}")
    sub = parser.add_subparsers(
        dest="command", required=True, metavar="COMMAND", parser_class=ArgumentParser
    )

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

    from l2e.cli.robot import add_robot_commands

    add_robot_commands(sub)
    return parser


SIMULATING = {
    "explore",
    "bench",
    "train",
    "launch",
    "actor",
    "pick-epoch",
    "pick-temperature",
    "serve",
    "sim-robot",
}


def announce_compile(command: str) -> None:
    """The first run compiles the grid kernels (numba, about 10 s): say so rather than stall."""
    if command not in SIMULATING:
        return
    from pathlib import Path

    kernels = Path(__file__).parents[1] / "explore"
    if not any(kernels.glob("__pycache__/*.nbi")):
        print(
            "l2e: compiling the map kernels with numba (first run only, about 10 s)",
            file=sys.stderr,
            flush=True,
        )


def main(argv: list[str] | None = None) -> int:
    parser = make_parser()
    args = parser.parse_args(argv)
    announce_compile(args.command)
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
