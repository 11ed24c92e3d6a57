"""Memory of `l2e inspect` on a one-hour run's log.

    python bench/inspect_memory.py [--hours 1] [--steps-per-s 10]
Writes an actor log as a run of that length writes it: one /actor/step record per decision and
the viewer's messages (/map, /tf, /robot/pose, /scene) with every one (`log_maps_every` 1), at the
decision rate of one actor on this machine (`--steps-per-s`, about 10), from real NF decisions in
furnished_home_2 (600 recorded, replayed in a cycle), plus a learner log with a status record per
second. Then runs `l2e inspect` on the folder in a fresh process and reports its peak resident
memory, against the same process decoding every message (what inspect did before it read only
its channels). Target: under 300 MB for one hour.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from common import add_out, report  # noqa: E402
from mcap_encoding import record_episode  # noqa: E402

from l2e.common import scene_msgs  # noqa: E402
from l2e.common.mcaplog import McapLog  # noqa: E402


def write_run(folder: Path, decisions: int, frames: list[dict]) -> None:
    actor = McapLog(folder / "actor-0.mcap")
    learner = McapLog(folder / "learner.mcap")
    episode, area = 0, 0.0
    for step in range(decisions):
        f = frames[step % len(frames)]
        if step % len(frames) == 0 and step:
            actor.write("/actor/episode", {"actor_id": 0, "episode": episode, "home": "furnished_home_2",
                                           "explored_m2": area, "collisions": 0, "steps": len(frames),
                                           "policy_version": step // 1000}, "l2e.Episode")  # fmt: skip
            episode += 1
        area = float((f["grid"] == 0).sum()) * f["cell"] ** 2
        x, y, heading = f["pose"]
        actor.write("/actor/step", {
            "actor_id": 0, "episode": episode, "step": step, "sim_time_s": float(step % len(frames)), "x_m": x,
            "y_m": y, "heading_rad": heading, "action": 0, "reward": 0.1, "explored_m2": area,
            "num_viewpoints": len(f["viewpoints"]), "collisions": 0, "home": "furnished_home_2",
            "policy_version": step // 1000,
        }, "l2e.Step")  # fmt: skip
        now = actor.now_ns()
        actor.write_proto("/map", scene_msgs.grid_msg(f["grid"], f["origin"], f["cell"], now), now)
        actor.write_proto("/tf", scene_msgs.robot_transform_msg(x, y, heading, now), now)
        actor.write_proto("/robot/pose", scene_msgs.robot_pose_msg(x, y, heading, now), now)
        actor.write_proto(
            "/scene", scene_msgs.scene_msg(f["viewpoints"], f["goal"], f["path"], now), now
        )
        if step % 10 == 0:
            learner.write("/learner/metrics", {"phase": "sac", "sac_updates": step, "replay": 5000,
                                               "losses/qf_loss": 0.1, "losses/alpha": 0.2}, "l2e.LearnerMetrics")  # fmt: skip
    actor.close()
    learner.close()


def peak_memory_mb(code: str) -> tuple[float, float]:
    """Peak RSS (MB: VmHWM, as the process reports it at its end; ru_maxrss would carry this
    parent's size over the fork) and wall seconds of `code` run in a fresh interpreter."""
    start = time.perf_counter()
    report_peak = ("\nimport sys; hwm = [l for l in open('/proc/self/status') if l.startswith('VmHWM')][0]; "
                   "print('PEAK', hwm.split()[1], file=sys.stderr)")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code + report_peak], check=True, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True, timeout=3600)  # fmt: skip
    peak_kb = int(out.stderr.rsplit("PEAK", 1)[1].split()[0])
    return peak_kb / 1024, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--hours", type=float, default=1.0, help="run length the log stands for (default 1)"
    )
    parser.add_argument(
        "--steps-per-s",
        type=float,
        default=10.0,
        help="decisions per second of one actor (default 10)",
    )
    args = add_out(parser).parse_args()
    decisions = int(args.hours * 3600 * args.steps_per_s)
    frames = record_episode(600)
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        run = Path(folder)
        write_run(run, decisions, frames)
        size_mb = sum(p.stat().st_size for p in run.glob("*.mcap")) / 1e6
        inspect = f"from l2e.cli import main; main(['inspect', {str(run)!r}, '--export', 'csv'])"
        everything = textwrap.dedent(f"""
            from l2e.common.mcaplog import read_messages
            results = [read_messages(p) for p in sorted(__import__('pathlib').Path({str(run)!r}).glob('*.mcap'))]
            print(sum(len(r.messages) for r in results))
        """)
        for name, code in (
            ("l2e inspect (its channels)", inspect),
            ("decode every message", everything),
        ):
            memory_mb, wall_s = peak_memory_mb(code)
            rows.append([name, decisions, size_mb, memory_mb, wall_s])
    report("inspect_memory", ["reader", "decisions", "log MB", "peak RSS MB", "wall s"], rows,
           {"hours": args.hours, "steps_per_s": args.steps_per_s}, out_dir=args.out)  # fmt: skip


if __name__ == "__main__":
    main()
