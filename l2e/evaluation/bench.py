"""`l2e bench`: episodes of every planner on every home and seed, in parallel worker processes.

Writes episodes.csv / episodes.json (every episode), table.md (the paper's Table I layout: area per
method per home, mean and std over seeds, L2E's improvement columns when a learned planner runs),
and area_<home>.png (explored area versus time, mean over seeds).
"""

from __future__ import annotations

import csv
import json
import math
import multiprocessing
import os
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
import scipy.stats

from l2e.evaluation.bench_journal import BenchJournal
from l2e.evaluation.episode import EpisodeResult, evaluation_env, run_episode
from l2e.evaluation.planners import make_planner
from l2e.sim.env import ExplorationEnv, SimConfig  # noqa: F401

_ENVS: dict[tuple, ExplorationEnv] = {}
_PLANNERS: dict[str, object] = {}


def _run_one(task: tuple[str, str, int, SimConfig]) -> EpisodeResult:
    """One episode in a worker process (envs and planners cached per process)."""
    home, planner_spec, seed, config = task
    if planner_spec not in _PLANNERS:
        _PLANNERS[planner_spec] = make_planner(planner_spec)
    planner = _PLANNERS[planner_spec]
    planner.name = planner_spec
    # the config is part of the key: a process that ran one bench keeps its envs for the next
    key = (home, planner.image_size_px, planner.path_in_image, planner.tour_in_state,
           planner.time_horizon_s, planner.reads_observation, config)  # fmt: skip
    if key not in _ENVS:
        _ENVS[key] = evaluation_env(home, config, planner)
    return run_episode(_ENVS[key], planner, seed)


def _one_thread() -> None:
    """A worker per core: torch's own threads would oversubscribe the cores (10x slower policies)."""
    os.environ["OMP_NUM_THREADS"] = "1"  # read when torch is imported, after this
    os.environ["MKL_NUM_THREADS"] = "1"


def run_bench(
    homes: list[str],
    planners: list[str],
    seeds: list[int],
    config: SimConfig,
    workers: int | None = None,
    progress: bool = True,
    journal: BenchJournal | None = None,
) -> list[EpisodeResult]:
    """All (home, planner, seed) episodes; the same seeds (start poses) for every planner.

    With a journal, every finished episode is written to it as it comes, and the episodes it
    holds from an earlier run of the same bench are not played again."""
    for spec in planners:
        make_planner(spec)  # fail fast on a bad name, before starting workers
    tasks = [(h, p, s, config) for h in homes for p in planners for s in seeds]
    done = journal.resume([t[:3] for t in tasks]) if journal else {}
    todo = [t for t in tasks if t[:3] not in done]
    if done and progress:
        print(f"{len(done)} of {len(tasks)} episodes from {journal.path}, {len(todo)} to play")
    workers = workers or max(1, min(len(todo), os.cpu_count() or 1))
    results: list[EpisodeResult] = list(done.values())

    def finished(task, result: EpisodeResult) -> None:
        results.append(result)
        if journal:
            journal.record(task[:3], result)
        bar.advance(job)

    from rich.progress import Progress

    with Progress(disable=not progress) as bar:
        job = bar.add_task("episodes", total=len(tasks), completed=len(done))
        if workers == 1:
            for task in todo:
                finished(task, _run_one(task))
        elif todo:
            context = multiprocessing.get_context("spawn")
            with ProcessPoolExecutor(workers, mp_context=context, initializer=_one_thread) as pool:
                futures = {pool.submit(_run_one, t): t for t in todo}
                for future in as_completed(futures):
                    finished(futures[future], future.result())
    order = {(h, p, s): k for k, (h, p, s, _) in enumerate(tasks)}
    results.sort(key=lambda r: order.get((_home_key(r, homes), r.planner, r.seed), 0))
    return results


def _home_key(result: EpisodeResult, homes: list[str]) -> str:
    return (
        result.home
        if result.home in homes
        else next((h for h in homes if result.home in h), result.home)
    )


