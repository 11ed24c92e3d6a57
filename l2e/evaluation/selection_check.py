"""Does model selection pick what evaluation rewards? The snapshots of one training run, played
on a selection bench (homes kept apart from the evaluation) and on evaluation benches: each
snapshot's selection score beside its evaluation margins, their rank correlation over the
snapshots, and what the pick costs against the best snapshot.

#26 asks that the selection score be reported against the evaluation score of the picked
snapshot. One pick says little: what says whether selection can pick at all is whether the
snapshots differ on evaluation by more than its noise (the paired standard error of a
difference between two snapshots), and whether the selection score orders them as evaluation
does. Both come from `l2e bench` runs: every snapshot as a planner (`l2e@T:RUN/epochs/epoch-K.pt`),
on the same seeds, the rules' episodes included in the evaluation benches.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.stats import spearmanr

from l2e.evaluation.bench import area_stats, load_results, margin_pct
from l2e.evaluation.episode import EpisodeResult
from l2e.evaluation.training_seeds import baselines_of, margins_by_home, named, write_table


@dataclass
class Evaluation:
    """One evaluation bench's margins of every snapshot over the best rule of each home."""

    label: str
    margin_pct: dict[str, float]
    """snapshot -> the mean over homes of its margin over the best rule of each home (%)"""
    units: dict[str, np.ndarray]
    """snapshot -> its margin in each episode (%), in the same (home, seed) order for all"""

    def paired_se_pct(self) -> float:
        """The standard error of the difference between two snapshots' margins, averaged over
        the pairs: two snapshots closer than about twice this cannot be told apart here."""
        return paired_se(self.units)


def paired_se(units: dict[str, np.ndarray]) -> float:
    """Mean over the pairs of snapshots of the standard error of their difference, episode by
    episode on the same (home, seed): the noise that ranking two snapshots has to beat, without
    the spread between homes that every snapshot shares."""
    pairs = itertools.combinations(units.values(), 2)
    errors = [np.std(a - b, ddof=1) / math.sqrt(len(a)) for a, b in pairs if len(a) > 1]
    return float(np.mean(errors)) if errors else math.nan


@dataclass
class Selection:
    """One way of scoring the snapshots: a selection bench's mean explored m2, or the means a
    pick-epoch run recorded (no episodes then, so no paired noise)."""

    label: str
    m2: dict[str, float]
    units: dict[str, np.ndarray] = field(default_factory=dict)
    """snapshot -> its explored m2 in each selection episode, in the same (home, seed) order"""

    def noise_line(self) -> str:
        spread = max(self.m2.values()) - min(self.m2.values())
        if not self.units:
            return f"{self.label}: spread between snapshots {spread:.2f} m2 (no episodes here)."
        count = len(next(iter(self.units.values())))
        return (f"{self.label}: {count} episodes per snapshot; spread between snapshots "
                f"{spread:.2f} m2, paired SE of a difference {paired_se(self.units):.2f} m2.")  # fmt: skip


@dataclass
class SelectionCheck:
    snapshots: list[str]
    """the planners' specs, in the first selection bench's order"""
    selections: list[Selection]
    evaluations: list[Evaluation]

    def picked(self, scores: dict[str, float]) -> str:
        return max(self.snapshots, key=lambda s: scores.get(s, -math.inf))

    def rank_correlation(self, scores: dict[str, float], evaluation: Evaluation) -> float:
        shared = [s for s in self.snapshots if s in scores and s in evaluation.margin_pct]
        if len(shared) < 3:
            return math.nan
        rho = spearmanr([scores[s] for s in shared], [evaluation.margin_pct[s] for s in shared])
        return float(rho.statistic)


def snapshot_name(spec: str) -> str:
    """`epoch-019` from `l2e@0.3:runs/x/epochs/epoch-019.pt`: the name pick-epoch uses."""
    return Path(spec.split(":", 1)[1]).stem if ":" in spec else spec


def learned_planners(episodes: list[EpisodeResult], source: str) -> list[str]:
    planners = [p for p in dict.fromkeys(r.planner for r in episodes) if p.startswith("l2e")]
    if not planners:
        raise ValueError(f"{source}: no learned planner (l2e...) among its episodes")
    return planners


def selection_scores(
    episodes: list[EpisodeResult], snapshots: list[str]
) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """Each snapshot's mean explored m2 on the selection bench, and its episodes' areas in
    (home, seed) order so that snapshots can be compared episode by episode."""
    means, units = {}, {}
    for spec in snapshots:
        played = sorted((r.home, r.seed, r.explored_m2) for r in episodes if r.planner == spec)
        units[spec] = np.array([area for _, _, area in played])
        means[spec] = float(units[spec].mean())
    return means, units


def check_same_episodes(episodes: list[EpisodeResult], snapshots: list[str], label: str) -> None:
    """Snapshots compared episode by episode must have played the same (home, seed) starts."""
    starts = {s: sorted((r.home, r.seed) for r in episodes if r.planner == s) for s in snapshots}
    missing = [s for s in snapshots if not starts[s]]
    if missing:
        raise ValueError(f"{label}: no episodes of {', '.join(missing)}")
    first = snapshots[0]
    for spec in snapshots[1:]:
        if starts[spec] != starts[first]:
            raise ValueError(
                f"{label}: {spec} played other homes or seeds than {first} "
                f"({len(starts[spec])} episodes against {len(starts[first])})"
            )


