"""A training config judged on its training seeds, not on one run: each measure of the goal table
(docs/results.md) computed per trained policy, then their mean and its Student-t interval over the
policies.

One config's runs differ by 3-5 points (docs/results_log.md), more than most differences between
configs, so a number from one run says little about the config. The policies are the learned
planners of `l2e bench` runs (one per training seed, e.g. `l2e:runs/A/best.pt`), the baselines
every other planner of the same run; each bench run is one evaluation (the built-in homes, half
budgets, held-out plans, the large suite, another sensor).

  python -m l2e.evaluation.training_seeds --policies l2e:runs/A/best.pt,l2e:runs/B/best.pt \
      --homes runs/goals/homes/episodes.json --plans runs/goals/plans/episodes.json

An evaluation may come as several bench runs (one per seed, each with the rules' episodes
included): `--homes runs/A_homes/episodes.json,runs/B_homes/episodes.json`.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from l2e.evaluation.bench import (
    area_stats,
    bootstrap_interval,
    load_results,
    margin_pct,
    mean_interval_cell,
    median_time_s,
    t_half_width,
)
from l2e.evaluation.episode import EpisodeResult


@dataclass(frozen=True)
class SeedMeasure:
    """One row of the goal table: a measure per policy, and the goal it is held to."""

    name: str
    per_policy: list[float]
    goal: str
    threshold: float
    """the goal is met when the mean over the policies is at least this"""
    note: str = ""
    interval_above_zero: bool = False
    """the goal also needs the interval's lower end above zero"""

    @property
    def mean(self) -> float:
        return float(np.mean(self.per_policy))

    @property
    def half_width(self) -> float:
        """95 % Student-t half-width over the policies (t(0.975, 2) = 4.30 for three seeds)."""
        values = np.asarray(self.per_policy, dtype=float)
        return t_half_width(float(values.std(ddof=1)) if len(values) > 1 else 0.0, len(values))

    @property
    def met(self) -> bool:
        lower = self.mean - (self.half_width if len(self.per_policy) > 1 else 0.0)
        return bool(
            np.isfinite(self.mean)
            and self.mean >= self.threshold
            and (not self.interval_above_zero or lower > 0)
        )


def baselines_of(episodes: list[EpisodeResult]) -> list[str]:
    """The rules of a bench run: every planner that is not learned."""
    return [p for p in dict.fromkeys(r.planner for r in episodes) if not p.startswith("l2e")]


def margins_by_home(
    episodes: list[EpisodeResult], policy: str, baselines: list[str]
) -> dict[str, float]:
    """home -> the policy's mean area over the best baseline's mean area there, in %."""
    stats = area_stats(episodes)
    homes = dict.fromkeys(r.home for r in episodes)
    return {
        home: margin_pct(stats[(home, policy)][0], max(stats[(home, b)][0] for b in baselines))
        for home in homes
        if (home, policy) in stats and all((home, b) in stats for b in baselines)
    }


def t90_sooner_pct(episodes: list[EpisodeResult], policy: str, baselines: list[str]) -> float:
    """How much sooner the policy's median T90 is than the best (lowest) median T90 of the
    baselines, in % of it: NaN when the policy or every baseline failed to reach 90 % in half of
    the episodes (no median)."""

    def median(planner: str) -> float:
        value = median_time_s([r.t90_s for r in episodes if r.planner == planner])
        return math.nan if value is None else value

    best = min((median(b) for b in baselines), default=math.nan, key=lambda t: (math.isnan(t), t))
    return (1 - median(policy) / best) * 100


def auc_margin_pct(episodes: list[EpisodeResult], policy: str, baselines: list[str]) -> float:
    """The policy's mean area under the coverage curve over the best baseline's, in %."""

    def mean_auc(planner: str) -> float:
        return float(np.mean([r.auc for r in episodes if r.planner == planner]))

    return margin_pct(mean_auc(policy), max(mean_auc(b) for b in baselines))


def _check(episodes: list[EpisodeResult], policies: list[str], source: str) -> list[str]:
    planners = {r.planner for r in episodes}
    missing = [p for p in policies if p not in planners]
    if missing:
        raise ValueError(f"{source}: no episodes of {', '.join(missing)}")
    baselines = baselines_of(episodes)
    if not baselines:
        raise ValueError(f"{source}: no baseline to compare with")
    return baselines


