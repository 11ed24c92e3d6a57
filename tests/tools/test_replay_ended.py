"""tools/replay_ended.py: a real bench's ended episodes played again, the changed ones named."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

from l2e.evaluation.bench import write_outputs
from l2e.evaluation.episode import evaluation_env, run_episode
from l2e.sim.env import SimConfig
from tools.replay_ended import home_spec, main


def _bench(tmp_path) -> str:
    """NF in empty_home_1 for 10 s, seeds 0 and 1; seed 0's record is marked as ended (what the
    replay picks), seed 1's ran to its budget (left alone)."""
    results = []
    for seed in (0, 1):
        env = evaluation_env("empty_home_1", replace(SimConfig(), time_budget_s=10.0))
        results.append(run_episode(env, "nf", seed))
    path = write_outputs(results, tmp_path / "bench")["json"]
    records = json.loads(path.read_text())
    records[0]["terminated"] = True
    path.write_text(json.dumps(records))
    return str(path)


def test_an_ended_episode_played_again_unchanged_is_the_same(tmp_path, capsys):
    out = tmp_path / "replayed.json"
    assert main([_bench(tmp_path), "--out", str(out)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("[1/1] empty_home_1 nf seed 0: same")
    assert lines[-1] == "0 of 1 ended episodes changed"
    (row,) = json.loads(out.read_text())
    assert row["before"]["explored_m2"] == row["after"]["explored_m2"]


def test_an_override_that_changes_the_episode_is_reported(tmp_path, capsys):
    assert main([_bench(tmp_path), "--set", "sim.robot.max_speed_mps=0.1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "seed 0: changed" in lines[0] and lines[-1] == "1 of 1 ended episodes changed"


def test_home_names_map_to_the_specs_that_play_them(tmp_path):
    (tmp_path / "r2v_plan.json").write_text("{}")
    assert home_spec("large_7", str(tmp_path)) == "large:7"
    assert home_spec("r2v_plan", str(tmp_path)) == str(tmp_path / "r2v_plan.json")
    assert home_spec("furnished_home_1", str(tmp_path)) == "furnished_home_1"


def test_a_missing_file_is_refused_in_one_line(tmp_path, capsys):
    assert main([str(tmp_path / "none.json")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "none.json" in err


def test_the_documented_command_line_starts():
    # `python -m tools.replay_ended` from the repository root, as docs/results.md gives it
    root = Path(__file__).parents[2]
    done = subprocess.run([sys.executable, "-m", "tools.replay_ended", "--help"], cwd=root,
                          capture_output=True, text=True, timeout=120)  # fmt: skip
    assert done.returncode == 0 and "Play again, with overrides" in done.stdout
