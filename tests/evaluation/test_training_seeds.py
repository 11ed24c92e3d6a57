"""The goal table over training seeds: margins per home, T90 and AUC against the best rule, the
interval over the policies, and the command's errors."""

import json
import math

import pytest

from l2e.evaluation.bench import write_outputs
from l2e.evaluation.episode import EpisodeResult
from l2e.evaluation.training_seeds import (
    SeedMeasure,
    auc_margin_pct,
    goal_table,
    main,
    margins_by_home,
    t90_sooner_pct,
)


def episode(home, planner, seed, area, t90=None, auc=0.5, collisions=0):
    return EpisodeResult(
        home=home, planner=planner, seed=seed, explored_m2=area, coverage=area / 100,
        collisions=collisions, sim_time_s=100.0, decisions=100, terminated=False, wall_s=1.0,
        budget_s=100.0, explorable_m2=100.0, t90_s=t90, auc=auc,
        area_curve=[(0.0, 0.0), (100.0, area)], coverage_curve=[(0.0, 0.0), (100.0, area / 100)],
    )  # fmt: skip


def test_the_margin_is_over_the_best_rule_of_each_home_not_of_all_homes():
    runs = [
        episode("a", "nf", 0, 50.0), episode("a", "ig", 0, 40.0), episode("a", "l2e:x", 0, 55.0),
        episode("b", "nf", 0, 20.0), episode("b", "ig", 0, 40.0), episode("b", "l2e:x", 0, 30.0),
    ]  # fmt: skip
    margins = margins_by_home(runs, "l2e:x", ["nf", "ig"])
    assert margins == pytest.approx({"a": 10.0, "b": -25.0})


def test_t90_is_against_the_fastest_rule_and_an_episode_never_reaching_90_counts_as_late():
    runs = [episode("a", "nf", s, 90, t90=t) for s, t in enumerate((100.0, 120.0, 140.0))]
    runs += [episode("a", "tour", s, 90, t90=t) for s, t in enumerate((80.0, 90.0, None))]
    runs += [episode("a", "l2e:x", s, 90, t90=t) for s, t in enumerate((60.0, 72.0, 500.0))]
    # tour's median is 90 (its None counts as the latest), the policy's 72: 20 % sooner
    assert t90_sooner_pct(runs, "l2e:x", ["nf", "tour"]) == pytest.approx(20.0)
    never = [episode("a", "l2e:y", s, 90, t90=None) for s in range(3)]
    assert math.isnan(t90_sooner_pct(runs + never, "l2e:y", ["nf", "tour"]))


def test_auc_margin_is_over_the_best_rules_mean_auc():
    runs = [episode("a", "nf", 0, 1, auc=0.4), episode("a", "tour", 0, 1, auc=0.5)]
    runs += [episode("a", "l2e:x", 0, 1, auc=0.6), episode("a", "l2e:x", 1, 1, auc=0.5)]
    assert auc_margin_pct(runs, "l2e:x", ["nf", "tour"]) == pytest.approx(10.0)


def test_a_goal_needing_the_interval_above_zero_fails_on_a_wide_spread():
    steady = SeedMeasure("m", [4.0, 4.5, 5.0], "", 3.0, interval_above_zero=True)
    spread = SeedMeasure("m", [-4.0, 4.5, 13.0], "", 3.0, interval_above_zero=True)
    assert steady.met and steady.half_width == pytest.approx(4.303 * 0.5 / math.sqrt(3), rel=1e-3)
    assert spread.mean == pytest.approx(steady.mean) and not spread.met
    assert SeedMeasure("m", [1.0, 2.0], "", 3.0).met is False


def test_the_table_reads_bench_outputs_and_counts_every_policy_collision(tmp_path):
    policies = ["l2e:p0", "l2e:p1"]
    homes = []
    for home, base in (("a", 50.0), ("b", 80.0)):
        for seed in range(2):
            homes += [episode(home, "nf", seed, base), episode(home, "ig", seed, base - 5)]
            homes += [episode(home, "l2e:p0", seed, base * 1.1, collisions=seed)]
            homes += [episode(home, "l2e:p1", seed, base * (1.02 if home == "a" else 0.9))]
    write_outputs(homes, tmp_path / "homes")
    table = goal_table(policies, homes=tmp_path / "homes" / "episodes.json")
    rows = {line.split(" | ")[0].strip("| "): line for line in table.splitlines()}
    mean_row = rows["built-in homes: mean margin over the best rule of each home (%)"]
    assert "| +10.0 | -4.0 |" in mean_row and "+3.0 ±" in mean_row
    # the mean margin is above 0, but policy 1 loses home b by more than policy 0 wins it
    worst = rows["built-in homes: the worst home's margin (%)"]
    assert "| +10.0 | -10.0 |" in worst and "| no |" in worst and "b +0.0" in worst
    assert "Collisions: 2 in 8 episodes" in table  # seed 1 of policy 0 in both homes


