"""`l2e serve` against `l2e explore`: the same planner, home and seed, once with the explorer as a
ROS 2 node driving the simulator over the wire (`l2e sim-robot`, lockstep) and once in process.

    python bench/serve_closed_loop.py [--out bench/results] [--planners nf,nfig,tour,l2e] [--seeds 0]

Both sides run in this process, on two zenoh sessions over loopback; every message goes through CDR,
the attachment and rmw_zenoh's keys as it would to a robot. A row is one episode each way: the
explored m2, their difference, the collisions and the wall time of the ROS 2 episode.
"""

import argparse
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from common import add_out, report  # noqa: E402

from l2e.common.transport import TransportConfig  # noqa: E402
from l2e.evaluation.episode import evaluation_env, run_episode  # noqa: E402
from l2e.evaluation.planners import make_planner  # noqa: E402
from l2e.runs.serve import Serve, ServeConfig  # noqa: E402
from l2e.runs.sim_robot import SimRobot, SimRobotConfig  # noqa: E402
from l2e.sim.homes import BUILTIN_HOMES  # noqa: E402

PORT = 17447


def over_ros(planner: str, home: str, seed: int, budget_s: float, port: int):
    serve = Serve(ServeConfig(planner=planner, seed=seed, use_sim_time=True, stuck_timeout_s=4.0,
                              budget_s=budget_s, transport=TransportConfig(listen=(f"tcp/127.0.0.1:{port}",))))  # fmt: skip
    serve.open()
    stop = threading.Event()
    thread = threading.Thread(target=lambda: serve.run(stop), daemon=True)
    thread.start()
    start = time.perf_counter()
    try:
        robot = SimRobot(SimRobotConfig(home=home, seed=seed,
                                        transport=TransportConfig(connect=(f"tcp/127.0.0.1:{port}",))))  # fmt: skip
        result = robot.run()
    finally:
        stop.set()
        thread.join(30)
        serve.close()
    return result, time.perf_counter() - start


def main() -> None:
    parser = add_out(argparse.ArgumentParser(description=__doc__.split("\n\n")[0]))
    parser.add_argument("--planners", default="nf,nfig,tour,l2e")
    parser.add_argument("--seeds", default="0")
    parser.add_argument("--homes", default=",".join(BUILTIN_HOMES))
    args = parser.parse_args()
    rows, port = [], PORT
    for planner in args.planners.split(","):
        for home in args.homes.split(","):
            for seed in (int(s) for s in args.seeds.split(",")):
                p = make_planner(planner)
                env = evaluation_env(home, None, p)
                local = run_episode(env, p, seed)
                remote, wall_s = over_ros(planner, home, seed, env.budget_s, port)
                port += 1
                rows.append([planner, home, seed, remote.explored_m2, local.explored_m2,
                             remote.explored_m2 - local.explored_m2, remote.collisions, local.collisions,
                             remote.reason, round(wall_s, 1)])  # fmt: skip
    same = sum(abs(r[5]) < 1e-6 for r in rows)
    report("serve_closed_loop",
           ["planner", "home", "seed", "serve m2", "explore m2", "difference m2", "serve collisions",
            "explore collisions", "ended", "serve wall s"], rows,
           {"identical": same, "episodes": len(rows)}, args.out)  # fmt: skip
    print(f"{same} of {len(rows)} episodes identical to the m2")


if __name__ == "__main__":
    main()