def load_results(path: str | Path) -> list[EpisodeResult]:
    """The episodes of an earlier `l2e bench` (its episodes.json)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"--include: no such file {path}")
    try:
        return [EpisodeResult.from_dict(r) for r in json.loads(path.read_text())]
    except (json.JSONDecodeError, TypeError, KeyError) as error:
        raise ValueError(
            f"--include: {path} is not the episodes.json of `l2e bench` ({error})"
        ) from None


def included_episodes(
    earlier: list[EpisodeResult], new: list[EpisodeResult], source: str | Path
) -> list[EpisodeResult]:
    """The earlier episodes that match this run's homes and seeds, of planners it did not run: an
    earlier run of all 200 plans can then serve as the baselines of a run on one half of them."""
    runs = {(r.home, r.seed) for r in new}
    planners = {r.planner for r in new}
    kept = [r for r in earlier if (r.home, r.seed) in runs and r.planner not in planners]
    if earlier and not kept:
        raise ValueError(f"--include: no episode of {source} has this run's homes and seeds")
    return kept


def write_outputs(results: list[EpisodeResult], out_dir: Path) -> dict[str, Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {
        "csv": out_dir / "episodes.csv",
        "json": out_dir / "episodes.json",
        "table": out_dir / "table.md",
    }
    rows = [r.summary() for r in results]
    with paths["csv"].open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    paths["json"].write_text(
        json.dumps(
            [
                {**r.summary(), "area_curve": r.area_curve, "coverage_curve": r.coverage_curve}
                for r in results
            ]
        )  # fmt: skip
    )
    paths["table"].write_text(markdown_table(results))
    homes = sorted({r.home for r in results})
    for home in homes if len(homes) <= 10 else []:  # a folder of floor plans: the table is enough
        paths[f"plot_{home}"] = plot_area_curves(
            [r for r in results if r.home == home], out_dir / f"area_{home}.png"
        )
    if any(r.coverage_curve for r in results):
        paths["plot_coverage"] = plot_coverage_curves(results, out_dir / "coverage.png")
    return paths


def plot_coverage_curves(results: list[EpisodeResult], path: Path) -> Path:
    """Coverage of the explorable area against the share of the budget, mean over every home and
    seed per planner, with the 90 and 99 % lines T90 and T99 cross: one plot for any number of
    homes (the budgets differ, their shares do not)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4), dpi=100)
    share = np.linspace(0, 1, 200)
    for planner in dict.fromkeys(r.planner for r in results):
        runs = [r for r in results if r.planner == planner and r.coverage_curve]
        curves = []
        for r in runs:
            t, c = np.array(r.coverage_curve).T
            curves.append(np.interp(share * r.budget_s, t, c))  # held at the last after the end
        if curves:
            ax.plot(share, np.mean(curves, axis=0), label=planner)
    for level in (0.9, 0.99):
        ax.axhline(level, color="grey", linewidth=0.5, linestyle="--")
    ax.set_xlabel("share of the budget")
    ax.set_ylabel("coverage of the explorable area")
    homes = len({r.home for r in results})
    ax.set_title(f"coverage vs time, mean over {homes} homes and their seeds")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def area_stats(results: list[EpisodeResult]) -> dict[tuple[str, str], tuple[float, float, int]]:
    """(home, planner) -> (mean, sample std (ddof 1; 0 for one episode), n) of explored m2."""
    groups: dict[tuple[str, str], list[float]] = defaultdict(list)
    for r in results:
        groups[(r.home, r.planner)].append(r.explored_m2)
    return {k: (float(np.mean(v)), float(np.std(v, ddof=1)) if len(v) > 1 else 0.0, len(v))
            for k, v in groups.items()}  # fmt: skip


