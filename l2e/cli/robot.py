"""The `l2e serve` and `l2e sim-robot` commands: the explorer as a ROS 2 node, and the simulator
playing a ROS 2 robot for it (docs/robot.md)."""

from __future__ import annotations

import argparse
import json
import logging
import sys
import threading
from dataclasses import asdict

from l2e.cli.options import positive
from l2e.sim.sensor_profiles import SENSOR_PROFILES

SERVE_HELP = """\
Run the explorer as a ROS 2 node over rmw_zenoh (ROS 2 Jazzy's Zenoh middleware): it reads the
map (nav_msgs/OccupancyGrid) and the robot's pose (tf map -> base_link, or a PoseStamped topic),
decides at 1 Hz and sends goals to Nav2 on /goal_pose. Start it next to a robot whose nodes run
with RMW_IMPLEMENTATION=rmw_zenoh_cpp and a router (ros2 run rmw_zenoh_cpp rmw_zenohd).

  l2e serve --planner l2e                       # the shipped policy, against the local router
  l2e sim-robot & l2e serve --use-sim-time      # against our simulator playing the robot
"""
SIM_ROBOT_HELP = """\
Play a ROS 2 robot over rmw_zenoh with the simulator: publish /map, /tf (map -> odom ->
base_link) and /clock, take goals on /goal_pose and drive to them (as Nav2 would), for
`l2e serve --use-sim-time` to explore with. By default it listens where rmw_zenoh's router would
(tcp/127.0.0.1:7447) and runs in lockstep with the explorer's decisions.
"""


def _stop_on_signals() -> threading.Event:
    import signal

    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    return stop


def _transport(args, default):
    from l2e.common.transport import TransportConfig

    if args.listen is None and args.connect is None:
        return default
    return TransportConfig(
        mode="peer", listen=tuple(args.listen or ()), connect=tuple(args.connect or ())
    )


def _log_to_stderr(quiet: bool) -> None:
    logging.basicConfig(
        level=logging.WARNING if quiet else logging.INFO, stream=sys.stderr,
        format="l2e serve: %(message)s",
    )  # fmt: skip


def cmd_serve(args: argparse.Namespace) -> int:
    stop = _stop_on_signals()
    import os

    os.environ.setdefault("OMP_NUM_THREADS", "1")  # one torch thread for inference, as explore
    from l2e.runs.serve import Serve, ServeConfig, default_transport, domain_id_from_environment

    _log_to_stderr(args.json)
    config = ServeConfig(
        planner=args.planner, seed=args.seed, distro=args.distro,
        domain_id=domain_id_from_environment() if args.domain_id is None else args.domain_id,
        namespace=args.namespace, node_name=args.node_name, map_topic=args.map_topic,
        pose_topic=args.pose_topic, map_frame=args.map_frame, base_frame=args.base_frame,
        goal_topic=args.goal_topic, use_sim_time=args.use_sim_time,
        decision_period_s=args.period, stuck_timeout_s=args.stuck_timeout,
        progress_along_path=args.progress_along_path,
        keep_returned_goal_clocks=args.keep_goal_clocks, budget_s=args.budget,
        goal_tolerance_m=args.goal_tolerance, transport=_transport(args, default_transport()),
    )  # fmt: skip
    if args.planner.startswith("l2e"):
        import torch

        torch.set_num_threads(1)
    serve = Serve(config)
    serve.open()
    try:
        result = serve.run(stop, max_decisions=args.max_decisions)
    finally:
        serve.close()
    if args.json:
        print(json.dumps(asdict(result)))
    else:
        print(
            f"l2e serve: {result.reason}; {result.decisions} decisions, {result.goals_sent} goals "
            f"sent, {result.explored_m2:.1f} m2 known on the last map, {result.rejected} messages rejected"
        )
    return 0


def cmd_sim_robot(args: argparse.Namespace) -> int:
    stop = _stop_on_signals()
    from dataclasses import replace

    from l2e.common.transport import TransportConfig
    from l2e.runs.sim_robot import SimRobot, SimRobotConfig
    from l2e.sim.env import SimConfig
    from l2e.sim.home_source import resolve_home

    resolve_home(args.home)  # a clear error for a bad name before any work
    sim = SimConfig()
    if args.sensor:
        sim = replace(sim, sensor_profile=args.sensor)
    if args.budget:
        sim = replace(sim, time_budget_s=args.budget)
    config = SimRobotConfig(
        home=args.home, seed=args.seed, sim=sim, distro=args.distro,
        domain_id=args.domain_id, lockstep=not args.realtime,
        transport=_transport(args, TransportConfig(listen=("tcp/127.0.0.1:7447",))),
    )  # fmt: skip
    result = SimRobot(config).run(stop)
    if args.json:
        print(json.dumps(asdict(result)))
    else:
        print(
            f"{result.home} / seed {result.seed}: explored {result.explored_m2:.1f} m2 in "
            f"{result.sim_time_s:.0f} s (coverage {result.coverage:.1%}), collisions "
            f"{result.collisions}, {result.goals} goals taken; ended: {result.reason}"
        )
    return 0


