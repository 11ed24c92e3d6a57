"""The `l2e train` command."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from l2e.cli.options import add_config_args, run_config, sim_config


def resolve_run_config(args: argparse.Namespace):
    overrides: dict = {}
    if args.steps is not None:
        overrides.setdefault("schedule", {})["sac_env_steps"] = args.steps
    if args.demo_episodes is not None:
        overrides.setdefault("learner", {}).setdefault("bc", {})["demo_episodes"] = (
            args.demo_episodes
        )
    if args.bc_updates is not None:
        overrides.setdefault("learner", {}).setdefault("bc", {})["updates"] = args.bc_updates
    if args.no_pretrain:
        overrides.setdefault("learner", {})["pretrain"] = False
    if args.no_entropy:
        overrides.setdefault("learner", {}).setdefault("sac", {})["entropy"] = False
    if args.seed is not None:
        overrides["seed"] = args.seed
    if args.name:
        overrides["run_name"] = args.name
    return run_config(args, overrides)


def cmd_train(args: argparse.Namespace) -> int:
    from l2e.common.terminal import human
    from l2e.runs.serial import run_serial

    config = resolve_run_config(args)
    if not args.serial:
        raise ValueError(
            "only `l2e train --serial` exists so far; the distributed run is `l2e launch`"
        )
    run_dir = Path(args.runs) / config.run_name
    summary = run_serial(config, run_dir, resume=args.resume, progress=not args.quiet)
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    counters = summary["counters"]
    print(f"done: {counters['sac_env_steps']} SAC env steps, {summary['sac_updates']} updates, "
          f"{counters['episodes']} episodes; last evaluation {human(summary.get('epochs', [None])[-1])} m2")  # fmt: skip
    print(
        f"checkpoint: {run_dir / 'checkpoint.pt'}; summary: {run_dir / 'summary.json'}; logs: l2e inspect {run_dir}"
    )
    return 0


def add_train_args(parser: argparse.ArgumentParser) -> None:
    add_config_args(parser)
    parser.add_argument(
        "--name", help="run name: files go to RUNS/NAME (default from the config: l2e)"
    )
    parser.add_argument("--runs", default="runs", help="folder of runs")
    parser.add_argument("--steps", type=int, help="SAC environment steps")
    parser.add_argument("--demo-episodes", type=int, help="NF demonstration episodes for BC")
    parser.add_argument("--bc-updates", type=int, help="behaviour-cloning gradient steps")
    parser.add_argument(
        "--no-pretrain", action="store_true", help="skip BC: a random encoder (ablation)"
    )
    parser.add_argument("--no-entropy", action="store_true", help="alpha fixed at 0 (ablation)")
    parser.add_argument("--seed", type=int)
    parser.add_argument(
        "--resume", action="store_true", help="continue from RUNS/NAME/checkpoint.pt"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress display")


def cmd_export(args: argparse.Namespace) -> int:
    """A small checkpoint for acting only: model weights and config, no optimizer or target."""
    from l2e.learner.learner import acting_copy, atomic_save

    state = _load_snapshot(Path(args.checkpoint))
    out = atomic_save(acting_copy(state), args.out)
    print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB)")
    return 0


def cmd_pick_epoch(args: argparse.Namespace) -> int:
    """Episodes of every epoch snapshot on the training home; the best becomes best.pt."""
    import shutil

    snapshots = sorted((Path(args.run_dir) / "epochs").glob("epoch-*.pt"))
    if not snapshots:
        raise ValueError(
            f"{args.run_dir}: no epochs/epoch-*.pt snapshots (train with l2e >= this version)"
        )
    if args.seeds < 1:
        raise ValueError(f"--seeds must be at least 1, got {args.seeds}")
    if args.smooth < 0:
        raise ValueError(f"--smooth must be >= 0, got {args.smooth}")
    if args.last is not None:
        if args.last < 1:
            raise ValueError(f"--last must be at least 1, got {args.last}")
        snapshots = snapshots[-args.last :]
    temperatures = parse_temperatures(args.temperatures)
    if len(temperatures) > 1 and args.greedy:
        raise ValueError("--temperatures is for the sampled policy: drop --greedy")
    if args.temperature_seeds < 1:
        raise ValueError(f"--temperature-seeds must be at least 1, got {args.temperature_seeds}")
    if not args.budget_scale > 0:
        raise ValueError(f"--budget-scale must be positive, got {args.budget_scale}")
    from l2e.sim.home_source import check_home_spec

    check_home_spec(args.home)
    if args.temperature_home is not None:
        check_home_spec(args.temperature_home)
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    prefix = "l2e-greedy" if args.greedy else "l2e"
    sim = sim_config(args)
    areas = mean_scores(args.home, [f"{prefix}:{path}" for path in snapshots], seeds, args.quiet,
                        args.budget_scale, SCORES[args.score], sim,
                        journal=Path(args.run_dir) / "pick_epoch.partial.jsonl")  # fmt: skip
    means = dict(zip(snapshots, areas.values(), strict=True))
    scores = dict(zip(means, smoothed(list(means.values()), args.smooth), strict=True))
    shown = "{:.1f} m2" if args.score == "area" else "AUC {:.3f}"
    for path, mean in means.items():
        print(f"{path.stem}: {shown.format(mean)} (with neighbours {shown.format(scores[path])})")
    best = max(scores, key=scores.get)
    out = Path(args.run_dir) / "best.pt"
    shutil.copyfile(best, out)
    summary = {"home": args.home, "seeds": seeds, "greedy": args.greedy, "smooth": args.smooth,
               "budget_scale": args.budget_scale, "score": args.score, "sets": args.sets,
               "means": {k.stem: v for k, v in means.items()},
               "scores": {k.stem: v for k, v in scores.items()}, "best": best.stem}  # fmt: skip
    print(f"best: {best.stem} ({shown.format(means[best])}, {shown.format(scores[best])} with "
          f"neighbours) -> {out}")  # fmt: skip
    if len(temperatures) > 1:
        first = seeds[-1] + 1
        summary |= pick_temperature(out, temperatures, args.temperature_home or args.home,
                                    list(range(first, first + args.temperature_seeds)), args.quiet,
                                    args.budget_scale, args.score, sim)  # fmt: skip
    (Path(args.run_dir) / "pick_epoch.json").write_text(json.dumps(summary, indent=2))
    return 0


def cmd_average_epochs(args: argparse.Namespace) -> int:
    """The mean of the last N epoch snapshots' weights, written as one checkpoint, then (with
    several --temperatures) its sampling temperature picked on the training home."""
    from l2e.learner.averaging import average_snapshots
    from l2e.learner.learner import atomic_save

    snapshots = sorted((Path(args.run_dir) / "epochs").glob("epoch-*.pt"))
    if not snapshots:
        raise ValueError(f"{args.run_dir}: no epochs/epoch-*.pt snapshots to average")
    if args.last < 1:
        raise ValueError(f"--last must be at least 1, got {args.last}")
    temperatures = parse_temperatures(args.temperatures)
    if args.temperature_seeds < 1:
        raise ValueError(f"--temperature-seeds must be at least 1, got {args.temperature_seeds}")
    snapshots = snapshots[-args.last :]
    states = [_load_snapshot(path) for path in snapshots]
    out = Path(args.out) if args.out else Path(args.run_dir) / "averaged.pt"
    atomic_save(average_snapshots(states), out)
    print(
        f"averaged {len(snapshots)} snapshots ({snapshots[0].stem} .. {snapshots[-1].stem}) -> {out}"
    )
    summary = {"averaged": [path.stem for path in snapshots]}
    if len(temperatures) > 1:
        seeds = list(range(args.first_seed, args.first_seed + args.temperature_seeds))
        summary |= pick_temperature(out, temperatures, args.home, seeds, args.quiet)
    out.with_suffix(".json").write_text(json.dumps(summary, indent=2))
    return 0


def cmd_pick_temperature(args: argparse.Namespace) -> int:
    """Only the temperature stage, for a checkpoint already picked: sample it at each of
    --temperatures on --seeds episodes of --home and record the best in it."""
    path = Path(args.checkpoint)
    if not path.is_file():
        raise ValueError(f"checkpoint not found: {path}")
    _load_snapshot(path)
    temperatures = parse_temperatures(args.temperatures)
    if len(temperatures) < 2:
        raise ValueError(
            f"--temperatures needs at least two to choose from, got '{args.temperatures}'"
        )
    if args.seeds < 1:
        raise ValueError(f"--seeds must be at least 1, got {args.seeds}")
    if not args.budget_scale > 0:
        raise ValueError(f"--budget-scale must be positive, got {args.budget_scale}")
    from l2e.sim.home_source import check_home_spec

    check_home_spec(args.home)
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    summary = pick_temperature(path, temperatures, args.home, seeds, args.quiet,
                               args.budget_scale, args.score, sim_config(args))  # fmt: skip
    summary["sets"] = args.sets
    path.with_suffix(".temperature.json").write_text(json.dumps(summary, indent=2))
    return 0


def _load_snapshot(path: Path) -> dict:
    """A checkpoint or epoch snapshot, or one line naming the file that is not one."""
    import pickle

    import torch

    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except (RuntimeError, EOFError, pickle.UnpicklingError) as error:
        raise ValueError(f"{path}: not a readable checkpoint ({error})") from None
    if not isinstance(state, dict) or not isinstance(state.get("model"), dict):
        raise ValueError(f"{path}: not an l2e checkpoint (no model weights)")
    return state


def pick_temperature(
    checkpoint: Path,
    temperatures: list[float],
    home: str,
    seeds: list[int],
    quiet: bool,
    budget_scale: float = 1.0,
    score: str = "area",
    sim=None,
) -> dict:
    """The sampling temperature with the best mean on fresh seeds of `home` (the ones that picked
    the snapshot would favour the temperature it was picked at), recorded in the checkpoint for
    `--planner l2e`. `home` may draw a home per seed (`large-train`, `generated`): the training
    home alone can hide what a temperature does where there are many more viewpoints to choose
    between (docs/results.md, the large suite). `score` is the final explored area ("area", m2)
    or the area under the coverage curve ("auc", 0..1): at budgets long enough for the final area
    to saturate, only the curve still tells a policy that maps the home early from one that gets
    there late."""
    import torch

    from l2e.common.policy import TEMPERATURE_KEY
    from l2e.learner.learner import atomic_save

    specs = [f"l2e@{t}:{checkpoint}" for t in temperatures]  # exact: distinct T, distinct spec
    areas = mean_scores(home, specs, seeds, quiet, budget_scale, SCORES[score], sim,
                        journal=Path(checkpoint).parent / "pick_temperature.partial.jsonl")  # fmt: skip
    means = dict(zip(temperatures, areas.values(), strict=True))
    for t, mean in means.items():
        print(f"temperature {t:g}: {mean:.1f} m2" if score == "area" else
              f"temperature {t:g}: AUC {mean:.3f}")  # fmt: skip
    best = max(means, key=means.get)
    state = torch.load(checkpoint, map_location="cpu", weights_only=True)
    state.setdefault("extra", {})[TEMPERATURE_KEY] = best
    atomic_save(state, checkpoint)
    print(f"temperature: {best:g} -> {checkpoint}")
    return {"temperature_home": home, "temperature_budget_scale": budget_scale,
            "temperature_score": score, "temperature_seeds": seeds,
            "temperature_means": {f"{t:g}": m for t, m in means.items()},
            "temperature": best}  # fmt: skip


SELECTION_CONFIG_HELP = (
    "run config YAML whose sim section sets the episodes; with --set, e.g. --set "
    "sim.progress_along_path=true for a run trained with that stuck clock (default: SimConfig's "
    "defaults, as l2e bench)"
)

# what a selection stage may rank by: the name on the command line -> the EpisodeResult field
SCORES = {"area": "explored_m2", "auc": "auc"}


def mean_scores(
    home: str,
    specs: list[str],
    seeds: list[int],
    quiet: bool,
    budget_scale: float = 1.0,
    field: str = "explored_m2",
    sim=None,
    journal: Path | None = None,
) -> dict[str, float]:
    """Mean of one EpisodeResult `field` (explored m2 by default, or auc) of each planner spec
    over `seeds` of `home` (at `budget_scale` times its budget), in the order of `specs`. `sim`
    (a SimConfig; default its defaults) sets the rest of the episode, e.g. the stuck clock's rule
    the run was trained with. With `journal` (a file), a stage cut short goes on from the episodes
    it finished when run again (l2e.evaluation.bench_journal)."""
    from dataclasses import replace

    import numpy as np

    from l2e.evaluation.bench import run_bench
    from l2e.evaluation.bench_journal import BenchJournal
    from l2e.sim.env import SimConfig

    config = replace(sim or SimConfig(), time_budget_scale=budget_scale)
    kept = BenchJournal(journal, [home], specs, seeds, config) if journal else None
    results = run_bench([home], specs, seeds, config, progress=not quiet, journal=kept)
    if kept:
        kept.remove()
    return {spec: float(np.mean([getattr(r, field) for r in results if r.planner == spec]))
            for spec in specs}  # fmt: skip


def parse_temperatures(text: str) -> list[float]:
    """`--temperatures 1,0.5,0`: numbers >= 0 (0: greedy, the limit of sharpening), each once."""
    try:
        values = [float(part) for part in text.split(",") if part.strip()]
    except ValueError:
        values = []
    if not values or not all(v >= 0 for v in values):
        raise ValueError(f"--temperatures must be numbers >= 0 separated by commas, got '{text}'")
    return list(dict.fromkeys(values))


def smoothed(values: list[float], half_width: int) -> list[float]:
    """Each value averaged with up to `half_width` neighbours on each side: a few episodes per
    snapshot rank snapshots poorly, and a snapshot whose neighbours also score well is a plateau
    of the training run rather than a lucky draw."""
    windows = [values[max(k - half_width, 0) : k + half_width + 1] for k in range(len(values))]
    return [sum(window) / len(window) for window in windows]


def add_train_command(sub) -> None:
    _add_pick_epoch(sub)
    _add_pick_temperature(sub)
    _add_average_epochs(sub)

    export = sub.add_parser("export", help="write a small acting-only copy of a checkpoint")
    export.add_argument("checkpoint")
    export.add_argument("out")
    export.set_defaults(func=cmd_export)

    train = sub.add_parser(
        "train", help="train L2E: expert (NF) demonstrations, behaviour cloning, discrete SAC"
    )
    train.add_argument("--serial", action="store_true", help="actor and learner in one process")
    add_train_args(train)
    train.set_defaults(func=cmd_train)


def _add_pick_epoch(sub) -> None:
    pick = sub.add_parser(
        "pick-epoch",
        help="evaluate a run's epoch snapshots on the training home and keep the best as best.pt",
        description="Model selection on the training home, with start seeds kept apart from the "
        "evaluation seeds (Table I uses 0-9): the best snapshot is copied to RUN_DIR/best.pt.",
    )
    pick.add_argument("run_dir", help="a training run folder with epochs/epoch-*.pt")
    pick.add_argument("--home", default="furnished_home_2",
                      help="home to evaluate in; `large-train` or `generated` draws one per seed")  # fmt: skip
    pick.add_argument("--seeds", type=int, default=6, help="episodes per snapshot")
    pick.add_argument("--first-seed", type=int, default=1000, help="first start seed")
    pick.add_argument("--last", type=int, help="only the last N snapshots")
    pick.add_argument("--smooth", type=int, default=1, metavar="N",
                      help="rank each snapshot by its mean with N neighbours on each side (0: alone)")  # fmt: skip
    pick.add_argument("--greedy", action="store_true",
                      help="act greedily (argmax) rather than sampling the policy as in training")  # fmt: skip
    pick.add_argument("--temperatures", default="1", metavar="T,T,...",
                      help="then sample the best snapshot at each temperature (below 1: sharper, 0: "
                      "argmax) on fresh seeds and record the best in best.pt (default 1: no second "
                      "stage)")  # fmt: skip
    pick.add_argument("--temperature-seeds", type=int, default=16,
                      help="episodes per temperature (default 16)")  # fmt: skip
    pick.add_argument("--temperature-home", metavar="HOME",
                      help="home of the temperature stage (default: --home); `large-train` draws a "
                      "large training home per seed")  # fmt: skip
    pick.add_argument("--budget-scale", type=float, default=1.0,
                      help="each episode's budget times this, in both stages (default 1: the "
                      "home's own)")  # fmt: skip
    pick.add_argument("--score", choices=sorted(SCORES), default="area",
                      help="rank snapshots and temperatures by the final explored m2 (area, "
                      "default) or the area under the coverage curve (auc: what the large suite's "
                      "goal measures; with --home large-train --budget-scale 6, selection sees the "
                      "large homes)")  # fmt: skip
    add_config_args(pick, positional=False, help=SELECTION_CONFIG_HELP)
    pick.add_argument("--quiet", action="store_true", help="no progress bar")
    pick.set_defaults(func=cmd_pick_epoch)


def _add_pick_temperature(sub) -> None:
    temperature = sub.add_parser(
        "pick-temperature",
        help="sample a picked checkpoint at several temperatures and record the best in it",
        description="The second stage of pick-epoch alone: episodes of CHECKPOINT sampled at each "
        "temperature on --seeds start seeds of --home; the best mean explored area (--score auc: "
        "area under the coverage curve) is recorded in the checkpoint (what `--planner "
        "l2e:CHECKPOINT` samples at) and CHECKPOINT's .temperature.json.",
    )
    temperature.add_argument("checkpoint", help="a checkpoint, e.g. runs/<id>/best.pt")
    temperature.add_argument("--home", default="furnished_home_2",
                             help="home to evaluate in; `large-train` or `generated` draws one per seed")  # fmt: skip
    temperature.add_argument("--temperatures", default="1,0.5,0.3", metavar="T,T,...",
                             help="candidates, numbers >= 0 (0: argmax; default 1,0.5,0.3)")  # fmt: skip
    temperature.add_argument("--seeds", type=int, default=16, help="episodes per temperature")
    temperature.add_argument("--first-seed", type=int, default=1024,
                             help="first start seed (default 1024: after pick-epoch's own)")  # fmt: skip
    temperature.add_argument("--budget-scale", type=float, default=1.0,
                             help="each episode's budget times this (default 1: the home's own)")  # fmt: skip
    temperature.add_argument("--score", choices=sorted(SCORES), default="area",
                             help="rank by the final explored m2 (area, default) or the area under "
                             "the coverage curve (auc: what the large suite's goal measures)")  # fmt: skip
    add_config_args(temperature, positional=False, help=SELECTION_CONFIG_HELP)
    temperature.add_argument("--quiet", action="store_true", help="no progress bar")
    temperature.set_defaults(func=cmd_pick_temperature)


def _add_average_epochs(sub) -> None:
    average = sub.add_parser(
        "average-epochs",
        help="average the weights of a run's last epoch snapshots into one checkpoint (SWA)",
        description="Instead of picking one snapshot by a few episodes (pick-epoch), take the mean "
        "of the last N snapshots' weights; with several --temperatures, then sample it at each on "
        "the training home and record the best in the checkpoint. Writes OUT and OUT's .json.",
    )
    average.add_argument("run_dir", help="a training run folder with epochs/epoch-*.pt")
    average.add_argument("--last", type=int, default=24, help="average the last N snapshots (default 24)")  # fmt: skip
    average.add_argument("--out", help="checkpoint to write (default RUN_DIR/averaged.pt)")
    average.add_argument("--home", default="furnished_home_2", help="home for the temperature pick")
    average.add_argument("--first-seed", type=int, default=1000, help="first start seed of the temperature pick")  # fmt: skip
    average.add_argument("--temperatures", default="1", metavar="T,T,...",
                         help="sample the average at each temperature on fresh seeds and record the "
                         "best (default 1: no pick)")  # fmt: skip
    average.add_argument("--temperature-seeds", type=int, default=16,
                         help="episodes per temperature (default 16)")  # fmt: skip
    average.add_argument("--quiet", action="store_true", help="no progress bar")
    average.set_defaults(func=cmd_average_epochs)
