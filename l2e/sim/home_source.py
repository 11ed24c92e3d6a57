"""Resolve what a user names as a home: a built-in name, a HouseExpo JSON file, or `generated:SEED`."""

from __future__ import annotations

from pathlib import Path

from l2e.sim.floorplan import FloorPlan
from l2e.sim.homegen import GeneratorConfig, generate_home
from l2e.sim.homes import BUILTIN_HOMES, make_home
from l2e.sim.houseexpo import load_houseexpo


def resolve_home(spec: str, generator: GeneratorConfig | None = None) -> FloorPlan:
    """`furnished_home_1`, `path/to/plan.json`, or `generated:7` (the generator with seed 7)."""
    if spec in BUILTIN_HOMES:
        return make_home(spec)
    if spec.startswith("generated:"):
        seed_text = spec.split(":", 1)[1]
        if not seed_text.lstrip("-").isdigit():
            raise ValueError(f"'{spec}': the generator seed must be an integer, got '{seed_text}'")
        return generate_home(int(seed_text), generator)
    if spec.endswith(".json") or Path(spec).exists():
        return load_houseexpo(spec)
    return make_home(spec)  # raises with the nearest built-in name