def evaluation(episodes: list[EpisodeResult], snapshots: list[str], label: str) -> Evaluation:
    """The margins of each snapshot over the best rule's mean area of each home, episode by
    episode (a home's episodes share their start seeds across planners)."""
    rules = baselines_of(episodes)
    if not rules:
        raise ValueError(f"{label}: no rule's episodes to compare with (bench with --include)")
    check_same_episodes(episodes, snapshots, label)
    homes = list(dict.fromkeys(r.home for r in episodes if r.planner == snapshots[0]))
    stats = area_stats(episodes)
    for h in homes:
        absent = [p for p in rules if (h, p) not in stats]
        if len(absent) == len(rules):
            raise ValueError(f"{label}: no rule's episodes in {h}")
        if absent:
            raise ValueError(f"{label}: {', '.join(absent)}: no episodes in {h}")
    best = {h: max(stats[(h, p)][0] for p in rules) for h in homes}
    margins, units = {}, {}
    for spec in snapshots:
        # the goal table's margin (training_seeds), and the same episode by episode
        margins[spec] = float(np.mean(list(margins_by_home(episodes, spec, rules).values())))
        played = sorted((r.home, r.seed, r.explored_m2) for r in episodes if r.planner == spec)
        units[spec] = np.array([margin_pct(area, best[h]) for h, _, area in played])
    return Evaluation(label, margins, units)


def markdown(check: SelectionCheck) -> str:
    head = ["snapshot", *(f"{c.label} m2" for c in check.selections),
            *(f"{e.label} margin %" for e in check.evaluations)]  # fmt: skip
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for spec in check.snapshots:
        cells = [snapshot_name(spec), *(f"{c.m2.get(spec, math.nan):.2f}" for c in check.selections),
                 *(f"{e.margin_pct[spec]:+.1f}" for e in check.evaluations)]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    lines += [f"- {c.noise_line()}" for c in check.selections]
    lines.append("")
    lines.append("| evaluation | spread between snapshots (max - min) | paired SE of a difference |"
                 " selection | rank correlation | picked | its margin | best snapshot's | mean |")  # fmt: skip
    lines.append("|" + "---|" * 9)
    for e in check.evaluations:
        values = list(e.margin_pct.values())
        best = max(e.margin_pct, key=e.margin_pct.get)
        for c in check.selections:
            pick = check.picked(c.m2)
            lines.append(
                f"| {e.label} | {max(values) - min(values):.1f} | {e.paired_se_pct():.1f} | "
                f"{c.label} | {check.rank_correlation(c.m2, e):+.2f} | {snapshot_name(pick)} | "
                f"{e.margin_pct[pick]:+.1f} | {e.margin_pct[best]:+.1f} ({snapshot_name(best)}) | "
                f"{np.mean(values):+.1f} |"
            )
    return "\n".join(lines) + "\n"


def pick_epoch_selection(path: Path, snapshots: list[str]) -> Selection:
    """The means a pick-epoch run recorded for the snapshots (by name), as a Selection."""
    try:
        picked = json.loads(path.read_text())
        by_name, home = picked["means"], picked.get("home", "?")
        scores = {
            s: float(by_name[snapshot_name(s)]) for s in snapshots if snapshot_name(s) in by_name
        }
    except (
        OSError,
        json.JSONDecodeError,
        KeyError,
        TypeError,
        AttributeError,
        ValueError,
    ) as error:
        raise ValueError(f"--pick-epoch: {path} is not a pick_epoch.json ({error})") from None
    if not scores:
        raise ValueError(f"--pick-epoch: {path} scores none of the snapshots")
    return Selection(f"pick-epoch ({home})", scores)


def selection_check(
    selections: dict[str, Path],
    evaluations: dict[str, Path],
    pick_epoch: Path | None = None,
) -> SelectionCheck:
    """The snapshots are the first selection bench's learned planners; every other bench must
    have played them all."""
    snapshots: list[str] = []
    scored = []
    for label, path in selections.items():
        chosen = load_results(path)
        snapshots = snapshots or learned_planners(chosen, str(path))
        check_same_episodes(chosen, snapshots, label)
        means, units = selection_scores(chosen, snapshots)
        scored.append(Selection(label, means, units))
    if pick_epoch:
        scored.append(pick_epoch_selection(pick_epoch, snapshots))
    judged = [
        evaluation(load_results(path), snapshots, label) for label, path in evaluations.items()
    ]
    return SelectionCheck(snapshots, scored, judged)


def _named(text: str) -> tuple[str, Path]:
    name, path = named(text)
    return name, Path(path)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m l2e.evaluation.selection_check",
        description="Each snapshot's selection score beside its evaluation margins over the best "
        "rule of each home, the rank correlation between them over the snapshots, and what the "
        "pick costs against the best snapshot. Every input is the episodes.json of an `l2e bench` "
        "run with the snapshots as planners.",
    )
    parser.add_argument("--selection", type=_named, action="append", required=True,
                        metavar="NAME=EPISODES_JSON",
                        help="the snapshots on homes apart from the evaluation, no rules needed "
                        "(repeatable: each is one way to select)")  # fmt: skip
    parser.add_argument("--evaluation", type=_named, action="append", required=True,
                        metavar="NAME=EPISODES_JSON",
                        help="an evaluation bench with the rules' episodes included (repeatable)")  # fmt: skip
    parser.add_argument("--pick-epoch", type=Path, metavar="PICK_EPOCH_JSON",
                        help="also rank by this pick-epoch run's means (its training-home scores)")  # fmt: skip
    parser.add_argument("--out", type=Path, help="also write the table here")
    args = parser.parse_args(argv)
    try:
        check = selection_check(dict(args.selection), dict(args.evaluation), args.pick_epoch)
    except ValueError as error:
        print(f"{parser.prog}: error: {error}", file=sys.stderr)
        return 2
    write_table(markdown(check), args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
