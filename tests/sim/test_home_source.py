import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from l2e.actors.rollout import EnvRunner
from l2e.cli import main
from l2e.sim.env import ExplorationEnv, SimConfig
from l2e.sim.home_source import check_home_spec, draw_home, plan_files, plan_half


def write_plans(folder, count: int) -> list[str]:
    """`count` small rectangular apartments, each a distinct size (so each is recognizable)."""
    folder.mkdir(exist_ok=True)
    names = []
    for k in range(count):
        width = 4.0 + 0.25 * k
        plan = {"id": f"plan_{k:02d}", "verts": [[0, 0], [width, 0], [width, 3], [0, 3]]}
        (folder / f"plan_{k:02d}.json").write_text(json.dumps(plan))
        names.append(f"plan_{k:02d}")
    return names


def test_the_halves_split_a_folder_and_stay_put_as_it_grows(tmp_path):
    names = write_plans(tmp_path / "plans", 12)
    train = plan_files(f"plans:{tmp_path / 'plans'}#train")
    heldout = plan_files(f"plans:{tmp_path / 'plans'}#heldout")
    everything = plan_files(str(tmp_path / "plans"))
    assert sorted(train + heldout) == everything and not set(train) & set(heldout)
    assert len(everything) == len(names) and train and heldout
    # more plans never move an old plan to the other side
    write_plans(tmp_path / "plans", 30)
    grown = plan_files(f"plans:{tmp_path / 'plans'}#train")
    assert set(train) <= set(grown)
    assert all(plan_half(name) in ("train", "heldout") for name in names)


def test_bad_plan_specs_name_the_problem(tmp_path):
    write_plans(tmp_path / "plans", 3)
    with pytest.raises(ValueError, match="must be one of"):
        plan_files(f"plans:{tmp_path / 'plans'}#test")
    with pytest.raises(ValueError, match="is not a folder"):
        check_home_spec(f"plans:{tmp_path / 'nowhere'}")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="no .json floor plans"):
        check_home_spec(f"plans:{tmp_path / 'empty'}")
    with pytest.raises(ValueError, match="unknown home"):
        EnvRunner(SimConfig(), ("furnished_home_2", "nowhere_home"), seed=0)
    check_home_spec("generated")  # drawn per episode: nothing to check


def test_an_env_draws_a_plan_of_the_half_per_episode(tmp_path):
    write_plans(tmp_path / "plans", 12)
    spec = f"plans:{tmp_path / 'plans'}#train"
    train_ids = {Path(p).stem for p in plan_files(spec)}
    env = ExplorationEnv(replace(SimConfig(), home=spec))
    homes = {env.reset(seed=seed)[1]["home"] for seed in range(12)}
    assert homes <= train_ids and len(homes) > 1
    rng = np.random.default_rng(0)
    assert draw_home("furnished_home_1", rng) == "furnished_home_1"
    assert draw_home("generated", rng).startswith("generated:")


def test_bench_runs_one_half_of_a_folder(tmp_path, capsys):
    write_plans(tmp_path / "plans", 6)
    spec = f"plans:{tmp_path / 'plans'}#heldout"
    out = tmp_path / "out"
    args = ["bench", "--homes", spec, "--planners", "nf", "--seeds", "1", "--budget", "5"]
    assert main([*args, "--workers", "1", "--out", str(out)]) == 0
    rows = json.loads((out / "episodes.json").read_text())
    expected = {Path(p).stem for p in plan_files(spec)}
    assert {r["home"] for r in rows} == expected
    assert main(["bench", "--homes", f"plans:{tmp_path}/plans#half", "--seeds", "1"]) == 2
    assert "must be one of" in capsys.readouterr().err


def test_bench_draws_a_training_home_per_seed_as_the_selection_stage_does(tmp_path):
    out = tmp_path / "out"
    args = ["bench", "--homes", "generated", "--planners", "nf", "--seeds", "3,4", "--budget", "5"]
    assert main([*args, "--workers", "1", "--out", str(out)]) == 0
    rows = json.loads((out / "episodes.json").read_text())
    env = ExplorationEnv(replace(SimConfig(), home="generated"))
    assert [r["home"] for r in rows] == [env.reset(seed=s)[1]["home"] for s in (3, 4)]
    assert rows[0]["home"] != rows[1]["home"] and rows[0]["home"].startswith("generated")


def test_launch_refuses_a_bad_training_home_before_starting_anything(tmp_path):
    from l2e.runs.launch import resolve_launch_config

    path = tmp_path / "run.yaml"
    path.write_text(f"schedule:\n  train_homes: [furnished_home_2, 'plans:{tmp_path}/nowhere']\n")
    with pytest.raises(ValueError, match="nowhere' is not a folder"):
        resolve_launch_config(str(path), "x")
