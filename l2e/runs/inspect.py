"""`l2e inspect`: what a run's MCAP logs hold: channels, episodes, training metrics, plots, CSV."""

from __future__ import annotations

import csv
from collections.abc import Iterator
from pathlib import Path

from l2e.common import terminal
from l2e.common.mcaplog import LogReader, ReadResult, read_messages


def _files(path: Path) -> list[Path]:
    if path.is_file():
        return [path]
    if path.is_dir():
        files = sorted(path.glob("*.mcap"))
        if files:
            return files
        raise ValueError(f"{path}: no .mcap files in this folder")
    raise ValueError(f"{path}: no such file or folder")


SUMMARY_TOPICS = {"/actor/episode", "/learner/metrics", "/learner/bc", "/learner/eval"}
"""what inspect keeps in memory (a few records per episode or second); the steps are streamed
(`steps_of`), and the maps and scenes, most of a log's bytes, only counted"""
STEP_TOPIC = "/actor/step"


def load_run(path: str | Path) -> dict[Path, ReadResult]:
    return {f: read_messages(f, topics=SUMMARY_TOPICS) for f in _files(Path(path))}


def steps_of(results: dict[Path, ReadResult]) -> Iterator[tuple[int, dict]]:
    """(log time ns, record) of every step of the run's files, read one at a time."""
    for file in results:
        for _, log_time, record in LogReader(file, {STEP_TOPIC}):
            yield log_time, record


def episodes_of(results: dict[Path, ReadResult]) -> list[dict]:
    """One entry per (actor, episode): home, versions, steps, explored m2 over sim time, and
    whether it finished (its actor logged the episode's end; the last one of a stopped run did not)."""
    groups: dict[tuple[int, int], dict] = {}
    for _, step in steps_of(results):
        key = (step["actor_id"], step["episode"])
        group = groups.setdefault(key, {"versions": set(), "curve": []})
        group["versions"].add(step["policy_version"])
        group["curve"].append((step["sim_time_s"], step["explored_m2"]))
        group["last"] = step
    finished = {(r["actor_id"], r["episode"]) for res in results.values()
                for topic, _, r in res.messages if topic == "/actor/episode"}  # fmt: skip
    episodes = []
    for (actor_id, episode), group in sorted(groups.items()):
        last = group["last"]
        episodes.append({
            "index": len(episodes), "actor_id": actor_id, "episode": episode, "home": last["home"],
            "policy_versions": sorted(group["versions"]), "steps": len(group["curve"]),
            "explored_m2": last["explored_m2"], "collisions": last["collisions"],
            "finished": (actor_id, episode) in finished, "curve": group["curve"],
        })  # fmt: skip
    return episodes


def _baseline_lines(path: str | None, episodes: list[dict]) -> dict[str, float]:
    """Mean explored m2 per baseline on the training home, from an `l2e bench` episodes.json."""
    if not path:
        return {}
    import json

    import numpy as np

    from l2e.evaluation.planners import LEARNED  # with the policy: torch, only when asked

    homes = {e["home"] for e in episodes}
    rows = [r for r in json.loads(Path(path).read_text())
            if r["home"] in homes and r["planner"].partition(":")[0] not in LEARNED]  # fmt: skip
    planners = sorted({r["planner"] for r in rows})
    return {
        p: float(np.mean([r["explored_m2"] for r in rows if r["planner"] == p])) for p in planners
    }


def inspect_path(
    path: str,
    episode: int | None = None,
    export: str | None = None,
    plot: str | None = None,
    baselines: str | None = None,
) -> int:
    console = terminal.console()
    results = load_run(path)
    console.print(_files_table(path, results))
    episodes = episodes_of(results)
    if episode is not None:
        _print_episode(console, episodes, episode)
    else:
        console.print(_episodes_table(episodes))
    metrics = _timed(results, "/learner/metrics")
    if metrics:
        last = metrics[-1]
        keys = [k for k in last if k.startswith("losses/") or k in ("phase", "sac_updates", "updates_per_s", "replay",
                "weights_version", "rejected", "received")]  # fmt: skip
        console.print(
            "training metrics (last): " + ", ".join(f"{k}={terminal.human(last[k])}" for k in keys)
        )
    if export == "csv":
        start = _start_ns(results)
        steps = ({"time_s": round((t - start) / 1e9, 3), **r} for t, r in steps_of(results))
        for name, rows in (("steps", steps), ("metrics", metrics)):
            out = _out_dir(path) / f"{name}.csv"
            _write_csv(out, rows)
            console.print(f"wrote {out}")
    if plot:
        console.print(
            f"wrote {plot_run(episodes, metrics, plot, _baseline_lines(baselines, episodes))}"
        )
    return 0


def _start_ns(results: dict[Path, ReadResult]) -> int:
    spans = [r.time_span_ns[0] for r in results.values() if r.time_span_ns]
    return min(spans) if spans else 0


