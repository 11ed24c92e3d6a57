"""The `l2e actor`, `l2e learner`, `l2e launch`, `l2e router` and `l2e inspect` commands."""

from __future__ import annotations

import json
import threading
from pathlib import Path


def _config(path: str | None):
    from l2e.common.config import load_config
    from l2e.runs.launch import default_config_path
    from l2e.runs.run_config import RunConfig

    return load_config(RunConfig(), path or default_config_path())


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

    config = _config(args.config)
    run_dir = Path(args.run_dir or f"runs/{config.run_name}")
    return run_actor(config, args.id, run_dir, stop=stop)


def cmd_learner(args) -> int:
    stop = _stop_on_signals()
    from l2e.runs.learner_loop import run_learner

    config = _config(args.config)
    run_dir = Path(args.run_dir or f"runs/{config.run_name}")
    counters = run_learner(config, run_dir, resume=args.resume, stop=stop)
    print(json.dumps(counters))
    return 0


def cmd_launch(args) -> int:
    from l2e.runs.launch import launch

    summary = launch(args.config, runs=args.runs, run_id=args.run_id, resume=args.resume,
                     progress=not args.quiet, max_seconds=args.max_seconds)  # fmt: skip
    print(json.dumps({k: summary[k] for k in ("run_dir", "restarts")}))
    print(f"inspect the logs: l2e inspect {summary['run_dir']}")
    return 0


def cmd_router(args) -> int:
    from dataclasses import replace

    from l2e.common.transport import TransportConfig, open_session

    listen = tuple(args.listen or ["tcp/127.0.0.1:7447"])
    # TLS and user/password settings come from the config's transport section, if one is given
    base = _config(args.config).transport if args.config else TransportConfig()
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


def add_distributed_commands(sub) -> None:
    actor = sub.add_parser(
        "actor", help="run one actor process (simulations -> transitions over zenoh)"
    )
    actor.add_argument(
        "config", nargs="?", help="deploy config (default: the embedded deploy/local.yaml)"
    )
    actor.add_argument("--id", type=int, default=0, help="actor id (distinct per actor)")
    actor.add_argument(
        "--run-dir", help="where the actor's MCAP file goes (default runs/<run_name>)"
    )
    actor.set_defaults(func=cmd_actor)

    learner = sub.add_parser(
        "learner", help="run the learner process (replay, BC and SAC, weights)"
    )
    learner.add_argument(
        "config", nargs="?", help="deploy config (default: the embedded deploy/local.yaml)"
    )
    learner.add_argument("--run-dir", help="checkpoints and MCAP (default runs/<run_name>)")
    learner.add_argument(
        "--resume", action="store_true", help="continue from RUN_DIR/checkpoint.pt"
    )
    learner.set_defaults(func=cmd_learner)

    launch = sub.add_parser(
        "launch", help="start the learner and the actors of a deploy config, with live progress"
    )
    launch.add_argument(
        "config", nargs="?", help="deploy config (default: the embedded deploy/local.yaml)"
    )
    launch.add_argument("--runs", default="runs", help="folder of runs")
    launch.add_argument("--run-id", help="name of this run's folder (default <run_name>-<date>)")
    launch.add_argument(
        "--resume", action="store_true", help="the learner continues from the run's checkpoint"
    )
    launch.add_argument("--max-seconds", type=float, help="stop after this many seconds")
    launch.add_argument("--quiet", action="store_true", help="no live table")
    launch.set_defaults(func=cmd_launch)

    router = sub.add_parser("router", help="run a zenoh router (zenohd is not on PyPI)")
    router.add_argument(
        "config", nargs="?", help="deploy config: its transport section gives TLS/auth"
    )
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
