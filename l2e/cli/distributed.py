"""The `l2e actor`, `l2e learner`, `l2e launch`, `l2e router`, `l2e config` and `l2e inspect` commands."""

from __future__ import annotations

import json
import sys
import threading
from pathlib import Path

from l2e.cli.options import add_config_args, run_config


def _config(args, role: str):
    """The run config of a standalone learner or actor: it must say where to meet (only
    `l2e launch` picks a port)."""
    from l2e.runs.run_config import pins_no_port

    config = run_config(args)
    if pins_no_port(config):
        raise ValueError(
            f"the config pins no port, so this {role} could not meet the others: set "
            "transport.listen and actor_transport.connect (--set 'transport.listen=[tcp/127.0.0.1:7447]' "
            "--set 'actor_transport.connect=[tcp/127.0.0.1:7447]'), or start the run with `l2e launch`"
        )
    return config


def _stop_on_signals() -> threading.Event:
    """Installed before the heavy imports, so a SIGTERM during start-up still stops cleanly."""
    import signal

    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    return stop


def cmd_actor(args) -> int:
    stop = _stop_on_signals()
    from l2e.runs.actor_loop import run_actor

    config = _config(args, "actor")
    run_dir = Path(args.run_dir or f"runs/{config.run_name}")
    return run_actor(config, args.id, run_dir, stop=stop)


def cmd_learner(args) -> int:
    stop = _stop_on_signals()
    from l2e.runs.learner_loop import run_learner

    config = _config(args, "learner")
    run_dir = Path(args.run_dir or f"runs/{config.run_name}")
    counters = run_learner(config, run_dir, resume=args.resume, stop=stop)
    print(json.dumps(counters))
    return 0


def cmd_launch(args) -> int:
    from l2e.runs.launch import launch

    summary = launch(args.config, runs=args.runs, run_id=args.run_id, resume=args.resume,
                     progress=not args.quiet, max_seconds=args.max_seconds, sets=tuple(args.sets))  # fmt: skip
    print(json.dumps({k: summary[k] for k in ("run_dir", "restarts")}))
    print(f"inspect the logs: l2e inspect {summary['run_dir']}")
    if "failed" in summary:
        print(
            f"l2e launch: error: {summary['failed']} (logs in {summary['run_dir']})",
            file=sys.stderr,
        )
        return 1
    if "stopped" in summary:
        # not 0: a chain such as `make train-many` (launch && pick-epoch) must not select
        # snapshots of a run cut short, nor count it trained
        status = summary.get("status", {})
        where = f" at {status['sac_env_steps']} SAC env steps" if "sac_env_steps" in status else ""
        print(
            f"l2e launch: stopped {summary['stopped']}{where}, before the schedule finished; "
            f"`l2e launch ... --run-id {Path(summary['run_dir']).name} --resume` goes on",
            file=sys.stderr,
        )
        return 128 + summary["signal"] if summary.get("signal") else 3
    return 0


def cmd_router(args) -> int:
    from dataclasses import replace

    from l2e.common.transport import TransportConfig, open_session

    listen = tuple(args.listen or ["tcp/127.0.0.1:7447"])
    # TLS and user/password settings come from the config's transport section, if one is given
    base = run_config(args).transport if args.config else TransportConfig()
    session = open_session(replace(base, mode="router", listen=listen, connect=()))
    print(f"zenoh router listening on {', '.join(listen)} (Ctrl-C stops it)", flush=True)
    stop = threading.Event()
    import signal

    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    try:
        while not stop.wait(0.5):
            pass
    finally:
        session.close()
    return 0


def cmd_inspect(args) -> int:
    from l2e.runs.inspect import inspect_path

    return inspect_path(args.path, episode=args.episode, export=args.export, plot=args.plot,
                        baselines=args.baselines)  # fmt: skip


def cmd_config(args) -> int:
    """Print what a config resolves to (its base chain and --set flags applied), as YAML."""
    import yaml

    from l2e.common.config import to_dict
    from l2e.runs.run_config import default_config_path

    if args.path:
        print(default_config_path())
        return 0
    print(yaml.safe_dump(to_dict(run_config(args)), sort_keys=False), end="")
    return 0


def add_distributed_commands(sub) -> None:
    config = sub.add_parser(
        "config", help="print a run config resolved (base chain and --set applied) as YAML"
    )
    add_config_args(config)
    config.add_argument("--path", action="store_true", help="print the built-in default's path")
    config.set_defaults(func=cmd_config)

    actor = sub.add_parser(
        "actor", help="run one actor process (simulations -> transitions over zenoh)"
    )
    add_config_args(actor)
    actor.add_argument("--id", type=int, default=0, help="actor id (distinct per actor)")
    actor.add_argument(
        "--run-dir", help="where the actor's MCAP file goes (default runs/<run_name>)"
    )
    actor.set_defaults(func=cmd_actor)

    learner = sub.add_parser(
        "learner", help="run the learner process (replay, BC and SAC, weights)"
    )
    add_config_args(learner)
    learner.add_argument("--run-dir", help="checkpoints and MCAP (default runs/<run_name>)")
    learner.add_argument(
        "--resume", action="store_true", help="continue from RUN_DIR/checkpoint.pt"
    )
    learner.set_defaults(func=cmd_learner)

    launch = sub.add_parser(
        "launch", help="start the learner and the actors of a deploy config, with live progress"
    )
    add_config_args(launch)
    launch.add_argument("--runs", default="runs", help="folder of runs")
    launch.add_argument("--run-id", help="name of this run's folder (default <run_name>-<date>)")
    launch.add_argument(
        "--resume", action="store_true", help="the learner continues from the run's checkpoint"
    )
    launch.add_argument("--max-seconds", type=float, help="stop after this many seconds")
    launch.add_argument("--quiet", action="store_true", help="no live table")
    launch.set_defaults(func=cmd_launch)

    router = sub.add_parser("router", help="run a zenoh router (zenohd is not on PyPI)")
    add_config_args(router, help="run config: its transport section gives TLS/auth")
    router.add_argument(
        "--listen", action="append", help="endpoint, e.g. tcp/0.0.0.0:7447 (repeatable)"
    )
    router.set_defaults(func=cmd_router)

    inspect = sub.add_parser(
        "inspect", help="summarize the MCAP logs of a run (a folder) or one file"
    )
    inspect.add_argument("path", help="runs/<run_id> or a .mcap file")
    inspect.add_argument("--baselines", metavar="EPISODES_JSON",
                         help="an `l2e bench` episodes.json: its planners' mean areas become lines on --plot")  # fmt: skip
    inspect.add_argument("--episode", type=int, help="show one episode (its index across actors)")
    inspect.add_argument(
        "--export", choices=["csv"], help="write steps.csv and metrics.csv beside the logs"
    )
    inspect.add_argument(
        "--plot", metavar="OUT_PNG", help="training curve and explored area versus time"
    )
    inspect.set_defaults(func=cmd_inspect)