def _timed(results: dict[Path, ReadResult], topic: str) -> list[dict]:
    """The topic's records in log-time order, each with `time_s`: seconds since the run's first
    logged message (every file of a run shares the wall clock it started on)."""
    start = _start_ns(results)
    timed = sorted(
        (t, r) for res in results.values() for name, t, r in res.messages if name == topic
    )
    return [{"time_s": round((t - start) / 1e9, 3), **r} for t, r in timed]


def _files_table(path: str, results: dict):
    """One row per channel of each file: messages, time span, and whether the file is whole."""
    from rich.table import Table

    table = Table(title=f"l2e inspect {path}")
    for column in ("file", "channel", "messages", "time span s", "state"):
        table.add_column(column)
    for file, result in results.items():
        counts = result.counts
        first, last = result.time_span_ns or (0, 0)
        span = (last - first) / 1e9
        state = (
            "complete"
            if result.complete
            else (
                f"truncated: recovered {result.recovered_bytes}/{result.total_bytes} bytes, {sum(counts.values())} messages"
            )
        )
        for k, (topic, count) in enumerate(sorted(counts.items())):
            table.add_row(file.name if k == 0 else "", topic, str(count), f"{span:.1f}" if k == 0 else "",
                          state if k == 0 else "")  # fmt: skip
        if not counts:
            table.add_row(file.name, "-", "0", "0", state)
    return table


def _print_episode(console, episodes: list[dict], episode: int) -> None:
    """One episode's explored area over time (about 20 lines)."""
    chosen = [e for e in episodes if e["index"] == episode]
    if not chosen:
        raise ValueError(f"--episode {episode}: the run has episodes 0..{len(episodes) - 1}")
    e = chosen[0]
    state = "" if e["finished"] else " (unfinished: the run stopped during it)"
    console.print(f"episode {episode}: actor {e['actor_id']} episode {e['episode']} in {e['home']}, "
                  f"policy versions {e['policy_versions']}, {e['steps']} steps, {e['collisions']} collisions{state}")  # fmt: skip
    for t, area in e["curve"][:: max(1, len(e["curve"]) // 20)]:
        console.print(f"  t = {t:6.1f} s  explored {area:7.2f} m2")


def _episodes_table(episodes: list[dict]):
    from rich.table import Table

    table = Table(title="episodes")
    for column in (
        "#",
        "actor",
        "episode",
        "home",
        "policy versions",
        "steps",
        "explored m2",
        "collisions",
        "state",
    ):
        table.add_column(column)
    for e in episodes:
        versions = e["policy_versions"]
        table.add_row(str(e["index"]), str(e["actor_id"]), str(e["episode"]), e["home"],
                      f"{versions[0]}..{versions[-1]}", str(e["steps"]), f"{e['explored_m2']:.1f}",
                      str(e["collisions"]), "finished" if e["finished"] else "unfinished")  # fmt: skip
    return table


def _out_dir(path: str) -> Path:
    p = Path(path)
    return p if p.is_dir() else p.parent


def _write_csv(path: Path, rows) -> None:
    """Rows (a list, or an iterator written as it goes) with the columns of the first row and
    of any row a list shows (nested values are left out)."""
    rows = iter(rows) if not isinstance(rows, list) else rows
    if isinstance(rows, list):
        fields = list(
            dict.fromkeys(k for r in rows for k, v in r.items() if not isinstance(v, dict | list))
        )
        first: list[dict] = []
    else:
        first = [row] if (row := next(rows, None)) is not None else []
        fields = [k for r in first for k, v in r.items() if not isinstance(v, dict | list)]
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(first)
        writer.writerows(rows)


def plot_run(
    episodes: list[dict], metrics: list[dict], out: str, baselines: dict[str, float] | None = None
) -> str:
    """Left: explored m2 per training episode (Fig. 4), baselines as lines; right: area vs time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4), dpi=100)
    demo = [e for e in episodes if e["policy_versions"][-1] == 0]
    learned = [e for e in episodes if e["policy_versions"][-1] > 0]
    for group, color, label in (
        (demo, "grey", "expert demonstrations"),
        (learned, "tab:blue", "policy (SAC)"),
    ):
        xs, ys = [e["index"] for e in group], [e["explored_m2"] for e in group]
        left.plot(xs, ys, "o-", ms=3, lw=0.8, color=color, label=label)
    colors = iter(["tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink"])
    for name, value in (baselines or {}).items():
        left.axhline(
            value, ls="--", lw=1.2, color=next(colors, "black"), label=f"{name} ({value:.1f})"
        )
    left.set_xlabel("episode")
    left.set_ylabel("explored m2 at the budget")
    left.set_title("training curve")
    left.legend(fontsize=8)
    for e in episodes[-8:]:
        times, areas = zip(*e["curve"], strict=True) if e["curve"] else ((), ())
        right.plot(times, areas, lw=1, label=f"#{e['index']} v{e['policy_versions'][-1]}")
    right.set_xlabel("sim time (s)")
    right.set_ylabel("explored m2")
    right.set_title("explored area versus time (last episodes)")
    right.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out
