"""A seeded procedural generator of homes: rooms by binary space partition, corridors, doors, furniture.

Every split line gets one door, so the two halves (each connected by induction) are connected:
every room is reachable. Furniture that would cut a room off from the start is dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from l2e.sim.floorplan import FloorPlan, PlanBuilder, box, legs
from l2e.sim.houseexpo import budget_for_area_s
from l2e.sim.raster import drivable_component, rasterize


@dataclass(frozen=True)
class GeneratorConfig:
    """Size and clutter of generated homes."""

    width_m: tuple[float, float] = (7.0, 14.0)
    """range the home's width is drawn from"""
    height_m: tuple[float, float] = (6.0, 11.0)
    max_room_area_m2: float = 26.0
    """rooms larger than this are split again"""
    min_room_side_m: float = 2.6
    corridor_probability: float = 0.3
    """chance that a split carves a corridor between the halves"""
    door_width_m: float = 0.9
    furniture_per_room: tuple[int, int] = (1, 4)
    """range of furniture pieces tried per room (0, 0 gives an empty home)"""
    unfurnished_probability: float = 0.0
    """chance that a home gets no furniture at all, like the (unfurnished) HouseExpo plans; drawn
    from its own stream of the seed, so a seed's walls and furniture stay what they were"""
    drivable_radius_m: float = 0.22

    def __post_init__(self) -> None:
        if not 0.0 <= self.unfurnished_probability <= 1.0:
            raise ValueError(
                "generator.unfurnished_probability must be in [0, 1], "
                f"got {self.unfurnished_probability}"
            )


@dataclass
class _Split:
    vertical: bool
    coord: float
    lo: float
    hi: float


def generate_home(seed: int, config: GeneratorConfig | None = None) -> FloorPlan:
    """A deterministic home for `seed`."""
    config = config or GeneratorConfig()
    rng = np.random.default_rng(seed)
    width = round(float(rng.uniform(*config.width_m)), 2)
    height = round(float(rng.uniform(*config.height_m)), 2)
    rooms: list[tuple[float, float, float, float]] = []
    splits: list[_Split] = []
    _partition((0.0, 0.0, width, height), config, rng, rooms, splits)

    builder = PlanBuilder().outer(width, height)
    for split in splits:
        junctions = [s.coord for s in splits if s.vertical != split.vertical and s is not split]
        junctions = [c for c in junctions if split.lo < c < split.hi]
        door = _door_offset(split, junctions, config.door_width_m, rng)
        x0, y0, x1, y1 = (
            (split.coord, split.lo, split.coord, split.hi)
            if split.vertical
            else (split.lo, split.coord, split.hi, split.coord)
        )
        builder.wall(x0, y0, x1, y1, (door, config.door_width_m))
    for room in rooms:
        builder.room(*room)
    start_room = rooms[int(rng.integers(len(rooms)))]
    start = ((start_room[0] + start_room[2]) / 2, (start_room[1] + start_room[3]) / 2, 0.0)
    name = f"generated_{seed}"
    empty = builder.build(name, 0.0, (start,))
    if not _draws_unfurnished(seed, config):
        _furnish(builder, rooms, empty, config, rng)
    plan = builder.build(name, 0.0, (start,))
    free_m2 = width * height * 0.85
    return FloorPlan(**{**plan.__dict__, "time_budget_s": float(np.clip(1.5 * free_m2, 60, 300))})


def _draws_unfurnished(seed: int, config: GeneratorConfig) -> bool:
    """Whether `seed` draws an empty home (a stream apart from the layout's, see the config)."""
    return bool(np.random.default_rng([seed, 1]).random() < config.unfurnished_probability)


def _partition(rect, config, rng, rooms, splits) -> None:
    x0, y0, x1, y1 = rect
    w, h = x1 - x0, y1 - y0
    vertical = w >= h
    side = w if vertical else h
    if w * h <= config.max_room_area_m2 or side < 2 * config.min_room_side_m:
        rooms.append(rect)
        return
    low = x0 if vertical else y0
    cut = low + side * float(rng.uniform(0.35, 0.65))
    corridor = (
        side >= 2 * config.min_room_side_m + 1.4 and rng.random() < config.corridor_probability
    )
    parts = [(low, cut), (cut, low + side)]
    if corridor:
        half = float(rng.uniform(0.6, 0.8))
        parts = [(low, cut - half), (cut - half, cut + half), (cut + half, low + side)]
    for _, wall_at in parts[:-1]:  # a wall between each part and the next
        splits.append(
            _Split(vertical, round(wall_at, 2), y0 if vertical else x0, y1 if vertical else x1)
        )
    for k, (a, b) in enumerate(parts):
        child = (a, y0, b, y1) if vertical else (x0, a, x1, b)
        if corridor and k == 1:
            rooms.append(child)
        else:
            _partition(child, config, rng, rooms, splits)


def _door_offset(split: _Split, junctions: list[float], door_m: float, rng) -> float:
    """A door centre along the split, away from walls that meet it."""
    edges = sorted([split.lo, *junctions, split.hi])
    spans = [(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True) if b - a >= door_m + 0.4]
    a, b = spans[int(rng.integers(len(spans)))] if spans else (edges[0], edges[-1])
    centre = float(
        rng.uniform(a + door_m / 2 + 0.2, max(a + door_m / 2 + 0.2, b - door_m / 2 - 0.2))
    )
    return round(centre - split.lo, 2)


