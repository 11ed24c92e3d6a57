import re
from pathlib import Path

import pytest

from l2e.common.config import ConfigError, apply_overrides
from l2e.runs.run_config import (
    RunConfig,
    default_config_path,
    load_run_config,
    pins_no_port,
    seeded_learner,
    with_free_port,
)

DEPLOY = Path(__file__).parents[2] / "deploy"
TRAINING = sorted(DEPLOY.glob("train_*.yaml")) + sorted(DEPLOY.glob("experiments/*.yaml"))


@pytest.mark.parametrize("path", TRAINING, ids=lambda p: p.name)
def test_every_training_config_loads_names_its_run_and_leaves_the_port_to_launch(path):
    config = load_run_config(path)
    assert config.run_name == path.stem  # the run's folder and `make train RUN=` name
    assert pins_no_port(config)  # two runs at once never share a hand-picked port
    assert config.schedule.sac_env_steps > 0 and config.actors.count >= 1


@pytest.mark.parametrize(
    "name", ["multihost.yaml", "router.yaml", "secure.yaml"], ids=lambda name: name
)
def test_deployment_configs_say_where_to_meet(name):
    config = load_run_config(DEPLOY / name)
    assert not pins_no_port(config)
    assert config.actor_transport.connect


def test_the_built_in_default_is_the_one_default():
    assert default_config_path().is_file()
    config = load_run_config()
    assert config.run_name == "local" and pins_no_port(config)
    assert load_run_config(None, ["schedule.sac_env_steps=12"]).schedule.sac_env_steps == 12


def test_a_free_port_is_given_to_both_sides():
    config = with_free_port(load_run_config())
    (listen,) = config.transport.listen
    assert listen.startswith("tcp/127.0.0.1:") and int(listen.rsplit(":", 1)[1]) > 0
    assert config.actor_transport.connect == (listen,)
    assert not pins_no_port(config)


def test_drawing_the_path_and_reading_it_go_together():
    with pytest.raises(ValueError, match="path_in_image is True but learner.model.path_channel"):
        apply_overrides(RunConfig(), {"sim": {"state": {"path_in_image": True}}})
    both = apply_overrides(
        RunConfig(),
        {"sim": {"state": {"path_in_image": True}}, "learner": {"model": {"path_channel": True}}},
    )
    assert both.sim.state.path_in_image and both.learner.model.path_channel


@pytest.mark.parametrize(
    "flag, message",
    [
        ("schedule.weights_every_updates=0", "schedule.weights_every_updates must be >= 1, got 0"),
        ("schedule.epoch_env_steps=0", "schedule.epoch_env_steps must be >= 1"),
        ("schedule.sac_env_steps=-5", "schedule.sac_env_steps must be >= 1, got -5"),
        ("schedule.train_homes=[]", "schedule.train_homes must name at least one home"),
        ("actors.steps_per_rollout=0", "actors.steps_per_rollout must be in [1, 4096]"),
        ("actors.window=0", "actors.window must be in [1, 1024]"),
        (
            "actors.keep_goal=always",
            "actors.keep_goal must be one of never, reached, preferred, got 'always'",
        ),
        (
            "learner.sac.merge_held_goal=true",
            "learner.sac.merge_held_goal needs actors.keep_goal: reached (got 'never')",
        ),
        (
            "actors.recheck_decisions=5",
            "actors.recheck_decisions needs actors.keep_goal: reached (got 'never')",
        ),
        (
            ["actors.keep_goal=reached", "actors.recheck_decisions=0"],
            "actors.recheck_decisions must be >= 1, got 0",
        ),
        ("actors.count=100000", "actors.count must be in [0, 4096]"),
        ("actors.count=true", "expected int, got True"),
        ("learner.replay_capacity=-1", "learner.replay_capacity must be in"),
        ("learner.sac.tau=.nan", "sac.tau must be in"),
        ("learner.bc.lr=0", "bc.lr must be in"),
        ("transport.lease_ms=-1", "transport.lease_ms must be in [100, 3600000]"),
        ("learner_loop.queue_capacity=0", "learner_loop.queue_capacity must be in"),
        ("actors.window=100", "actors.count x actors.window = 100 rollouts may be in flight"),
        ("run_name=a/b", "run name 'a/b' must be"),
    ],
)
def test_every_bad_value_is_refused_naming_the_field(flag, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        load_run_config(None, flag if isinstance(flag, list) else [flag])


def test_a_bad_value_in_a_file_names_the_file_and_the_field(tmp_path):
    path = tmp_path / "run.yaml"
    path.write_text("actors:\n  window: 0\n")
    with pytest.raises(
        ConfigError, match=r"run.yaml: actors: actors.window must be in \[1, 1024\], got 0"
    ):
        load_run_config(path)


def test_one_seed_sets_the_run_and_its_learner_unless_the_learner_names_its_own():
    config = load_run_config(None, ["seed=7"])
    assert config.learner.seed is None and seeded_learner(config).seed == 7
    own = load_run_config(None, ["seed=7", "learner.seed=3"])
    assert seeded_learner(own).seed == 3


def test_filling_the_tour_columns_and_reading_them_go_together():
    with pytest.raises(ValueError, match="tour_features is False but learner.model.tour_features"):
        apply_overrides(RunConfig(), {"learner": {"model": {"tour_features": True}}})
    both = apply_overrides(
        RunConfig(),
        {"sim": {"state": {"tour_features": True}}, "learner": {"model": {"tour_features": True}}},
    )
    assert both.sim.state.tour_features and both.learner.model.tour_features


def test_merged_held_goals_take_actors_that_hold_and_one_step_targets():
    held = load_run_config(None, ["actors.keep_goal=reached", "learner.sac.merge_held_goal=true"])
    assert held.learner.sac.merge_held_goal and held.actors.keep_goal == "reached"
    with pytest.raises(ConfigError, match=re.escape("it takes n_step 1, got 3")):
        load_run_config(
            None,
            [
                "actors.keep_goal=reached",
                "learner.sac.merge_held_goal=true",
                "learner.sac.n_step=3",
            ],
        )
