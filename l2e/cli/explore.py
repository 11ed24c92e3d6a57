"""The `l2e explore` and `l2e bench` commands."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from l2e.cli.options import add_config_args, parse_seeds, sim_config
from l2e.sim.homes import BUILTIN_HOMES
from l2e.sim.sensor_profiles import SENSOR_PROFILES


def _sim_config(args) -> object:
    from dataclasses import replace

    config = sim_config(args)

    if getattr(args, "sensor", None):
        config = replace(config, sensor_profile=args.sensor)
    if getattr(args, "budget", None):
        config = replace(config, time_budget_s=args.budget)
    if getattr(args, "budget_scale", None):
        config = replace(config, time_budget_scale=args.budget_scale)
    return config


def cmd_explore(args: argparse.Namespace) -> int:
    from l2e.evaluation.episode import evaluation_env, run_episode
    from l2e.evaluation.planners import LEARNED, make_planner

    # one torch thread for the policy's inference, as the actors and `l2e bench` use: a second
    # one buys little on one state and collapses when anything else runs (an episode 17-37 s
    # instead of 4 s, #27)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    if args.planner.startswith("l2e"):
        import torch

        torch.set_num_threads(1)

    planner_spec = args.planner
    if planner_spec in LEARNED and args.checkpoint:
        planner_spec = f"{planner_spec}:{args.checkpoint}"
    planner = make_planner(planner_spec)
    planner.name = planner_spec
    env = evaluation_env(args.home, _sim_config(args), planner)
    recorder = None
    if args.render:
        from l2e.evaluation.render_run import RunRecorder

        recorder = RunRecorder(args.render)
    result = run_episode(env, planner, args.seed, on_step=recorder.on_step if recorder else None)
    if recorder:
        path = recorder.save(env, env._info())
        if not args.json:
            print(f"wrote {path}")
    if args.json:
        print(json.dumps(result.summary()))
    else:
        print(
            f"{result.home} / {result.planner} / seed {result.seed}: explored {result.explored_m2:.1f} m2 "
            f"in {result.sim_time_s:.0f} s (coverage {result.coverage:.1%}), collisions {result.collisions}, "
            f"{result.decisions} decisions, {'complete' if result.terminated else 'budget reached'}, "
            f"wall {result.wall_s:.1f} s"
        )
    return 0


def bench_plan(homes: list[str], planners: list[str], seeds: list[int], out: str) -> str:
    """The run's size before it starts: `--seeds 1000` is a count of a thousand start seeds,
    not seed 1000, and a bench of many plans multiplies it."""
    named = f"seed {seeds[0]}" if len(seeds) == 1 else f"{len(seeds)} seeds {seeds[0]}..{seeds[-1]}"
    total = len(homes) * len(planners) * len(seeds)
    return (f"l2e bench: {total} episodes ({len(homes)} homes x {len(planners)} planners x "
            f"{named}) -> {out}")  # fmt: skip


def cmd_bench(args: argparse.Namespace) -> int:
    from l2e.evaluation.bench import (
        best_lambda,
        included_episodes,
        load_results,
        run_bench,
        write_outputs,
    )
    from l2e.evaluation.bench_journal import JOURNAL_NAME, BenchJournal
    from l2e.sim.home_source import LARGE_SUITE, check_home_spec, plan_files

    if args.homes == "all":
        homes = list(BUILTIN_HOMES)
    elif args.homes == "large":
        homes = list(LARGE_SUITE)
    elif args.homes.startswith("plans:") or Path(args.homes).is_dir():
        homes = plan_files(args.homes)
    else:
        homes = [h for h in args.homes.split(",") if h]
    for home in homes:
        check_home_spec(home)  # a clear error for a bad name before any work
    planners = [p for p in args.planners.split(",") if p]
    if args.lambdas:
        try:
            lambdas = [float(x) for x in args.lambdas.split(",")]
        except ValueError:
            raise ValueError(
                f"--lambdas expects numbers separated by commas, got '{args.lambdas}'"
            ) from None
        planners = [p for p in planners if p != "nfig"] + [f"nfig:{x:g}" for x in lambdas]
    seeds = parse_seeds(args.seeds)
    config = _sim_config(args)
    earlier = load_results(args.include) if args.include else []  # a bad path fails before the run
    if not planners:  # --planners "": the tables of the included episodes, nothing run
        if not earlier:
            raise ValueError(
                "--planners is empty: name planners, or --include episodes to tabulate"
            )
        results = earlier
    else:
        print(bench_plan(homes, planners, seeds, args.out), file=sys.stderr)
        # a bench cut short goes on from its journal when the same command runs again
        journal = BenchJournal(Path(args.out) / JOURNAL_NAME, homes, planners, seeds, config)
        results = run_bench(homes, planners, seeds, config, workers=args.workers, journal=journal)
        results = [*included_episodes(earlier, results, args.include), *results]
    paths = write_outputs(results, Path(args.out))
    if planners:
        journal.remove()
    print(paths["table"].read_text())
    if args.lambdas:
        best, scores = best_lambda(results)
        for value, score in scores.items():
            print(f"lambda {value:g}: mean area relative to the home's average {score:.3f}")
        print(f"best lambda on average over the homes: {best:g}")
        (Path(args.out) / "lambda_sweep.json").write_text(
            json.dumps({"best": best, "scores": scores})
        )
    print(f"wrote {', '.join(str(p) for p in paths.values())}")
    return 0


def add_explore_commands(sub) -> None:
    _add_explore(sub)
    _add_bench(sub)


def _add_explore(sub) -> None:
    explore = sub.add_parser(
        "explore", help="run one exploration episode and print explored area, coverage, collisions"
    )
    explore.add_argument(
        "--home",
        default="furnished_home_1",
        help="built-in name, .json plan, generated:SEED, or large:K (the large suite, K 0-19)",
    )
    explore.add_argument(
        "--planner",
        default="nf",
        help="nf, ig, nfig[:LAMBDA], rs, tour[:DETOUR_WEIGHT] (the tour planner), l2e[@T][:CHECKPOINT] (sampled, at temperature T or the "
        "checkpoint's, keeping goals as it trained), l2e-hold[/N][@T][:CHECKPOINT] (its goal kept until reached or gone, or for N decisions at most), "
        "l2e-better[@T][:CHECKPOINT] (its goal left only for one the policy prefers), "
        "l2e-greedy[:CHECKPOINT] or l2e-q[:CHECKPOINT] (the critics' argmax); "
        "A.pt+B.pt as CHECKPOINT averages the policies",
    )
    explore.add_argument("--checkpoint", help="checkpoint for --planner l2e")
    explore.add_argument("--seed", type=int, default=0, help="start-pose seed")
    explore.add_argument("--sensor", choices=list(SENSOR_PROFILES), help="robot sensor profile")
    explore.add_argument("--budget", type=float, help="time budget in s (default: the home's)")
    add_config_args(explore, positional=False, help="run config YAML: its sim section sets the env")
    explore.add_argument(
        "--render", metavar="OUT", help="draw the run: .gif (animation) or .png (final map)"
    )
    explore.add_argument("--json", action="store_true", help="print one JSON line")
    explore.set_defaults(func=cmd_explore)


def _add_bench(sub) -> None:
    bench = sub.add_parser(
        "bench",
        help="benchmark planners over homes and seeds (Table I)",
        description="Play every planner on every home and start seed, the same seeds for every "
        "planner, and write OUT/episodes.json, episodes.csv, table.md (area, coverage of the explorable "
        "area, T90/T99, AUC, path, goal switches, each planner against NF+IG episode by episode), "
        "area plots and coverage.png. With a learned "
        "planner (l2e...) the table gives its margin over the best baseline of each home, the mean "
        "over homes and the wins, its mean margin over each baseline, and with 20 or more homes "
        "(floor plans) a 95 % bootstrap interval of the mean margin.",
    )
    bench.add_argument(
        "--homes",
        default="all",
        help="'all' (the five built-in homes), 'large' (the 20 large generated homes, large:0 .. "
        "large:19), a comma list of homes, a folder of .json plans, or one half of it "
        "(plans:FOLDER#train or plans:FOLDER#heldout, split by a hash of each file name); "
        "'large-train' or 'generated' draws a training home per start seed, as pick-temperature does",
    )
    bench.add_argument(
        "--planners",
        default="nf,ig,nfig,rs",
        help="comma list: nf,ig,nfig[:L],rs,tour[:W],l2e[@T][:PATH],l2e-hold[/N][@T][:PATH],"
        "l2e-better[@T][:PATH],l2e-greedy[:PATH],l2e-q[:PATH]; PATH may be "
        "A.pt+B.pt+... (an ensemble: the mean of the policies' distributions)",
    )
    bench.add_argument("--seeds", default="10", help="a count (10), a list (0,3) or a range (0-9)")
    bench.add_argument("--lambdas", help="NF+IG lambda sweep, e.g. 1,5,10,20,50")
    bench.add_argument("--workers", type=int, help="worker processes (default: one per core)")
    bench.add_argument("--sensor", choices=list(SENSOR_PROFILES))
    bench.add_argument("--budget", type=float, help="time budget in s for every home")
    bench.add_argument("--budget-scale", type=float,
                       help="multiply every home's budget, e.g. 0.5 where the baselines saturate")  # fmt: skip
    add_config_args(bench, positional=False, help="run config YAML: its sim section sets the env")
    bench.add_argument("--out", default="runs/bench", help="output folder")
    bench.add_argument("--include", metavar="EPISODES_JSON",
                       help="add the episodes of an earlier run (same seeds) to the table, e.g. the baselines; "
                       "with --planners '' only tabulate them again")  # fmt: skip
    bench.set_defaults(func=cmd_bench)
