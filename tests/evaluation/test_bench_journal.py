import json
import subprocess
import sys
from dataclasses import replace

from l2e.evaluation.bench import run_bench
from l2e.evaluation.bench_journal import JOURNAL_NAME, BenchJournal
from l2e.explore.state import StateConfig
from l2e.sim.env import SimConfig

CONFIG = replace(SimConfig(time_budget_s=20.0), state=StateConfig(image_size_px=32))
HOMES, PLANNERS, SEEDS = ["empty_home_1"], ["nf", "rs"], [0, 1]


def _journal(tmp_path, config=CONFIG, planners=PLANNERS):
    return BenchJournal(tmp_path / JOURNAL_NAME, HOMES, planners, SEEDS, config)


def _keys(results):
    return [(r.home, r.planner, r.seed) for r in results]


def test_a_bench_cut_short_plays_only_what_its_journal_lacks_and_gives_the_same_episodes(
    tmp_path,
):
    straight = run_bench(HOMES, PLANNERS, SEEDS, CONFIG, workers=1, progress=False)
    # the first run played two episodes before it was cut; its journal holds them
    journal = _journal(tmp_path)
    journal.resume([(h, p, s) for h in HOMES for p in PLANNERS for s in SEEDS])
    for episode in straight[:2]:
        journal.record((episode.home, episode.planner, episode.seed), episode)
    played = []
    import l2e.evaluation.bench as bench

    real = bench._run_one
    bench._run_one = lambda task: played.append(task[:3]) or real(task)
    try:
        resumed = run_bench(HOMES, PLANNERS, SEEDS, CONFIG, workers=1, progress=False,
                            journal=_journal(tmp_path))  # fmt: skip
    finally:
        bench._run_one = real
    assert played == _keys(straight[2:])  # the journal's two were not played again
    assert _keys(resumed) == _keys(straight)
    assert [r.area_curve for r in resumed] == [r.area_curve for r in straight]
    lines = (tmp_path / JOURNAL_NAME).read_text().splitlines()
    assert len(lines) == 1 + 4  # the digest, then every episode as it finished


def test_a_journal_of_other_settings_is_started_afresh(tmp_path):
    tasks = [("empty_home_1", "nf", 0)]
    episode = run_bench(HOMES, ["nf"], [0], CONFIG, workers=1, progress=False)[0]
    journal = _journal(tmp_path)
    journal.resume(tasks)
    journal.record(tasks[0], episode)
    assert _journal(tmp_path).resume(tasks) == {tasks[0]: episode}  # the same settings: kept
    other_budget = replace(CONFIG, time_budget_s=30.0)
    assert _journal(tmp_path, config=other_budget).resume(tasks) == {}
    # and it was replaced, not appended to: the old settings' episode is gone for good
    assert _journal(tmp_path).resume(tasks) == {}


def test_a_checkpoint_trained_again_in_place_starts_the_journal_afresh(tmp_path):
    checkpoint = tmp_path / "best.pt"
    checkpoint.write_bytes(b"one")
    planners = [f"l2e:{checkpoint}"]
    first = _journal(tmp_path, planners=planners).digest
    checkpoint.write_bytes(b"other weights")
    assert _journal(tmp_path, planners=planners).digest != first


def test_a_line_torn_by_a_crash_is_dropped_and_the_episodes_before_it_stand(tmp_path):
    tasks = [("empty_home_1", "nf", 0), ("empty_home_1", "nf", 1)]
    episodes = run_bench(HOMES, ["nf"], [0, 1], CONFIG, workers=1, progress=False)
    journal = _journal(tmp_path)
    journal.resume(tasks)
    journal.record(tasks[0], episodes[0])
    with (tmp_path / JOURNAL_NAME).open("a") as handle:
        handle.write(json.dumps({"task": list(tasks[1])})[:15])  # killed mid-write
    resumed = _journal(tmp_path)
    assert resumed.resume(tasks) == {tasks[0]: episodes[0]}
    resumed.record(tasks[1], episodes[1])  # appended after a rewrite, not onto the torn line
    assert _journal(tmp_path).resume(tasks) == dict(zip(tasks, episodes, strict=True))


def test_l2e_bench_removes_its_journal_once_the_outputs_are_written(tmp_path):
    out = tmp_path / "bench"
    command = [sys.executable, "-m", "l2e.cli", "bench", "--homes", "empty_home_1", "--planners",
               "nf", "--seeds", "1", "--budget", "10", "--workers", "1", "--out", str(out)]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert (out / "episodes.json").is_file() and not (out / JOURNAL_NAME).exists()
    # the run's size is said before it starts (a count of seeds is easy to mistake for one seed)
    assert f"l2e bench: 1 episodes (1 homes x 1 planners x seed 0) -> {out}" in done.stderr