def _domain_id(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= 232:
        raise argparse.ArgumentTypeError(f"a ROS domain id is 0..232, got '{text}'")
    return value


def _endpoints(parser: argparse.ArgumentParser, listen_default: str, connect_default: str) -> None:
    parser.add_argument("--listen", action="append", metavar="ENDPOINT",
                        help=f"zenoh endpoint to listen on (repeatable; default: {listen_default})")  # fmt: skip
    parser.add_argument("--connect", action="append", metavar="ENDPOINT",
                        help=f"zenoh endpoint to connect to (repeatable; default: {connect_default})")  # fmt: skip
    parser.add_argument("--distro", default="jazzy", choices=["jazzy", "kilted"],
                        help="the ROS 2 distribution whose message definitions (type hashes) to speak")  # fmt: skip


def add_robot_commands(sub) -> None:
    serve = sub.add_parser("serve", help="run the explorer as a ROS 2 node (rmw_zenoh) for a real robot",
                           description=SERVE_HELP)  # fmt: skip
    serve.add_argument("--planner", default="nfig",
                       help="nf, ig, nfig[:LAMBDA], rs, tour[:W], or the learned policy l2e[@T][:CHECKPOINT]")  # fmt: skip
    serve.add_argument("--seed", type=int, default=0, help="seeds the planners that draw (rs, l2e)")
    serve.add_argument("--domain-id", type=_domain_id, default=None,
                       help="ROS_DOMAIN_ID (default: the environment's, else 0)")  # fmt: skip
    serve.add_argument("--namespace", default="/", help="the node's namespace")
    serve.add_argument("--node-name", default="l2e_explorer")
    serve.add_argument("--map-topic", default="/map")
    serve.add_argument("--pose-topic", default=None,
                       help="a geometry_msgs/PoseStamped topic in the map frame (default: the tf chain)")  # fmt: skip
    serve.add_argument("--map-frame", default="map")
    serve.add_argument("--base-frame", default="base_link")
    serve.add_argument("--goal-topic", default="/goal_pose")
    serve.add_argument("--use-sim-time", action="store_true",
                       help="decide on /clock's time (a simulator's), as the ROS parameter of that name")  # fmt: skip
    serve.add_argument("--period", type=positive, default=1.0, help="seconds between decisions")
    serve.add_argument("--stuck-timeout", type=positive, default=10.0,
                       help="blacklist a goal that brought no new area and no approach for this many seconds")  # fmt: skip
    serve.add_argument("--progress-along-path", action=argparse.BooleanOptionalAction, default=False,
                       help="measure a goal's approach along the way on the map, not in a straight line: "
                       "a goal round a wall is not blacklisted on the way round (default: off)")  # fmt: skip
    serve.add_argument("--keep-goal-clocks", action=argparse.BooleanOptionalAction, default=True,
                       help="a goal returned to before the map grows resumes its stuck clock: a planner "
                       "that alternates between goals without driving either has them blacklisted "
                       "(default: on)")  # fmt: skip
    serve.add_argument("--budget", type=positive, default=600.0,
                       help="the episode length in s that a learned planner's time features count down from")  # fmt: skip
    serve.add_argument("--goal-tolerance", type=float, default=0.0,
                       help="m a new goal must move before it is sent (0: every changed goal)")  # fmt: skip
    serve.add_argument(
        "--max-decisions", type=int, default=None, help="stop after this many decisions"
    )
    serve.add_argument(
        "--json", action="store_true", help="print the summary as JSON, log warnings only"
    )
    _endpoints(serve, "tcp/localhost:0", "tcp/localhost:7447, rmw_zenohd")
    serve.set_defaults(func=cmd_serve)

    robot = sub.add_parser("sim-robot", help="the simulator as a ROS 2 robot for `l2e serve`",
                           description=SIM_ROBOT_HELP)  # fmt: skip
    robot.add_argument(
        "--home", default="furnished_home_1", help="built-in name, .json, generated:SEED"
    )
    robot.add_argument(
        "--seed", type=int, default=0, help="the episode's seed: start pose as in l2e explore"
    )
    robot.add_argument("--sensor", choices=list(SENSOR_PROFILES), help="robot sensor profile")
    robot.add_argument("--budget", type=positive, help="time budget in s (default: the home's)")
    robot.add_argument("--domain-id", type=_domain_id, default=0, help="ROS_DOMAIN_ID")
    robot.add_argument("--realtime", action="store_true",
                       help="run in real time, driving to whatever goal came last (default: lockstep with the decisions)")  # fmt: skip
    robot.add_argument("--json", action="store_true", help="print the result as JSON")
    _endpoints(robot, "tcp/127.0.0.1:7447", "none")
    robot.set_defaults(func=cmd_sim_robot)
