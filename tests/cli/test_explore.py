"""`l2e explore` as a user runs it: the summary line, JSON, a config's sim section, clear errors."""

import json

from l2e.cli import main


def test_explore_prints_one_json_line_with_the_episode(capsys):
    assert (
        main(["explore", "--home", "empty_home_1", "--planner", "nf", "--seed", "1", "--json"]) == 0
    )
    result = json.loads(capsys.readouterr().out)
    assert result["home"] == "empty_home_1" and result["planner"] == "nf" and result["seed"] == 1
    assert result["explored_m2"] > 20 and result["collisions"] == 0


def test_set_flags_reach_the_env(capsys):
    args = ["explore", "--home", "empty_home_1", "--planner", "nf", "--json"]
    assert main([*args, "--set", "sim.time_budget_s=10"]) == 0
    assert json.loads(capsys.readouterr().out)["sim_time_s"] <= 10.0


def test_a_run_configs_sim_section_sets_the_env(tmp_path, capsys):
    config = tmp_path / "run.yaml"
    config.write_text("sim:\n  time_budget_s: 5\n  sensor_profile: lidar\n")
    assert (
        main(
            [
                "explore",
                "--home",
                "empty_home_1",
                "--planner",
                "nf",
                "--json",
                "--config",
                str(config),
            ]
        )
        == 0
    )
    assert json.loads(capsys.readouterr().out)["sim_time_s"] <= 5.0


def test_mistakes_are_one_line_and_exit_2(capsys):
    assert main(["explore", "--home", "empty_home_1", "--planner", "nff"]) == 2
    assert main(["explore", "--home", "no_such_home", "--planner", "nf"]) == 2
    assert main(["explore", "--home", "empty_home_1", "--set", "sim.sensor_profile=sonar"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 3 and all(line.startswith("l2e explore: error: ") for line in lines)
    assert "did you mean 'nf'" in lines[0] and "sonar" in lines[2]


def test_every_sensor_profile_runs_an_episode(capsys):
    for sensor in ("wide", "lidar"):
        args = ["explore", "--home", "empty_home_1", "--planner", "nf", "--sensor", sensor]
        assert main([*args, "--json", "--set", "sim.time_budget_s=5"]) == 0
        result = json.loads(capsys.readouterr().out)
        assert result["sim_time_s"] <= 5.0 and result["explored_m2"] > 0
