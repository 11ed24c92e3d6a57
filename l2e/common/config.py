"""Frozen dataclass configs with YAML overrides; an unknown key suggests the nearest name."""

from __future__ import annotations

import dataclasses
import difflib
import os
import types
import typing
from pathlib import Path
from typing import Any, TypeVar

import yaml

T = TypeVar("T")


class ConfigError(ValueError):
    """A user mistake in a config file or an override: the message says what and where."""


def private_dir(path: Path) -> Path:
    """A run folder only its owner can enter (0700): configs, logs and checkpoints live there."""
    path.mkdir(parents=True, exist_ok=True)
    os.chmod(path, 0o700)
    return path


def write_private(path: Path, text: str) -> Path:
    """Write a file only its owner can read (0600), whatever the umask."""
    descriptor = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(descriptor, "w") as handle:
        handle.write(text)
    os.chmod(path, 0o600)
    return path


def apply_overrides(config: T, overrides: dict[str, Any] | None, where: str = "") -> T:
    """Return a copy of the dataclass `config` with `overrides` applied, recursing into sections.

    Raises ConfigError naming the bad key (with the nearest valid name) or the bad value.
    """
    if not overrides:
        return config
    if not isinstance(overrides, dict):
        raise ConfigError(f"{where or 'config'}: expected a mapping, got {overrides!r}")
    fields = {f.name: f for f in dataclasses.fields(config)}
    hints = typing.get_type_hints(type(config))
    changes = {}
    for key, value in overrides.items():
        path = f"{where}.{key}" if where else str(key)
        if key not in fields:
            close = difflib.get_close_matches(str(key), fields, n=1)
            hint = (
                f"; did you mean '{close[0]}'?" if close else f"; valid keys: {', '.join(fields)}"
            )
            raise ConfigError(f"unknown config key '{path}'{hint}")
        current = getattr(config, key)
        if dataclasses.is_dataclass(current):
            changes[key] = apply_overrides(current, value, path)
        else:
            changes[key] = _coerce(value, hints[key], path)
    try:
        return dataclasses.replace(config, **changes)
    except ValueError as error:  # a constructor's range check: say where it was set
        raise ConfigError(f"{where}: {error}" if where else str(error)) from None


def check_ranges(config: Any, section: str, **ranges: tuple[float, float]) -> None:
    """Raise ValueError naming the first field of `config` outside its [low, high] range (and
    nan, which is outside every range): `check_ranges(self, "actors", window=(1, 64))`."""
    for name, (low, high) in ranges.items():
        value = getattr(config, name)
        if not low <= value <= high:  # False for nan
            bound = f">= {low:g}" if high == float("inf") else f"in [{low:g}, {high:g}]"
            raise ValueError(f"{section}.{name} must be {bound}, got {value!r}")


INF = float("inf")


def _coerce(value: Any, hint: Any, path: str) -> Any:
    """Check a YAML scalar against the field's type; ints are accepted where floats are expected."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        options = typing.get_args(hint)
        if value is None and type(None) in options:
            return None
        for option in options:
            if option is type(None):
                continue
            try:
                return _coerce(value, option, path)
            except ConfigError:
                continue
        raise ConfigError(f"{path}: {value!r} does not match {hint}")
    if origin in (tuple, list):
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{path}: expected a list, got {value!r}")
        args = typing.get_args(hint)
        item = args[0] if args else Any
        return tuple(_coerce(v, item, path) for v in value)
    if hint is Any:
        return value
    if hint is float and isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    if hint in (int, float) and isinstance(value, bool):  # YAML's true is an int to Python
        raise ConfigError(f"{path}: expected {hint.__name__}, got {value!r}")
    if hint is bool and not isinstance(value, bool):
        raise ConfigError(f"{path}: expected true or false, got {value!r}")
    if isinstance(hint, type) and not isinstance(value, hint):
        raise ConfigError(f"{path}: expected {hint.__name__}, got {value!r}")
    return value


BASE_KEY = "base"
"""a config file's `base:` names the file it varies (a path relative to it): an experiment is a
short delta over the run it changes"""


def load_yaml(path: str | Path, _seen: tuple[Path, ...] = ()) -> dict[str, Any]:
    """Read a YAML mapping, merged over its `base:` chain; a missing or malformed file (or a
    circle of bases) is a ConfigError naming it."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"config file not found: {path}")
    if path.resolve() in _seen:
        chain = " -> ".join(str(p) for p in (*_seen, path.resolve()))
        raise ConfigError(f"{path}: a circle of base configs ({chain})")
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as error:
        raise ConfigError(f"{path}: not valid YAML: {error}") from error
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
    base = data.pop(BASE_KEY, None)
    if base is None:
        return data
    if not isinstance(base, str) or not base:
        raise ConfigError(f"{path}: base must be a file path, got {base!r}")
    return merge(load_yaml(path.parent / base, (*_seen, path.resolve())), data)


def merge(base: dict[str, Any], delta: dict[str, Any]) -> dict[str, Any]:
    """`delta` over `base`: mappings merge key by key, anything else (lists included) replaces."""
    out = dict(base)
    for key, value in delta.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merge(out[key], value)
        else:
            out[key] = value
    return out


def parse_sets(items: list[str] | tuple[str, ...]) -> dict[str, Any]:
    """`--set section.key=value` flags as one nested mapping; values are YAML (`3`, `true`,
    `[a, b]`, `null`), so they are checked like a file's."""
    out: dict[str, Any] = {}
    for item in items:
        key, equals, text = item.partition("=")
        if not equals or not key or any(not part for part in key.split(".")):
            raise ConfigError(f"--set {item!r}: expected section.key=value")
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError:
            raise ConfigError(f"--set {item!r}: the value is not valid YAML") from None
        nested: dict[str, Any] = {}
        cursor = nested
        *sections, last = key.split(".")
        for section in sections:
            cursor = cursor.setdefault(section, {})
        cursor[last] = value
        out = merge(out, nested)
    return out


def load_config(default: T, path: str | Path | None, sets: list[str] | tuple[str, ...] = ()) -> T:
    """The `default` dataclass with the overrides of the YAML file at `path` (if any, with its
    bases), then the `--set` flags."""
    config = default
    if path is not None:
        try:
            config = apply_overrides(config, load_yaml(path))
        except ConfigError as error:
            message = str(error)
            where = message if message.startswith(str(path)) else f"{path}: {message}"
            raise ConfigError(where) from None
    if sets:
        try:
            config = apply_overrides(config, parse_sets(sets))
        except ConfigError as error:
            raise ConfigError(f"--set: {error}") from None
    return config


def to_dict(config: Any) -> dict[str, Any]:
    """A plain dict (tuples as lists) for saving the resolved config beside a run."""
    return yaml.safe_load(yaml.safe_dump(_plain(dataclasses.asdict(config))))


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value