def test_mistakes_are_one_line_and_exit_2(tmp_path, capsys):
    runs = [episode("a", "nf", 0, 50.0), episode("a", "l2e:x", 0, 55.0)]
    write_outputs(runs, tmp_path)
    path = str(tmp_path / "episodes.json")
    assert main(["--policies", "l2e:missing", "--homes", path]) == 2
    assert main(["--policies", "l2e:x"]) == 2
    assert main(["--policies", "l2e:x", "--homes", str(tmp_path / "none.json")]) == 2
    errors = capsys.readouterr().err.strip().splitlines()
    assert len(errors) == 3 and all("error:" in line for line in errors)
    assert "l2e:missing" in errors[0] and "none.json" in errors[2]
    with pytest.raises(SystemExit) as bad_flag:
        main(["--policies", "l2e:x", "--sensor", "lidar"])
    assert bad_flag.value.code == 2


def test_the_table_is_written_where_asked(tmp_path, capsys):
    runs = [episode("a", "nf", s, 50.0) for s in range(2)]
    runs += [episode("a", "l2e:x", s, 60.0) for s in range(2)]
    write_outputs(runs, tmp_path)
    out = tmp_path / "goals" / "table.md"
    assert main(["--policies", "l2e:x", "--sensor", f"wide={tmp_path / 'episodes.json'}",
                 "--out", str(out)]) == 0  # fmt: skip
    assert out.read_text() == capsys.readouterr().out
    assert "sensor wide: mean margin" in out.read_text()
    assert json.loads((tmp_path / "episodes.json").read_text())[0]["planner"] == "nf"


def test_one_policy_gets_no_interval_rather_than_nan(tmp_path):
    runs = [episode("a", "nf", s, 50.0) for s in range(2)]
    runs += [episode("a", "l2e:x", s, 55.0) for s in range(2)]
    write_outputs(runs, tmp_path)
    table = goal_table(["l2e:x"], homes=tmp_path / "episodes.json")
    assert "nan" not in table and "+10.0 (one run, no interval)" in table


def test_a_policy_without_a_median_t90_shows_a_dash_not_nan(tmp_path):
    """Half or more of its episodes never reached 90 %: no median, so no value and no mean."""
    runs = [episode("a", "nf", s, 90, t90=100.0) for s in range(3)]
    runs += [episode("a", "l2e:x", s, 90, t90=80.0) for s in range(3)]
    runs += [episode("a", "l2e:y", s, 50, t90=None) for s in range(3)]
    write_outputs(runs, tmp_path)
    table = goal_table(["l2e:x", "l2e:y"], large=tmp_path / "episodes.json")
    row = next(line for line in table.splitlines() if "T90 sooner" in line)
    assert "nan" not in table
    assert "| +20.0 | - | - (a policy has no value) | >= 15 % | no |" in row


def test_one_bench_run_per_seed_makes_one_table_with_the_rules_counted_once(tmp_path, capsys):
    rules = [episode(h, "nf", s, 50.0) for h in "ab" for s in range(2)]
    for name, area in (("p0", 55.0), ("p1", 45.0)):
        write_outputs(rules + [episode(h, f"l2e:{name}", s, area) for h in "ab" for s in range(2)],
                      tmp_path / name)  # fmt: skip
    paths = f"{tmp_path / 'p0' / 'episodes.json'},{tmp_path / 'p1' / 'episodes.json'}"
    assert main(["--policies", "l2e:p0,l2e:p1", "--homes", paths]) == 0
    table = capsys.readouterr().out
    assert "| +10.0 | -10.0 |" in table
    assert "Collisions: 0 in 8 episodes" in table  # each policy's 4, the rules' 4 not counted twice


def test_bench_runs_that_disagree_on_an_episode_are_refused(tmp_path, capsys):
    write_outputs([episode("a", "nf", 0, 50.0), episode("a", "l2e:p0", 0, 55.0)], tmp_path / "p0")
    write_outputs([episode("a", "nf", 0, 48.0), episode("a", "l2e:p1", 0, 45.0)], tmp_path / "p1")
    paths = f"{tmp_path / 'p0' / 'episodes.json'},{tmp_path / 'p1' / 'episodes.json'}"
    assert main(["--policies", "l2e:p0,l2e:p1", "--homes", paths]) == 2
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1 and "nf in a (seed 0) differs between" in error
