"""Whether more training pays: the policies a config's runs held after N SAC decisions, played on
the same homes and seeds against the rules, with the training wall time it took to get there.

A run trained further (`l2e launch ... --resume --set schedule.sac_env_steps=2N`) keeps one acting
snapshot per epoch (epochs/epoch-NNN.pt), so a point of the curve needs no extra training: the
`window` snapshots ending at N decisions are each played sampled as trained (T 1) and averaged,
which steadies a single snapshot's noise. The wall time is the learner's logs' span up to the point
(each resumed log counted from its own start, so time between a stop and its resume is not).
A run not trained to a point is left out of that point (a note says so; the table counts the runs
of each point), so a curve can be drawn while one run of a config has gone further than the others.

  python -m l2e.evaluation.learning_curve --runs runs/A,runs/B,runs/C --points 9600,19200 \
      --baselines runs/baselines/episodes.json --out runs/curve
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from l2e.common.mcaplog import LogReader
from l2e.evaluation.bench import load_results, mean_interval_cell, run_bench
from l2e.evaluation.episode import EpisodeResult
from l2e.evaluation.training_seeds import baselines_of, margins_by_home
from l2e.sim.env import SimConfig


@dataclass(frozen=True)
class CurvePoint:
    """One run at one point: its snapshots' mean area and margin over the best rule of each home."""

    run: str
    decisions: int
    wall_min: float | None
    explored_m2: float
    margin_pct: float


def training_wall_s(run_dir: Path) -> list[tuple[int, float]]:
    """(SAC decisions, training wall seconds) along a run, from its learner logs' metrics: each
    log (learner.mcap, learner.r1.mcap, ...) adds the time from its first record."""
    logs = sorted(run_dir.glob("learner*.mcap"), key=lambda p: (len(p.name), p.name))
    points: list[tuple[int, float]] = []
    offset_s = 0.0
    for log in logs:
        start_ns = last_ns = None
        for _, time_ns, record in LogReader(log, {"/learner/metrics"}):
            start_ns = time_ns if start_ns is None else start_ns
            last_ns = time_ns
            points.append(
                (int(record.get("sac_env_steps", 0)), offset_s + (time_ns - start_ns) / 1e9)
            )
        if start_ns is not None:
            offset_s += (last_ns - start_ns) / 1e9
    return points


def wall_min_at(points: list[tuple[int, float]], decisions: int) -> float | None:
    """Minutes of training when the run first logged `decisions` SAC decisions (None if never)."""
    reached = [wall for steps, wall in points if steps >= decisions]
    return min(reached) / 60 if reached else None


def epoch_snapshot(run_dir: Path, epoch: int) -> Path:
    """Where a run keeps its acting policy after SAC epoch `epoch` (the learner's naming,
    l2e.learner.learner.epoch_snapshot: evaluation does not import the learner)."""
    return Path(run_dir) / "epochs" / f"epoch-{epoch:03d}.pt"


def snapshots_at(run_dir: Path, decisions: int, epoch_env_steps: int, window: int) -> list[Path]:
    """The `window` epoch snapshots ending at `decisions` SAC decisions; a missing one is an error
    (the run was not trained that far)."""
    last = decisions // epoch_env_steps
    paths = [epoch_snapshot(run_dir, e) for e in range(max(1, last - window + 1), last + 1)]
    missing = [p for p in paths if not p.is_file()]
    if missing:
        raise ValueError(f"{run_dir}: no snapshot {missing[0].name} (trained to {decisions}?)")
    return paths


def epoch_env_steps_of(run_dir: Path) -> int:
    """The run's epoch length, from the config its learner saved in each snapshot."""
    import torch

    snapshot = next(iter(sorted((run_dir / "epochs").glob("epoch-*.pt"))), None)
    if snapshot is None:
        raise ValueError(f"{run_dir}: no epochs/epoch-*.pt snapshots")
    extra = torch.load(snapshot, map_location="cpu", weights_only=True).get("extra", {})
    return int(extra.get("config", {}).get("schedule", {}).get("epoch_env_steps", 240))


