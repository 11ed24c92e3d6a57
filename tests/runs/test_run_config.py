from pathlib import Path

import pytest

from l2e.common.config import apply_overrides
from l2e.runs.run_config import (
    RunConfig,
    default_config_path,
    load_run_config,
    pins_no_port,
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
