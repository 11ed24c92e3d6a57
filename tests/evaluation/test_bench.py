import json
from dataclasses import replace

import numpy as np
import pytest

from l2e.cli import main
from l2e.evaluation.bench import included_episodes, markdown_table, run_bench, write_outputs
from l2e.evaluation.episode import EpisodeResult
from l2e.explore.state import StateConfig
from l2e.sim.env import SimConfig


def test_bench_writes_every_episode_a_table_and_plots(tmp_path):
    config = replace(SimConfig(time_budget_s=20.0), state=StateConfig(image_size_px=32))
    results = run_bench(["empty_home_1"], ["nf", "rs"], [0, 1], config, workers=1, progress=False)
    assert [(r.planner, r.seed) for r in results] == [("nf", 0), ("nf", 1), ("rs", 0), ("rs", 1)]
    paths = write_outputs(results, tmp_path)
    rows = json.loads(paths["json"].read_text())
    assert len(rows) == 4 and all(r["sim_time_s"] <= 20 for r in rows)
    table = paths["table"].read_text()
    assert "| empty_home_1 |" in table and "nf area (m2)" in table
    assert (tmp_path / "area_empty_home_1.png").stat().st_size > 0
    # improvement columns appear once a learned planner is in the results
    for r in results[:2]:
        r.planner = "l2e:x"
    assert "minimum improve" in markdown_table(results)


def test_bench_rejects_bad_arguments(capsys):
    assert main(["bench", "--homes", "nowhere_home", "--seeds", "1"]) == 2
    assert "unknown home 'nowhere_home'" in capsys.readouterr().err
    assert main(["bench", "--homes", "empty_home_1", "--planners", "nf,xx", "--seeds", "1"]) == 2
    assert "unknown planner 'xx'" in capsys.readouterr().err
    assert main(["bench", "--homes", "empty_home_1", "--seeds", "ten"]) == 2
    assert "--seeds expects" in capsys.readouterr().err


def _episode(home, planner, seed, area):
    return EpisodeResult(home, planner, seed, area, 0.5, 0, 10.0, 10, False, 0.1)


def test_table_ranks_every_learned_planner_against_the_best_baseline_of_each_home():
    areas = {  # home -> planner -> area, one seed
        "a": {"nf": 10.0, "ig": 20.0, "l2e:x": 22.0, "l2e@1:x": 19.0},
        "b": {"nf": 40.0, "ig": 30.0, "l2e:x": 38.0, "l2e@1:x": 44.0},
    }
    results = [_episode(h, p, 0, v) for h, row in areas.items() for p, v in row.items()]
    table = markdown_table(results)
    # l2e:x: +10 % in a (vs ig), -5 % in b (vs nf); l2e@1:x: -5 % and +10 %
    assert "| a | +10.0 % | -5.0 % |" in table and "| b | -5.0 % | +10.0 % |" in table
    assert "l2e:x against the best baseline of each home: mean improvement +2.5 %" in table
    assert "l2e@1:x against the best baseline of each home: mean improvement +2.5 %" in table
    assert table.count("wins 1 of 2 homes") == 2
    # and against each single baseline: nf +120 % and -5 %, ig +10 % and +26.7 %
    assert "l2e:x against each baseline, mean over homes: nf +57.5 %, ig +18.3 %." in table
    assert "bootstrap" not in table  # two homes are too few for an interval


def test_many_plans_get_a_bootstrap_interval_around_the_mean_margin():
    rng = np.random.default_rng(1)
    results = []
    for plan in range(40):
        best = 30.0 + plan
        gain = rng.normal(2.0, 4.0)
        results += [_episode(f"p{plan}", "nfig", 0, best), _episode(f"p{plan}", "nf", 0, best - 5)]
        results.append(_episode(f"p{plan}", "l2e:x", 0, best * (1 + gain / 100)))
    line = next(x for x in markdown_table(results).splitlines() if "of each home" in x)
    mean = float(line.split("mean improvement ")[1].split(" %")[0])
    low, high = (float(x) for x in line.split("over homes ")[1].split(" %")[0].split(" .. "))
    # about 4 / sqrt(40) * 1.96 = 1.2 points either side of the mean
    assert low < mean < high and 0.6 < high - mean < 2.0 and 0.6 < mean - low < 2.0
    assert "wins" in line and "of 40 homes" in line


def test_include_keeps_the_earlier_episodes_of_this_runs_homes_and_seeds(tmp_path):
    earlier = [
        _episode(h, p, s, 1.0) for h in ("a", "b", "c") for p in ("nf", "l2e:x") for s in (0, 1)
    ]
    new = [_episode(h, "l2e:x", 0, 2.0) for h in ("a", "b")]
    kept = included_episodes(earlier, new, "old.json")
    assert sorted((r.home, r.planner, r.seed) for r in kept) == [("a", "nf", 0), ("b", "nf", 0)]
    with pytest.raises(ValueError, match="no episode of old.json"):
        included_episodes(earlier, [_episode("d", "l2e:x", 5, 2.0)], "old.json")


