"""Resolve what a user names as a home: a built-in name, a HouseExpo JSON file, `generated:SEED`,
a member of the large suite (`large:K`), or a folder of plans (`plans:FOLDER`, optionally one half
of it: `plans:FOLDER#train`). For training, `generated` and `large-train` draw a new home per episode.

A folder's halves are fixed by a hash of each file's name, not by its order or count, so a plan
stays on its side when plans are added: train on one half, judge generalization on the other.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from l2e.sim.floorplan import FloorPlan
from l2e.sim.homegen import (
    LARGE_SUITE_SIZE,
    LARGE_TRAIN_SEED_MIN,
    GeneratorConfig,
    generate_home,
    large_home,
    large_training_home,
)
from l2e.sim.homes import BUILTIN_HOMES, make_home
from l2e.sim.houseexpo import load_houseexpo

PLAN_PARTS = ("all", "train", "heldout")


def resolve_home(spec: str, generator: GeneratorConfig | None = None) -> FloorPlan:
    """`furnished_home_1`, `path/to/plan.json`, or `generated:7` (the generator with seed 7)."""
    if spec in BUILTIN_HOMES:
        return make_home(spec)
    if spec.startswith("generated:"):
        seed_text = spec.split(":", 1)[1]
        if not seed_text.lstrip("-").isdigit():
            raise ValueError(f"'{spec}': the generator seed must be an integer, got '{seed_text}'")
        return generate_home(int(seed_text), generator)
    for prefix, make in (("large:", large_home), ("large-seed:", large_training_home)):
        if spec.startswith(prefix):
            text = spec.removeprefix(prefix)
            if not text.isdigit():
                raise ValueError(f"'{spec}': expected an integer after '{prefix}', got '{text}'")
            try:
                return make(int(text))
            except ValueError as error:
                raise ValueError(f"'{spec}': {error}") from None
    if spec.startswith("plans:"):
        raise ValueError(f"'{spec}' names a folder of plans: draw one with draw_home()")
    if spec.endswith(".json") or Path(spec).exists():
        return load_houseexpo(spec)
    return make_home(spec)  # raises with the nearest built-in name


def draw_home(spec: str, rng: np.random.Generator) -> str:
    """A concrete home for one episode: `generated` gets a fresh seed, `plans:...` a random file."""
    if spec == "generated":
        return f"generated:{int(rng.integers(1 << 30))}"
    if spec == "large-train":
        return f"large-seed:{int(rng.integers(LARGE_TRAIN_SEED_MIN, 1 << 30))}"
    if spec.startswith("plans:"):
        files = plan_files(spec)
        return files[int(rng.integers(len(files)))]
    return spec


def check_home_spec(spec: str) -> None:
    """Raise a ValueError naming `spec` if no episode could be drawn from it."""
    if spec in ("generated", "large-train"):
        return
    if spec.startswith("plans:"):
        plan_files(spec)
        return
    resolve_home(spec)


def plan_files(spec: str) -> list[str]:
    """The sorted .json paths that `plans:FOLDER[#all|train|heldout]` (or a bare folder) names."""
    body = spec.removeprefix("plans:")
    folder, _, part = body.partition("#")
    part = part or "all"
    if part not in PLAN_PARTS:
        raise ValueError(f"'{spec}': the part after '#' must be one of {PLAN_PARTS}, got '{part}'")
    if not Path(folder).is_dir():
        raise ValueError(f"'{spec}': '{folder}' is not a folder")
    files = sorted(str(p) for p in Path(folder).glob("*.json"))
    if part != "all":
        files = [f for f in files if plan_half(Path(f).stem) == part]
    if not files:
        raise ValueError(f"'{spec}': no .json floor plans in this folder or part")
    return files


def plan_half(name: str) -> str:
    """`train` or `heldout`, from a hash of the plan's name: stable as the folder grows."""
    return "train" if hashlib.sha256(name.encode()).digest()[0] % 2 == 0 else "heldout"


LARGE_SUITE = tuple(f"large:{k}" for k in range(LARGE_SUITE_SIZE))
"""`--homes large`: the evaluation suite of large homes"""