def t_half_width(std: float, n: int, confidence: float = 0.95) -> float:
    """Half-width of the Student-t confidence interval of a mean of n samples with sample std
    `std`: t(1 - (1 - confidence) / 2, n - 1) std / sqrt(n). NaN below two samples (no interval).
    With 10 seeds t is 2.26, not 1.96; with 2 seeds 12.7."""
    if n < 2:
        return float("nan")
    return float(scipy.stats.t.ppf(1 - (1 - confidence) / 2, n - 1) * std / np.sqrt(n))


def mean_interval_cell(values: list[float] | np.ndarray) -> str:
    """'+m.m ± h.h' (Student-t 95 %) for a table cell; one value has no interval and says so
    rather than printing '± nan' (one run is an anecdote)."""
    values = np.asarray(values, dtype=float)
    if len(values) < 2:
        return f"{values.mean():+.1f} (one run, no interval)"
    return f"{values.mean():+.1f} ± {t_half_width(float(values.std(ddof=1)), len(values)):.1f}"


def markdown_table(results: list[EpisodeResult]) -> str:
    """Table I: area per method per home (mean +- std); improvement columns for a learned planner."""
    stats = area_stats(results)
    homes = list(dict.fromkeys(r.home for r in results))
    planners = list(dict.fromkeys(r.planner for r in results))
    learned = [p for p in planners if p.startswith("l2e")]
    baselines = [p for p in planners if p not in learned]
    header = ["home"] + [f"{p} area (m2)" for p in planners]
    if learned and baselines:
        header += [f"{learned[0]} vs {b}" for b in baselines] + ["minimum improve"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for home in homes:
        cells = [home]
        for p in planners:
            mean, std, n = stats.get((home, p), (float("nan"), float("nan"), 0))
            cells.append(f"{mean:.1f} ± {t_half_width(std, n):.1f}" if n > 1 else f"{mean:.1f}")
        if learned and baselines:
            ours = stats[(home, learned[0])][0]
            improvements = [margin_pct(ours, stats[(home, b)][0]) for b in baselines]
            cells += [f"{x:+.1f} %" for x in improvements] + [f"{min(improvements):+.1f} %"]
        lines.append("| " + " | ".join(cells) + " |")
    seeds = sorted({r.seed for r in results})
    collisions = sum(r.collisions for r in results)
    lines.append("")
    lines.append("Areas are the mean ± the half-width of its 95 % Student-t interval over the seeds "
                 "(t(0.975, seeds - 1) sample std / sqrt(seeds)).")  # fmt: skip
    if learned and baselines:
        lines += ["", *against_best_baseline(stats, homes, learned, baselines)]
    lines.append(f"{len(seeds)} seeds per home and planner (same start poses for every planner); "
                 f"collisions over all {len(results)} episodes: {collisions}.")  # fmt: skip
    lines += ["", *coverage_table(results)]
    if PAIRED_REFERENCE in planners and len(planners) > 1:
        lines += ["", *paired_against(results, PAIRED_REFERENCE)]
    return "\n".join(lines) + "\n"


PAIRED_REFERENCE = "nfig"
"""the rule every other planner is compared with episode by episode (the strongest greedy one)"""


def paired_against(results: list[EpisodeResult], reference: str) -> list[str]:
    """Each planner against `reference` on the same (home, seed) episodes: the mean relative
    difference of area and AUC with its 95 % Student-t interval, wins / ties / losses, and T90
    where both got to 90 %."""
    by = defaultdict(dict)
    for r in results:
        by[r.planner][(r.home, r.seed)] = r
    lines = [f"Against {reference}, episode by episode (the same homes and start poses): mean "
             "difference with its 95 % Student-t interval; T90 over the episodes where both got "
             "to 90 %.", "",
             "| planner | area | AUC | wins / ties / losses (area) | T90, both reached: median ratio (n) |",
             "|---|---|---|---|---|"]  # fmt: skip
    for planner, episodes in by.items():
        if planner == reference:
            continue
        keys = sorted(set(episodes) & set(by[reference]))
        if len(keys) < 2:
            continue
        cells = [planner]
        for metric in ("explored_m2", "auc"):
            d = np.array([getattr(episodes[k], metric) / getattr(by[reference][k], metric) - 1
                          for k in keys]) * 100  # fmt: skip
            cells.append(f"{d.mean():+.1f} ± {t_half_width(float(d.std(ddof=1)), len(d)):.1f} %")
        area = np.array([episodes[k].explored_m2 - by[reference][k].explored_m2 for k in keys])
        cells.append(
            f"{(area > 1e-9).sum()} / {(np.abs(area) <= 1e-9).sum()} / {(area < -1e-9).sum()}"
        )
        both = [(episodes[k].t90_s, by[reference][k].t90_s) for k in keys
                if episodes[k].t90_s is not None and by[reference][k].t90_s is not None]  # fmt: skip
        cells.append(
            f"{np.median([a / b for a, b in both]):.2f} ({len(both)})" if both else "- (0)"
        )
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def median_time_s(times: list[float | None]) -> float | None:
    """The median time to a coverage level, an episode that never got there counting as later
    than any that did: None when half or more never did."""
    ordered = sorted(math.inf if t is None else t for t in times)
    middle = ordered[(len(ordered) - 1) // 2 : len(ordered) // 2 + 1]
    value = float(np.mean(middle)) if middle else math.inf
    return value if math.isfinite(value) else None


def coverage_table(results: list[EpisodeResult]) -> list[str]:
    """The coverage-time measures per planner over all its episodes (and per home, for a few
    homes): coverage of the explorable area at the end, T90 and T99 (median, with how many
    episodes reached the level at all), the area under the coverage curve over the budget,
    path length and goal switches."""
    homes = list(dict.fromkeys(r.home for r in results))
    planners = list(dict.fromkeys(r.planner for r in results))
    header = ["planner", "coverage", "T90 s (median)", "reached 90 %", "T99 s (median)",
              "reached 99 %", "AUC", "path (m)", "goal switches"]  # fmt: skip
    lines = [
        "Coverage of the explorable area (what the sensor sees from where the robot can drive), "
        "over all homes and seeds; T90 / T99 are the sim seconds to 90 / 99 % of it, median over "
        "the episodes with one that never got there counted as later than all (- where half or "
        "more never did); AUC is the mean coverage over the budget.",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
    ]

    def row(label: str, runs: list[EpisodeResult]) -> str:
        n = len(runs)
        t90, t99 = median_time_s([r.t90_s for r in runs]), median_time_s([r.t99_s for r in runs])
        cells = [
            label,
            f"{np.mean([r.coverage for r in runs]):.1%}",
            "-" if t90 is None else f"{t90:.0f}",
            f"{sum(r.t90_s is not None for r in runs)} of {n}",
            "-" if t99 is None else f"{t99:.0f}",
            f"{sum(r.t99_s is not None for r in runs)} of {n}",
            f"{np.mean([r.auc for r in runs]):.3f}",
            f"{np.mean([r.path_length_m for r in runs]):.1f}",
            f"{np.mean([r.goal_switches for r in runs]):.1f}",
        ]
        return "| " + " | ".join(cells) + " |"

    for planner in planners:
        lines.append(row(planner, [r for r in results if r.planner == planner]))
    if 1 < len(homes) <= 10:
        lines += ["", "| home / " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        for home in homes:
            for planner in planners:
                runs = [r for r in results if r.home == home and r.planner == planner]
                if runs:
                    lines.append(row(f"{home} / {planner}", runs))
    return lines


def against_best_baseline(stats, homes, learned, baselines) -> list[str]:
    """Each learned planner's improvement over the best baseline of each home (the paper's
    measure; with one seed per floor plan, per plan): a table for a few homes, and a summary line.
    Homes a planner or a baseline did not run in are left out of its numbers."""
    gains: dict[str, dict[str, float]] = {}
    for planner in learned:
        gains[planner] = {}
        for home in homes:
            if (home, planner) in stats and all((home, b) in stats for b in baselines):
                best = max(stats[(home, b)][0] for b in baselines)
                gains[planner][home] = margin_pct(stats[(home, planner)][0], best)
    lines = []
    if len(homes) <= 10:
        lines += ["| home | " + " | ".join(f"{p} vs the best baseline" for p in learned) + " |",
                  "|" + "---|" * (len(learned) + 1)]  # fmt: skip
        for home in homes:
            cells = [f"{gains[p][home]:+.1f} %" if home in gains[p] else "" for p in learned]
            lines.append(f"| {home} | " + " | ".join(cells) + " |")
        lines.append("")
    for planner, by_home in gains.items():
        if not by_home:
            continue
        values = np.array(list(by_home.values()))
        wins = int((values > 0).sum())
        interval = ""
        if len(values) >= MIN_HOMES_FOR_INTERVAL:
            low, high = bootstrap_interval(values)
            interval = f", 95 % bootstrap interval over homes {low:+.1f} .. {high:+.1f} %"
        lines.append(f"{planner} against the best baseline of each home: mean improvement "
                     f"{values.mean():+.1f} % (median {np.median(values):+.1f} %{interval}), wins "
                     f"{wins} of {len(values)} homes ({wins / len(values):.0%}).")  # fmt: skip
        each = [
            f"{b} {np.mean([margin_pct(stats[(h, planner)][0], stats[(h, b)][0]) for h in by_home]):+.1f} %"
            for b in baselines
        ]
        lines.append(f"{planner} against each baseline, mean over homes: {', '.join(each)}.")
    return lines


def margin_pct(ours: float, base: float) -> float:
    """How much more `ours` explored than `base`, in percent of `base` (the paper's "improve")."""
    return (ours - base) / base * 100


MIN_HOMES_FOR_INTERVAL = 20
"""with fewer homes (the five built-in ones) an interval over homes says little; over floor plans
it is the spread that decides whether a mean margin of a point or two is real"""


def bootstrap_interval(values: np.ndarray, confidence: float = 0.95) -> tuple[float, float]:
    """Percentile bootstrap interval of the mean of `values` (fixed resampling seed, so tables
    repeat)."""
    result = scipy.stats.bootstrap(
        (values,), np.mean, confidence_level=confidence, n_resamples=4000,
        method="percentile", rng=np.random.default_rng(0),
    )  # fmt: skip
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def best_lambda(results: list[EpisodeResult]) -> tuple[float, dict[float, float]]:
    """The NF+IG lambda with the best mean area over homes (each home weighted equally)."""
    stats = area_stats(results)
    homes = sorted({r.home for r in results})
    by_lambda: dict[float, float] = {}
    nfig = {r.planner for r in results if r.planner.startswith("nfig:")}
    for planner in sorted(nfig, key=lambda p: float(p.split(":")[1])):
        value = float(planner.split(":")[1])
        by_lambda[value] = float(
            np.mean([stats[(h, planner)][0] / stats_mean_home(stats, h) for h in homes])
        )
    best = max(by_lambda, key=by_lambda.get)
    return best, by_lambda


def stats_mean_home(stats, home: str) -> float:
    """Mean area over planners on `home`: normalizes homes of different sizes."""
    return float(np.mean([v[0] for (h, _), v in stats.items() if h == home]))


def plot_area_curves(results: list[EpisodeResult], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4), dpi=100)
    for planner in dict.fromkeys(r.planner for r in results):
        runs = [r for r in results if r.planner == planner]
        horizon = max(r.sim_time_s for r in runs)
        grid_s = np.linspace(0, horizon, 200)
        curves = [np.interp(grid_s, *np.array(r.area_curve).T) for r in runs]
        mean = np.mean(curves, axis=0)
        ax.plot(grid_s, mean, label=planner)
        ax.fill_between(
            grid_s, mean - np.std(curves, axis=0), mean + np.std(curves, axis=0), alpha=0.15
        )
    ax.set_xlabel("sim time (s)")
    ax.set_ylabel("explored area (m2)")
    ax.set_title(f"{results[0].home}: explored area vs time (mean ± std over seeds)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