def homes_measures(
    episodes: list[EpisodeResult], policies: list[str], label: str, every_home_goal: bool
) -> list[SeedMeasure]:
    """The mean margin over the best baseline of each home, and the worst home's (the goal of
    winning every home), per policy."""
    baselines = _check(episodes, policies, label)
    margins = [margins_by_home(episodes, p, baselines) for p in policies]
    homes = list(margins[0])
    rows = [
        SeedMeasure(
            f"{label}: mean margin over the best rule of each home (%)",
            [float(np.mean(list(m.values()))) for m in margins],
            "above 0" if every_home_goal else ">= 5 %",
            0.0 if every_home_goal else 5.0,
        )
    ]
    if every_home_goal:
        rows.append(
            SeedMeasure(
                f"{label}: the worst home's margin (%)",
                [min(m.values()) for m in margins],
                "above 0 (every home won)",
                1e-9,
                note=", ".join(f"{h} {np.mean([m[h] for m in margins]):+.1f}" for h in homes),
            )
        )
    return rows


def plans_measures(
    episodes: list[EpisodeResult], policies: list[str], label: str
) -> list[SeedMeasure]:
    """Per plan: the margin over the best rule of that plan, mean over plans; its interval is over
    the policies (the config's spread), and the note adds the bootstrap over plans of the margins
    averaged over the policies (the plans' spread)."""
    baselines = _check(episodes, policies, label)
    margins = [margins_by_home(episodes, p, baselines) for p in policies]
    plans = sorted(set.intersection(*(set(m) for m in margins)))
    pooled = np.array([np.mean([m[h] for m in margins]) for h in plans])
    low, high = bootstrap_interval(pooled) if len(pooled) > 1 else (math.nan, math.nan)
    wins = [sum(m[h] > 0 for h in plans) for m in margins]
    return [
        SeedMeasure(
            f"{label}: mean margin over the best rule of each plan (%)",
            [float(np.mean([m[h] for h in plans])) for m in margins],
            ">= 3 %, interval above 0",
            3.0,
            interval_above_zero=True,
            note=f"{len(plans)} plans; over plans (policies averaged): 95 % bootstrap "
            f"{low:+.1f} .. {high:+.1f} %; plans won per policy {wins}",
        )
    ]


def large_measures(
    episodes: list[EpisodeResult], policies: list[str], label: str
) -> list[SeedMeasure]:
    """The large suite: T90 against the best baseline's, and the area under the coverage curve."""
    baselines = _check(episodes, policies, label)
    reached = [
        f"{sum(r.t90_s is not None for r in episodes if r.planner == p)}/"
        f"{sum(r.planner == p for r in episodes)}"
        for p in policies
    ]
    return [
        SeedMeasure(
            f"{label}: median T90 sooner than the best rule's (%)",
            [t90_sooner_pct(episodes, p, baselines) for p in policies],
            ">= 15 %",
            15.0,
            note=f"episodes reaching 90 % per policy {reached}",
        ),
        SeedMeasure(
            f"{label}: AUC over the best rule's (%)",
            [auc_margin_pct(episodes, p, baselines) for p in policies],
            ">= 10 %",
            10.0,
        ),
    ]


def collisions(evaluations: dict[str, list[EpisodeResult]], policies: list[str]) -> tuple[int, int]:
    """(collisions, episodes) of the policies over every evaluation."""
    runs = [r for episodes in evaluations.values() for r in episodes if r.planner in policies]
    return sum(r.collisions for r in runs), len(runs)


def markdown(rows: list[SeedMeasure], policies: list[str], crashes: tuple[int, int]) -> str:
    header = ["measure", *[f"policy {k}" for k in range(len(policies))], "mean ± 95 %", "goal",
              "met", "note"]  # fmt: skip
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        defined = all(math.isfinite(v) for v in row.per_policy)
        cells = [row.name, *[f"{v:+.1f}" if math.isfinite(v) else "-" for v in row.per_policy],
                 mean_interval_cell(row.per_policy) if defined else "- (a policy has no value)",
                 row.goal, "yes" if row.met else "no", row.note]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        "Policies: " + ", ".join(f"{k} `{p}`" for k, p in enumerate(policies)) + ". The interval "
        "is Student-t over the policies (one per training seed); a goal counts as met when the "
        f"mean reaches it. Collisions: {crashes[0]} in {crashes[1]} episodes of the policies.",
    ]
    return "\n".join(lines) + "\n"


Sources = Path | list[Path]
"""one evaluation's episodes.json, or several to put together (one bench run per seed)"""


