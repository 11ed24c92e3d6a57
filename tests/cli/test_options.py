"""The config arguments every command shares."""

import argparse

import pytest

from l2e.cli.options import add_config_args, run_config, sim_config
from l2e.common.config import ConfigError
from l2e.sim.env import SimConfig


def _parse(argv, positional=True):
    parser = argparse.ArgumentParser()
    add_config_args(parser, positional=positional)
    return parser.parse_args(argv)


def test_no_file_and_no_set_keeps_the_envs_own_defaults():
    assert sim_config(_parse([], positional=False)) == SimConfig()


def test_a_file_then_set_flags_then_the_commands_own_flags(tmp_path):
    path = tmp_path / "run.yaml"
    path.write_text("schedule: {sac_env_steps: 50, min_replay: 10}\nrun_name: mine\n")
    args = _parse([str(path), "--set", "schedule.sac_env_steps=70"])
    config = run_config(args, {"schedule": {"min_replay": 20}})
    assert (config.run_name, config.schedule.sac_env_steps, config.schedule.min_replay) == (
        "mine",
        70,
        20,
    )
    assert _parse(["--config", str(path)]).config == str(path)


def test_a_bad_flag_is_a_config_error():
    with pytest.raises(ConfigError, match="--set"):
        run_config(_parse(["--set", "schedule.sac_env_step=1"]))
