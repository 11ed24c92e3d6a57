"""The learning curve over a real (serial) training run's snapshots and logs."""

import json
import shutil

import pytest

from l2e.common.config import apply_overrides
from l2e.evaluation.bench import run_bench, write_outputs
from l2e.evaluation.learning_curve import (
    epoch_snapshot,
    learning_curve,
    main,
    plan_points,
    snapshots_at,
    training_wall_s,
    wall_min_at,
)
from l2e.learner import learner
from l2e.runs.run_config import RunConfig
from l2e.runs.serial import run_serial
from l2e.sim.env import SimConfig
from tests.conftest import SIM

HOME = "empty_home_1"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """Three SAC epochs of 100 decisions, a snapshot after each."""
    config = apply_overrides(RunConfig(sim=SIM), {
        "learner": {"model": {"cnn_channels": [8, 8, 8, 8], "image_feature_dim": 16, "robot_feature_dim": 8,
                              "hidden_dim": 16},
                    "bc": {"demo_episodes": 1, "updates": 5, "batch_size": 16},
                    "sac": {"batch_size": 16}, "replay_capacity": 1000, "threads": 1},
        "schedule": {"sac_env_steps": 300, "epoch_env_steps": 100, "min_replay": 32, "weights_every_updates": 20,
                     "train_homes": [HOME], "eval_homes": [HOME], "eval_seeds": [7]},
    })  # fmt: skip
    run_dir = tmp_path_factory.mktemp("curve") / "run"
    run_serial(config, run_dir, progress=False)
    return run_dir


@pytest.fixture(scope="module")
def rules(run):
    episodes = run_bench([HOME], ["nf"], [0], SimConfig(), workers=1, progress=False)
    write_outputs(episodes, run.parent / "rules")
    return episodes


def test_snapshots_are_named_as_the_learner_names_them(run):
    assert epoch_snapshot(run, 2) == learner.epoch_snapshot(run, 2)
    assert [p.name for p in snapshots_at(run, 300, 100, 2)] == ["epoch-002.pt", "epoch-003.pt"]
    assert [p.name for p in snapshots_at(run, 100, 100, 3)] == ["epoch-001.pt"]  # none before 1
    with pytest.raises(ValueError, match="epoch-004.pt"):
        snapshots_at(run, 400, 100, 1)


def test_wall_time_grows_with_the_decisions_logged(run):
    points = training_wall_s(run)
    assert points and [s for s, _ in points] == sorted(s for s, _ in points)
    assert [w for _, w in points] == sorted(w for _, w in points)
    assert max(s for s, _ in points) >= 300
    assert 0 <= wall_min_at(points, 100) <= wall_min_at(points, 300)
    assert wall_min_at(points, 10**6) is None


def test_each_point_averages_its_snapshots_against_the_best_rule(run, rules):
    curve = learning_curve([run], [100, 300], [HOME], [0], rules, window=2, progress=False)
    assert [p.decisions for p in curve] == [100, 300]
    # the same snapshots played again give the same episodes (seeded), so the point's numbers
    later = snapshots_at(run, 300, 100, 2)
    again = run_bench([HOME], [f"l2e@1:{p}" for p in later], [0], SimConfig(), workers=1,
                      progress=False)  # fmt: skip
    area = sum(r.explored_m2 for r in again) / 2
    assert curve[1].explored_m2 == pytest.approx(area)
    nf = rules[0].explored_m2
    margins = [(r.explored_m2 - nf) / nf * 100 for r in again]
    assert curve[1].margin_pct == pytest.approx(sum(margins) / 2)
    assert curve[0].wall_min <= curve[1].wall_min


def test_the_command_writes_the_table_json_and_plot(run, rules, capsys):
    out = run.parent / "out"
    args = ["--runs", str(run), "--points", "200", "--homes", HOME, "--seeds", "0",
            "--baselines", str(run.parent / "rules" / "episodes.json"), "--window", "1",
            "--base", "100", "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    table = (out / "curve.md").read_text()
    assert "| 200 | 2 | 1 |" in table
    assert "(one run, no interval)" in table and "nan" not in table
    assert json.loads((out / "curve.json").read_text())[0]["decisions"] == 200
    assert (out / "curve.png").read_bytes()[:4] == b"\x89PNG"
    capsys.readouterr()


def test_mistakes_are_one_line_and_exit_2(run, rules, capsys):
    base = ["--baselines", str(run.parent / "rules" / "episodes.json")]
    assert main(["--runs", str(run), "--points", "100", "--homes", "nowhere", *base]) == 2
    assert main(["--runs", str(run.parent / "none"), "--points", "100", *base]) == 2
    assert main(["--runs", str(run), "--points", "0", *base]) == 2
    assert main(["--runs", str(run), "--points", "100", "--seeds", "x", *base]) == 2
    errors = capsys.readouterr().err.strip().splitlines()
    assert len(errors) == 4 and all(": error: " in line for line in errors)
    assert "nowhere" in errors[0] and "none" in errors[1] and "'0'" in errors[2]


@pytest.fixture(scope="module")
def short_run(run):
    """The same run as if it had been stopped after its first epoch (its later snapshots gone)."""
    short = run.parent / "short"
    shutil.copytree(run, short)
    for later in (2, 3):
        epoch_snapshot(short, later).unlink()
    return short


def test_a_run_not_trained_to_a_point_is_left_out_of_it_and_said(run, short_run):
    plan, left_out = plan_points([run, short_run], [100, 300], window=1)
    assert sorted((r.name, n) for r, n in plan) == [("run", 100), ("run", 300), ("short", 100)]
    assert len(left_out) == 1 and "short" in left_out[0] and "epoch-003.pt" in left_out[0]
    assert "300 point" in left_out[0]
    with pytest.raises(ValueError, match="no run was trained to 400"):
        plan_points([run, short_run], [100, 400], window=1)


def test_the_table_counts_the_runs_of_each_point(run, short_run, rules, capsys):
    out = run.parent / "out_short"
    args = ["--runs", f"{run},{short_run}", "--points", "100,300", "--homes", HOME, "--seeds", "0",
            "--baselines", str(run.parent / "rules" / "episodes.json"), "--window", "1",
            "--base", "100", "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    table = (out / "curve.md").read_text()
    assert "| 100 | 1 | 2 |" in table and "| 300 | 3 | 1 |" in table
    assert "(one run, no interval)" in table.splitlines()[-1]
    notes = capsys.readouterr().err.strip().splitlines()
    assert len(notes) == 1 and ": note: " in notes[0] and "short" in notes[0]
    assert main([*args[:2], "--points", "400", *args[4:]]) == 2
    assert "no run was trained to 400" in capsys.readouterr().err