def plan_points(
    runs: list[Path], points: list[int], window: int
) -> tuple[dict[tuple[Path, int], list[Path]], list[str]]:
    """The snapshots of each (run, point), and a line for each run left out of a point because it
    was not trained that far: runs of one config are often at different lengths mid-experiment
    (one resumed further than the others), and the curve shows what exists. A point no run
    reached is an error, as is a run with no snapshots at all."""
    plan: dict[tuple[Path, int], list[Path]] = {}
    left_out: dict[int, list[str]] = {n: [] for n in points}
    for run in runs:
        epoch_env_steps = epoch_env_steps_of(run)
        for n in points:
            try:
                plan[(run, n)] = snapshots_at(run, n, epoch_env_steps, window)
            except ValueError as missing:
                left_out[n].append(f"{missing}; left out of the {n:,} point")
    for n in points:
        if not any(point == n for _, point in plan):
            raise ValueError(f"--points: no run was trained to {n:,} ({left_out[n][0]})")
    return plan, [line for n in points for line in left_out[n]]


def learning_curve(
    runs: list[Path],
    points: list[int],
    homes: list[str],
    seeds: list[int],
    baselines: list[EpisodeResult],
    window: int = 3,
    progress: bool = True,
    note: Callable[[str], None] = lambda line: None,
) -> list[CurvePoint]:
    """Every run at every point it was trained to, its snapshots played on `homes` x `seeds`
    against `baselines` (episodes of the rules on the same homes and seeds); `note` gets a line
    for each run left out of a point, before any episode is played."""
    plan, left_out = plan_points(runs, points, window)
    for line in left_out:
        note(line)
    planners = [f"l2e@1:{path}" for paths in plan.values() for path in paths]
    episodes = run_bench(homes, planners, seeds, SimConfig(), progress=progress)
    kept = [r for r in baselines if r.home in homes and r.seed in seeds]
    rules = baselines_of(kept)
    if not rules:
        raise ValueError("the baselines' episodes have none of these homes and seeds")
    everything = [*kept, *episodes]
    curve = []
    for (run, n), paths in plan.items():
        specs = [f"l2e@1:{path}" for path in paths]
        areas = [np.mean([r.explored_m2 for r in episodes if r.planner == s]) for s in specs]
        margins = [np.mean(list(margins_by_home(everything, s, rules).values())) for s in specs]
        curve.append(
            CurvePoint(str(run), n, wall_min_at(training_wall_s(run), n),
                       float(np.mean(areas)), float(np.mean(margins)))
        )  # fmt: skip
    return curve