def _furnish(builder: PlanBuilder, rooms, empty: FloorPlan, config, rng) -> None:
    """Place furniture at random, keeping each piece only if every room stays reachable."""
    doorways = np.array([((a[0] + b[0]) / 2, (a[1] + b[1]) / 2) for a, b in empty.doorways])
    for x0, y0, x1, y1 in rooms:
        for _ in range(
            int(rng.integers(config.furniture_per_room[0], config.furniture_per_room[1] + 1))
        ):
            piece = _random_piece(x0, y0, x1, y1, rng)
            if piece is None:
                continue
            centre = np.mean([p for polygon in piece for p in polygon], axis=0)
            if len(doorways) and np.min(np.linalg.norm(doorways - centre, axis=1)) < 1.3:
                continue
            if np.linalg.norm(centre - np.array(empty.start_poses[0][:2])) < 1.2:
                continue
            builder.add(*piece)
            if not all_rooms_reachable(builder.build("check", 0.0, empty.start_poses), config):
                del builder.furniture[-len(piece) :]


def _random_piece(x0, y0, x1, y1, rng):
    kind = rng.choice(["solid", "table", "chair"], p=[0.5, 0.3, 0.2])
    w, h = (
        (rng.uniform(0.6, 2.0), rng.uniform(0.4, 0.9))
        if kind == "solid"
        else (rng.uniform(0.8, 1.6), rng.uniform(0.6, 0.9))
        if kind == "table"
        else (0.42, 0.42)
    )
    if rng.random() < 0.5:
        w, h = h, w
    if x1 - x0 < w + 0.3 or y1 - y0 < h + 0.3:
        return None
    cx = rng.uniform(x0 + w / 2 + 0.1, x1 - w / 2 - 0.1)
    cy = rng.uniform(y0 + h / 2 + 0.1, y1 - h / 2 - 0.1)
    return (box(cx, cy, w, h),) if kind == "solid" else legs(cx, cy, w, h)


def all_rooms_reachable(plan: FloorPlan, config: GeneratorConfig | None = None) -> bool:
    """True when the robot's drivable area from the start touches every room."""
    config = config or GeneratorConfig()
    raster = rasterize(plan, 0.05, config.drivable_radius_m)
    drivable = drivable_component(raster, config.drivable_radius_m)
    for xmin, ymin, xmax, ymax in plan.rooms:
        i0, j0 = raster.xy_to_ij(xmin, ymin)
        i1, j1 = raster.xy_to_ij(xmax, ymax)
        if not drivable[i0 : i1 + 1, j0 : j1 + 1].any():
            return False
    return True


LARGE_HOME_CONFIG = GeneratorConfig(
    width_m=(14.0, 24.0), height_m=(11.0, 19.0), max_room_area_m2=30.0, corridor_probability=0.6
)
"""Homes where a plan must reason about the whole home: 150-400 m2 in 12 to 25 rooms and
corridors (a corridor counts as a room), with dead ends and the generator's furniture"""
LARGE_SUITE_SIZE = 20
LARGE_AREA_M2 = (150.0, 400.0)
"""the reachable free area a member of the suite must have"""
LARGE_MIN_ROOMS = 8
LARGE_SUITE_SEEDS = tuple(range(LARGE_SUITE_SIZE))
"""the generator seeds of the suite: the first seeds from 0 up that pass `suite_member_ok` (its
test checks every one), fixed here so that a suite member costs one generation"""
LARGE_TRAIN_SEED_MIN = 1_000_000
"""training draws large homes from seeds at or above this; the suite's are far below it"""


def large_home(index: int) -> FloorPlan:
    """Member `index` (0 .. LARGE_SUITE_SIZE - 1) of the fixed evaluation suite of large homes
    (`--homes large`): the index-th generator seed, from 0 up, whose home has LARGE_AREA_M2 of
    reachable free space and LARGE_MIN_ROOMS rooms, named `large_<index>`."""
    if not 0 <= index < LARGE_SUITE_SIZE:
        raise ValueError(f"large home index must be in 0..{LARGE_SUITE_SIZE - 1}, got {index}")
    return _with_area_budget(
        generate_home(LARGE_SUITE_SEEDS[index], LARGE_HOME_CONFIG), f"large_{index}"
    )


def large_training_home(seed: int) -> FloorPlan:
    """A large home for training, from a seed at or above LARGE_TRAIN_SEED_MIN (never the suite's)."""
    if seed < LARGE_TRAIN_SEED_MIN:
        raise ValueError(
            f"large training seeds start at {LARGE_TRAIN_SEED_MIN} (lower ones hold the "
            f"evaluation suite), got {seed}"
        )
    return _with_area_budget(generate_home(seed, LARGE_HOME_CONFIG), f"large_seed_{seed}")


def suite_member_ok(plan: FloorPlan) -> bool:
    """Whether a generated home qualifies for the large suite (area and room count)."""
    area_m2 = rasterize(plan, 0.05, LARGE_HOME_CONFIG.drivable_radius_m).reachable_free_m2
    return LARGE_AREA_M2[0] <= area_m2 <= LARGE_AREA_M2[1] and len(plan.rooms) >= LARGE_MIN_ROOMS


def _with_area_budget(plan: FloorPlan, name: str) -> FloorPlan:
    """The floor plans' budget rule (`houseexpo.budget_for_area_s` of the reachable free area)."""
    area_m2 = rasterize(plan, 0.05, LARGE_HOME_CONFIG.drivable_radius_m).reachable_free_m2
    return FloorPlan(**{**plan.__dict__, "name": name, "time_budget_s": budget_for_area_s(area_m2)})