def merged_results(paths: Sources) -> list[EpisodeResult]:
    """The episodes of one or more `l2e bench` runs of the same evaluation, e.g. one run per
    training seed that each included the rules' episodes: an episode (home, planner, start seed)
    found in several files is kept once, and must be the same in each, or the runs did not play
    the same evaluation (other code, budgets or sensor) and one table of them would mislead."""
    paths = [paths] if isinstance(paths, Path) else paths
    kept: dict[tuple, tuple[EpisodeResult, Path]] = {}
    for path in paths:
        for result in load_results(path):
            key = (result.home, result.planner, result.seed)
            first, first_path = kept.setdefault(key, (result, path))
            if (first.explored_m2, first.budget_s) != (result.explored_m2, result.budget_s):
                raise ValueError(
                    f"{key[1]} in {key[0]} (seed {key[2]}) differs between {first_path} and "
                    f"{path}: not the same evaluation"
                )
    return [result for result, _ in kept.values()]


def goal_table(
    policies: list[str],
    homes: Sources | None = None,
    tight: Sources | None = None,
    plans: Sources | None = None,
    large: Sources | None = None,
    sensors: dict[str, Sources] | None = None,
) -> str:
    """The goal table from whichever evaluations are given (episodes.json of `l2e bench`)."""
    evaluations: dict[str, list[EpisodeResult]] = {}
    rows: list[SeedMeasure] = []
    for label, path, measure in (
        ("built-in homes", homes, lambda e, lab: homes_measures(e, policies, lab, True)),
        ("half budgets", tight, lambda e, lab: homes_measures(e, policies, lab, False)),
        ("held-out plans", plans, lambda e, lab: plans_measures(e, policies, lab)),
        ("large suite", large, lambda e, lab: large_measures(e, policies, lab)),
        *(
            (f"sensor {name}", p, lambda e, lab: homes_measures(e, policies, lab, True))
            for name, p in (sensors or {}).items()
        ),
    ):
        if path is None:
            continue
        evaluations[label] = merged_results(path)
        rows += measure(evaluations[label], label)
    if not rows:
        raise ValueError("no evaluation given (--homes, --tight, --plans, --large, --sensor)")
    return markdown(rows, policies, collisions(evaluations, policies))


def _paths(text: str) -> list[Path]:
    paths = [Path(p) for p in text.split(",") if p]
    if not paths:
        raise argparse.ArgumentTypeError(f"expected EPISODES_JSON[,EPISODES_JSON...], got '{text}'")
    return paths


def named(text: str) -> tuple[str, str]:
    """`NAME=VALUE` of a command-line option (e.g. a bench run's label and its episodes.json)."""
    name, sep, value = text.partition("=")
    if not sep or not name or not value:
        raise argparse.ArgumentTypeError(f"expected NAME=EPISODES_JSON, got '{text}'")
    return name, value


def _sensor(text: str) -> tuple[str, list[Path]]:
    name, paths = named(text)
    return name, _paths(paths)


def write_table(table: str, out: Path | None) -> None:
    """Print a command's markdown table, and write it to `out` too when given."""
    print(table, end="")
    if out:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(table)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m l2e.evaluation.training_seeds",
        description="The goal table of a training config from `l2e bench` runs: each measure per "
        "policy (one per training seed), their mean and 95 % Student-t interval, and whether the "
        "goal is met. The baselines are the bench run's other planners.",
        epilog="Each EPISODES_JSON may be a comma list of bench runs of the same evaluation (e.g. "
        "one per training seed, each with the rules' episodes included): their episodes are put "
        "together, each once.",
    )
    parser.add_argument("--policies", required=True,
                        help="comma list of the learned planners, as named in the bench runs")  # fmt: skip
    for flag, evaluation in (
        ("--homes", "built-in homes, paper budgets"),
        ("--tight", "built-in homes, half budgets"),
        ("--plans", "the held-out floor plans"),
        ("--large", "the large suite (T90, AUC)"),
    ):
        parser.add_argument(flag, type=_paths, metavar="EPISODES_JSON", help=evaluation)
    parser.add_argument("--sensor", type=_sensor, action="append", default=[],
                        metavar="NAME=EPISODES_JSON", help="another sensor profile (repeatable)")  # fmt: skip
    parser.add_argument("--out", type=Path, help="also write the table here")
    args = parser.parse_args(argv)
    policies = [p for p in args.policies.split(",") if p]
    try:
        table = goal_table(policies, args.homes, args.tight, args.plans, args.large,
                           dict(args.sensor))  # fmt: skip
    except ValueError as error:
        print(f"{parser.prog}: error: {error}", file=sys.stderr)
        return 2
    write_table(table, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
