from dataclasses import dataclass, field

import pytest

from l2e.common.config import ConfigError, apply_overrides, load_config, parse_sets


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


def test_a_base_chain_merges_sections_and_replaces_lists(tmp_path):
    (tmp_path / "root.yaml").write_text(
        "steps: 5\ninner: {rate_hz: 2, name: root}\nhomes: [a, b]\n"
    )
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "mid.yaml").write_text("base: ../root.yaml\ninner: {name: mid}\n")
    (tmp_path / "leaf.yaml").write_text("base: sub/mid.yaml\nhomes: [c]\n")
    config = load_config(Outer(), tmp_path / "leaf.yaml")
    assert config == Outer(inner=Inner(rate_hz=2.0, name="mid"), steps=5, homes=("c",))


def test_a_circle_of_bases_or_a_missing_base_is_named(tmp_path):
    (tmp_path / "a.yaml").write_text("base: b.yaml\n")
    (tmp_path / "b.yaml").write_text("base: a.yaml\n")
    with pytest.raises(ConfigError, match="a circle of base configs"):
        load_config(Outer(), tmp_path / "a.yaml")
    (tmp_path / "c.yaml").write_text("base: nowhere.yaml\n")
    with pytest.raises(ConfigError, match="c.yaml: config file not found: .*nowhere.yaml"):
        load_config(Outer(), tmp_path / "c.yaml")


def test_set_flags_apply_after_the_file_with_yaml_values(tmp_path):
    (tmp_path / "run.yaml").write_text("steps: 5\n")
    config = load_config(
        Outer(), tmp_path / "run.yaml", ["inner.rate_hz=0.5", "homes=[x, y]", "steps=9"]
    )
    assert config == Outer(inner=Inner(rate_hz=0.5), steps=9, homes=("x", "y"))
    assert parse_sets(["a.b=1", "a.c=true", "d=null"]) == {"a": {"b": 1, "c": True}, "d": None}


@pytest.mark.parametrize(
    "flag, message",
    [
        ("steps", "expected section.key=value"),
        ("=3", "expected section.key=value"),
        ("inner..rate_hz=1", "expected section.key=value"),
        ("inner.rate_h=1", "--set: unknown config key 'inner.rate_h'; did you mean 'rate_hz'"),
        ("steps=true", "--set: steps: expected int, got True"),
    ],
)
def test_a_bad_set_flag_is_named(flag, message):
    with pytest.raises(ConfigError, match=message.replace("[", r"\[")):
        load_config(Outer(), None, [flag])