def test_bench_refuses_a_bad_include_before_running(tmp_path, capsys):
    bad = tmp_path / "episodes.json"
    bad.write_text("{not json")
    args = ["bench", "--homes", "empty_home_1", "--planners", "nf", "--seeds", "1"]
    assert main([*args, "--include", str(bad)]) == 2
    assert "is not the episodes.json of `l2e bench`" in capsys.readouterr().err
    assert main([*args, "--include", str(tmp_path / "missing.json")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_intervals_are_student_t_with_the_sample_std():
    from l2e.evaluation.bench import t_half_width

    assert t_half_width(1.0, 10) == pytest.approx(2.2622 / np.sqrt(10), rel=1e-4)  # not 1.96
    assert t_half_width(1.0, 2) == pytest.approx(12.706 / np.sqrt(2), rel=1e-4)
    assert np.isnan(t_half_width(1.0, 1))
    areas = [10.0, 12.0, 14.0]  # sample std 2: half-width 4.303 * 2 / sqrt(3) = 4.97
    table = markdown_table([_episode("h", "nf", s, a) for s, a in enumerate(areas)])
    assert "12.0 ± 5.0" in table and "Student-t" in table


def test_the_coverage_columns_come_from_each_episodes_curve(tmp_path):
    # one planner that maps the whole (small) home within a long budget, one that never moves on
    config = replace(SimConfig(time_budget_s=240.0), state=StateConfig(image_size_px=32))
    results = run_bench(["empty_home_1"], ["tour"], [0], config, workers=1, progress=False)
    episode = results[0]
    assert episode.explorable_m2 > 0 and episode.budget_s == 240.0
    curve = np.array(episode.coverage_curve)
    assert curve[0, 1] < 0.9 <= curve[-1, 1] <= 1.0  # it got to 90 % of the explorable area
    assert 0 < episode.t90_s < episode.sim_time_s and episode.path_length_m > 1.0
    assert 0 < episode.auc < 1
    table = markdown_table(results)
    assert "| tour | " in table and "1 of 1" in table  # reached 90 %
    paths = write_outputs(results, tmp_path)
    assert paths["plot_coverage"].stat().st_size > 0
    header = paths["csv"].read_text().splitlines()[0].split(",")
    assert {"t90_s", "t99_s", "auc", "path_length_m", "goal_switches", "explorable_m2"} <= set(
        header
    )
    short = replace(episode, t90_s=None, t99_s=None)
    assert "| tour | " in markdown_table([short]) and "0 of 1" in markdown_table([short])


def test_median_time_counts_an_episode_that_never_got_there_as_the_latest():
    from l2e.evaluation.bench import median_time_s

    assert median_time_s([10.0, 30.0, None]) == 30.0
    assert median_time_s([10.0, None]) is None  # half never did
    assert median_time_s([10.0, 20.0, 30.0, None]) == 25.0


def test_each_planner_is_compared_with_nfig_episode_by_episode(tmp_path, capsys):
    results = [_episode("h", "nfig", s, a) for s, a in enumerate([10.0, 20.0, 30.0])]
    results += [_episode("h", "tour", s, a) for s, a in enumerate([11.0, 20.0, 33.0])]
    for r in results:
        r.area_curve = [(0.0, 0.0), (10.0, r.explored_m2)]
    table = markdown_table(results)
    # +10 %, 0 %, +10 %: mean +6.7 %, sample std 5.77, t(0.975, 2) = 4.303: half-width 14.3
    assert "| tour | +6.7 ± 14.3 % |" in table and "| 2 / 1 / 0 |" in table
    # the same episodes tabulated again from episodes.json, nothing run
    write_outputs(results, tmp_path / "first")
    assert main(["bench", "--planners", "", "--include", str(tmp_path / "first" / "episodes.json"),
                 "--out", str(tmp_path / "again")]) == 0  # fmt: skip
    assert (tmp_path / "again" / "table.md").read_text() == table
    assert main(["bench", "--planners", "", "--out", str(tmp_path / "x")]) == 2
    assert "--planners is empty" in capsys.readouterr().err


def test_mean_interval_cell_says_one_run_instead_of_nan():
    from l2e.evaluation.bench import mean_interval_cell, t_half_width

    assert mean_interval_cell([4.0]) == "+4.0 (one run, no interval)"
    values = np.array([1.0, 2.0, 6.0])
    expected = f"+3.0 ± {t_half_width(float(values.std(ddof=1)), 3):.1f}"
    assert mean_interval_cell(values) == expected