def markdown(curve: list[CurvePoint], base: int) -> str:
    """Per point: each run's margin, their mean with a Student-t interval, area and wall time."""
    lines = ["| SAC decisions | x | runs | margin over the best rule per home, each run (%) "
             "| mean ± 95 % | explored m2 (mean) | training wall min (mean) |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    for n in sorted({p.decisions for p in curve}):
        at = [p for p in curve if p.decisions == n]
        margins = np.array([p.margin_pct for p in at])
        mean = mean_interval_cell(margins)
        walls = [p.wall_min for p in at if p.wall_min is not None]
        wall = f"{np.mean(walls):.0f}" if walls else "-"
        lines.append(
            f"| {n:,} | {n / base:g} | {len(at)} | {' / '.join(f'{m:+.1f}' for m in margins)} | "
            f"{mean} | {np.mean([p.explored_m2 for p in at]):.1f} | "
            f"{wall} |"
        )
    return "\n".join(lines) + "\n"


def plot(curve: list[CurvePoint], path: Path, base: int) -> Path:
    """Margin over the best rule against SAC decisions (log 2 axis) and against wall time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (by_steps, by_time) = plt.subplots(1, 2, figsize=(10, 4), dpi=100, sharey=True)
    for run in dict.fromkeys(p.run for p in curve):
        mine = sorted((p for p in curve if p.run == run), key=lambda p: p.decisions)
        label = Path(run).name
        by_steps.plot([p.decisions / base for p in mine], [p.margin_pct for p in mine], "o-",
                      alpha=0.6, label=label)  # fmt: skip
        timed = [p for p in mine if p.wall_min is not None]
        by_time.plot([p.wall_min for p in timed], [p.margin_pct for p in timed], "o-", alpha=0.6,
                     label=label)  # fmt: skip
    points = sorted({p.decisions for p in curve})
    means = [np.mean([p.margin_pct for p in curve if p.decisions == n]) for n in points]
    by_steps.plot([n / base for n in points], means, "k-", linewidth=2, label="mean of the runs")
    all_runs = len({p.run for p in curve})
    for n, mean in zip(points, means, strict=True):
        reached = sum(p.decisions == n for p in curve)
        if reached < all_runs:  # a mean of fewer runs than the others: say so on the chart
            by_steps.annotate(f"{reached} of {all_runs} runs", (n / base, mean), fontsize=7,
                              textcoords="offset points", xytext=(4, -10))  # fmt: skip
    by_steps.set_xscale("log", base=2)
    by_steps.set_xticks([n / base for n in points], [f"{n / base:g}x" for n in points])
    by_steps.set_xlabel(f"SAC decisions (1x = {base:,})")
    by_time.set_xlabel("training wall time (min)")
    by_steps.set_ylabel("margin over the best rule of each home (%)")
    for ax in (by_steps, by_time):
        ax.axhline(0, color="grey", linewidth=0.5)
        ax.legend(fontsize=7)
    fig.suptitle("learning curve: the policy after N SAC decisions against the rules")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def _ints(text: str, what: str, least: int) -> list[int]:
    try:
        values = [int(x) for x in text.split(",") if x]
    except ValueError:
        raise ValueError(f"{what} expects integers separated by commas, got '{text}'") from None
    if not values or min(values) < least:
        raise ValueError(f"{what} expects integers of at least {least}, got '{text}'")
    return values


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m l2e.evaluation.learning_curve",
        description="The learning curve of a config's runs: their epoch snapshots at each point "
        "(SAC decisions), played sampled as trained on the homes and seeds against the rules' "
        "episodes; writes curve.md, curve.json and curve.png under --out.",
    )
    parser.add_argument("--runs", required=True, help="comma list of training run folders")
    parser.add_argument("--points", required=True, help="SAC decisions, e.g. 9600,19200,38400")
    parser.add_argument("--homes", default="all",
                        help="'all' (the built-in homes) or a comma list (default: all)")  # fmt: skip
    parser.add_argument("--seeds", default="0,1", help="start seeds, comma list (default: 0,1)")
    parser.add_argument("--baselines", required=True, type=Path,
                        help="episodes.json of the rules on these homes and seeds (l2e bench)")  # fmt: skip
    parser.add_argument("--window", type=int, default=3,
                        help="snapshots averaged per point, ending at it (default: 3)")  # fmt: skip
    parser.add_argument("--base", type=int, default=9600, help="the 1x of the axis (default: 9600)")
    parser.add_argument("--out", type=Path, default=Path("runs/curve"))
    args = parser.parse_args(argv)
    try:
        from l2e.sim.homes import BUILTIN_HOMES

        homes = list(BUILTIN_HOMES) if args.homes == "all" else args.homes.split(",")
        unknown = [h for h in homes if h not in BUILTIN_HOMES]
        if unknown:
            raise ValueError(
                f"--homes: unknown home '{unknown[0]}' (built-in: {', '.join(BUILTIN_HOMES)})"
            )
        if args.window < 1:
            raise ValueError(f"--window must be at least 1, got {args.window}")
        runs = [Path(r) for r in args.runs.split(",") if r]
        for run in runs:
            if not run.is_dir():
                raise ValueError(f"--runs: no such run folder {run}")
        points, seeds = _ints(args.points, "--points", 1), _ints(args.seeds, "--seeds", 0)
        baselines = load_results(args.baselines)
        curve = learning_curve(
            runs, points, homes, seeds, baselines, args.window,
            note=lambda line: print(f"{parser.prog}: note: {line}", file=sys.stderr),
        )  # fmt: skip
    except ValueError as error:
        print(f"{parser.prog}: error: {error}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    table = markdown(curve, args.base)
    (args.out / "curve.md").write_text(table)
    (args.out / "curve.json").write_text(json.dumps([asdict(p) for p in curve], indent=2))
    plot(curve, args.out / "curve.png", args.base)
    print(table, end="")
    print(f"-> {args.out}/curve.md, curve.json, curve.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
