"""tools/episode_diff.py: two real benches' episodes paired, the changed ones named."""

from __future__ import annotations

from dataclasses import replace

import pytest

from l2e.evaluation.bench import write_outputs
from l2e.evaluation.episode import evaluation_env, run_episode
from l2e.sim.env import SimConfig
from tools.episode_diff import main


def _bench(tmp_path, name: str, budgets_s: dict[int, float]):
    """A bench of NF in empty_home_1, one episode per seed, each with its own budget."""
    results = []
    for seed, budget_s in budgets_s.items():
        env = evaluation_env("empty_home_1", replace(SimConfig(), time_budget_s=budget_s))
        results.append(run_episode(env, "nf", seed))
    return str(write_outputs(results, tmp_path / name)["json"])


def test_only_the_episodes_played_differently_are_listed(tmp_path, capsys):
    before = _bench(tmp_path, "before", {0: 10.0, 1: 10.0})
    after = _bench(tmp_path, "after", {0: 10.0, 1: 15.0})
    assert main([before, after]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("empty_home_1 / nf / seed 1: ") and "at 10 s" in out[0]
    assert "at 15 s" in out[0].split("->")[1]
    assert out[1] == "1 of 2 episodes changed, 1 unchanged"
    assert out[2:] == ["before: 0 ended early, 0 collisions", "after: 0 ended early, 0 collisions"]


def test_a_file_that_is_not_a_bench_is_refused_in_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text('{"home": "x"}')
    assert main([str(bad), str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not an l2e bench episodes.json" in err
    with pytest.raises(SystemExit):
        main([])


def test_by_planner_gives_each_planners_mean_change(tmp_path, capsys):
    before = _bench(tmp_path, "before", {0: 10.0, 1: 10.0})
    after = _bench(tmp_path, "after", {0: 10.0, 1: 15.0})
    assert main([before, after, "--by-planner"]) == 0
    last = capsys.readouterr().out.splitlines()[-1]
    planner, rest = last.split(": ", 1)
    assert planner == "nf" and rest.startswith("1 of 2 changed, area +")
    area_change = float(rest.split("area ")[1].split(" ±")[0])
    assert area_change > 0  # a longer budget explores more in the one changed episode
