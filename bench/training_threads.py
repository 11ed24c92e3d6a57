"""Training throughput against the learner's torch threads: `l2e launch` of a training config, the
learner and its actor on this machine's cores, SAC updates/s and env steps/s in the SAC phase.

    python bench/training_threads.py [--configs A.yaml,B.yaml] [--threads 1,2] [--repeats 2]
                                     [--seconds 150] [--out bench/results]

`bench/learner_speed.py` times the learner alone; a training run shares the cores with the
actors, and two torch threads beside another busy process wait on each other at every parallel
region (docs/scaling.md). Each launch is the config as it trains, but for a short behaviour
cloning (2 demonstration episodes, 50 updates), so that SAC starts within a minute; the rates are
taken from the learner's metrics log over the last `--window` seconds of the SAC phase (the
launch's own averages run from its start, BC included). Thread counts alternate (1, 2, 1, 2) so
that a drift of the machine falls on both. Defaults: the shipped config and the config #26 trains.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from common import add_out, report  # noqa: E402

from l2e.common.mcaplog import LogReader  # noqa: E402

ROOT = Path(__file__).parents[1]
CONFIGS = (
    "deploy/train_mix_plans.yaml",
    "deploy/experiments/train_mix_plans_attention_hold_path_defaults.yaml",
)
SHORT_BC = ("learner.bc.demo_episodes=2", "learner.bc.updates=50")


def sac_rates(log: Path, window_s: float) -> tuple[float, float, float]:
    """(SAC updates/s, env steps/s, seconds measured) over the last `window_s` of the SAC phase."""
    points = [
        (time_ns / 1e9, record.get("sac_updates", 0), record.get("received", 0))
        for _, time_ns, record in LogReader(log, {"/learner/metrics"})
        if record.get("phase") == "sac" and record.get("sac_updates", 0) > 0
    ]
    if len(points) < 2:
        return 0.0, 0.0, 0.0
    end = points[-1]
    start = next(p for p in points if p[0] >= end[0] - window_s)
    seconds = end[0] - start[0]
    if seconds <= 0:
        return 0.0, 0.0, 0.0
    return (end[1] - start[1]) / seconds, (end[2] - start[2]) / seconds, seconds


def launch(config: str, threads: int, seconds: float, runs: Path, run_id: str) -> Path:
    sets = [*SHORT_BC, f"learner.threads={threads}"]
    command = [sys.executable, "-m", "l2e.cli", "launch", str(ROOT / config), "--runs", str(runs),
               "--run-id", run_id, "--quiet", "--max-seconds", str(seconds)]  # fmt: skip
    for item in sets:
        command += ["--set", item]
    # exit 3: stopped by --max-seconds before the schedule ended, as meant here
    done = subprocess.run(command, capture_output=True, text=True, timeout=seconds + 120)
    if done.returncode not in (0, 3):
        raise SystemExit(f"l2e launch {config} failed ({done.returncode}): {done.stderr[-500:]}")
    return runs / run_id / "learner.mcap"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--configs", default=",".join(CONFIGS), help="comma separated")
    parser.add_argument("--threads", default="1,2", help="learner threads, comma separated")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--seconds", type=float, default=150.0, help="wall seconds per launch")
    parser.add_argument("--window", type=float, default=60.0, help="seconds of SAC measured")
    args = add_out(parser).parse_args()
    rows = []
    with tempfile.TemporaryDirectory(prefix="l2e_bench_") as scratch:
        for config in args.configs.split(","):
            for repeat in range(args.repeats):
                for threads in [int(t) for t in args.threads.split(",")]:
                    run_id = f"{Path(config).stem}-t{threads}-r{repeat}"
                    log = launch(config, threads, args.seconds, Path(scratch), run_id)
                    updates, steps, measured = sac_rates(log, args.window)
                    rows.append([Path(config).stem, threads, repeat, updates, steps, measured])
                    print(rows[-1], flush=True)
    report("training_threads",
           ["config", "learner threads", "repeat", "SAC updates/s", "env steps/s", "s measured"],
           rows, {"seconds": args.seconds, "window_s": args.window, "bc": list(SHORT_BC)},
           out_dir=args.out)  # fmt: skip


if __name__ == "__main__":
    main()
