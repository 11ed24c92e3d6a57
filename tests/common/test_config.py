from dataclasses import dataclass, field
from pathlib import Path

import pytest

from l2e.common.config import ConfigError, apply_overrides, load_config


@dataclass(frozen=True)
class Inner:
    rate_hz: float = 10.0
    name: str = "a"


@dataclass(frozen=True)
class Outer:
    inner: Inner = field(default_factory=Inner)
    steps: int = 3
    homes: tuple[str, ...] = ("x",)


def test_overrides_apply_and_coerce():
    config = apply_overrides(Outer(), {"inner": {"rate_hz": 5}, "steps": 7, "homes": ["a", "b"]})
    assert config.inner.rate_hz == 5.0 and isinstance(config.inner.rate_hz, float)
    assert config.steps == 7 and config.homes == ("a", "b")


def test_unknown_key_suggests_the_nearest_name():
    with pytest.raises(
        ConfigError, match=r"unknown config key 'inner.rate_h'; did you mean 'rate_hz'"
    ):
        apply_overrides(Outer(), {"inner": {"rate_h": 1}})


def test_wrong_type_names_the_key():
    with pytest.raises(ConfigError, match="steps: expected int"):
        apply_overrides(Outer(), {"steps": "many"})


def test_load_config_names_the_file(tmp_path):
    path = tmp_path / "run.yaml"
    path.write_text("stepz: 3\n")
    with pytest.raises(ConfigError, match="run.yaml.*did you mean 'steps'"):
        load_config(Outer(), path)
    with pytest.raises(ConfigError, match="not found"):
        load_config(Outer(), tmp_path / "missing.yaml")


@pytest.mark.parametrize(
    "path",
    sorted(Path(__file__).parents[2].joinpath("deploy").glob("*.yaml"))
    + sorted(Path(__file__).parents[2].joinpath("deploy").glob("experiments/*.yaml")),
    ids=lambda p: p.name,
)
def test_every_deploy_config_loads(path):
    from l2e.runs.run_config import RunConfig

    config = load_config(RunConfig(), str(path))
    assert config.run_name and config.transport.listen is not None


def test_drawing_the_path_and_reading_it_go_together():
    from l2e.runs.run_config import RunConfig

    with pytest.raises(ValueError, match="path_in_image is True but learner.model.path_channel"):
        apply_overrides(RunConfig(), {"sim": {"state": {"path_in_image": True}}})
    both = apply_overrides(
        RunConfig(),
        {"sim": {"state": {"path_in_image": True}}, "learner": {"model": {"path_channel": True}}},
    )
    assert both.sim.state.path_in_image and both.learner.model.path_channel
