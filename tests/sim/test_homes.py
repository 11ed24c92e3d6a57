import json
from pathlib import Path

import numpy as np
import pytest

from l2e.explore.grid import OccupancyGrid
from l2e.sim.homegen import GeneratorConfig, all_rooms_reachable, generate_home
from l2e.sim.homes import BUILTIN_HOMES, make_home
from l2e.sim.houseexpo import FloorPlanError, load_houseexpo
from l2e.sim.rangefinder import Rangefinder, SensorConfig
from l2e.sim.raster import rasterize, sample_start_pose
from l2e.sim.robot import RobotConfig
from l2e.sim.world import HomeWorld

FLOORPLANS = Path(__file__).resolve().parents[3] / "shared" / "maps" / "floorplans"
EXPECTED_M2 = {
    "empty_home_1": 45,
    "empty_home_2": 230,
    "furnished_home_1": 110,
    "furnished_home_2": 100,
    "furnished_home_3": 130,
}


@pytest.mark.parametrize("name", list(BUILTIN_HOMES))
def test_builtin_homes_match_the_papers_sizes(name):
    plan = make_home(name)
    free_m2 = rasterize(plan).reachable_free_m2
    assert abs(free_m2 - EXPECTED_M2[name]) / EXPECTED_M2[name] < 0.1
    assert all_rooms_reachable(plan)


def test_unknown_home_suggests_nearest():
    with pytest.raises(ValueError, match="did you mean 'furnished_home_1'"):
        make_home("furnished_home1")


@pytest.mark.skipif(not FLOORPLANS.is_dir(), reason="shared floor plans not present")
def test_loader_reads_all_shared_plans():
    files = sorted(FLOORPLANS.glob("*.json"))
    assert len(files) == 200
    for path in files:
        plan = load_houseexpo(path)
        raster = rasterize(plan)
        assert raster.reachable_free_m2 > 15, path.name
        assert 60 <= plan.time_budget_s <= 300


@pytest.mark.parametrize(
    "content, problem",
    [
        ("{not json", "not valid JSON"),
        ("[1, 2]", "expected a JSON object"),
        ('{"id": "x"}', "missing the 'verts'"),
        ('{"verts": [[0, 0], [1, 0]]}', "at least 3"),
        ('{"verts": [[0, 0], [1, "a"], [1, 1]]}', r"'verts'\[1\] is not a finite"),
        ('{"verts": [[0, 0], [0.1, 0], [0.1, 0.1]]}', "too small"),
        ('{"verts": [[0, 0], [5, 0], [5, 5]], "holes": 3}', "'holes' must be a list"),
    ],
)
def test_loader_rejects_malformed_files(tmp_path, content, problem):
    path = tmp_path / "bad_plan.json"
    path.write_text(content)
    with pytest.raises(FloorPlanError, match=f"bad_plan.json: .*{problem}"):
        load_houseexpo(path)


def test_loader_flips_y(tmp_path):
    path = tmp_path / "square.json"
    path.write_text(json.dumps({"id": "sq", "verts": [[0, 0], [4, 0], [4, 3], [0, 3]]}))
    plan = load_houseexpo(path)
    assert plan.bounds_m() == (0.0, -3.0, 4.0, 0.0)
    assert rasterize(plan).reachable_free_m2 == pytest.approx(12, rel=0.1)


def test_generator_is_deterministic_and_every_room_is_reachable():
    for seed in range(8):
        plan = generate_home(seed)
        assert plan == generate_home(seed)
        assert len(plan.rooms) >= 2
        assert all_rooms_reachable(plan), f"seed {seed}"
    assert generate_home(1) != generate_home(2)
    empty = generate_home(3, GeneratorConfig(furniture_per_room=(0, 0)))
    assert empty.furniture == ()


def test_unfurnished_homes_keep_their_seeds_layout():
    half = GeneratorConfig(unfurnished_probability=0.5)
    plans = {seed: generate_home(seed, half) for seed in range(12)}
    bare = [seed for seed, plan in plans.items() if plan.furniture == ()]
    assert 0 < len(bare) < 12, "about half the seeds should draw an empty home"
    for seed, plan in plans.items():
        furnished = generate_home(seed)
        assert furnished.furniture != ()
        assert (plan.walls, plan.rooms, plan.start_poses) == (
            furnished.walls,
            furnished.rooms,
            furnished.start_poses,
        )
        if seed not in bare:
            assert plan == furnished
    assert all(generate_home(s, GeneratorConfig(unfurnished_probability=1.0)).furniture == ()
               for s in range(4))  # fmt: skip
    with pytest.raises(ValueError, match="unfurnished_probability.*1.5"):
        GeneratorConfig(unfurnished_probability=1.5)


def _scripted_run(plan, seed, seconds=12.0):
    raster = rasterize(plan)
    pose = sample_start_pose(raster, np.random.default_rng(seed))
    world = HomeWorld(plan, RobotConfig(), pose)
    sensor = Rangefinder(SensorConfig())
    grid = OccupancyGrid(plan.bounds_m())
    explored, poses = [], []
    while world.time_s < seconds:
        world.robot.drive(0.3, 0.6 * np.sin(world.time_s))
        world.step(0.1)
        ranges, hit = sensor.scan(world.space, world.robot.pose)
        grid.update(world.robot.pose, ranges, hit, sensor.config.beam_angles_rad(), 4.0)
        explored.append(grid.explored_m2)
        poses.append(world.robot.pose)
    return explored, poses


def test_explored_area_never_decreases_and_same_seed_same_trajectory():
    plan = make_home("furnished_home_2")
    explored, poses = _scripted_run(plan, seed=4)
    assert explored[-1] > explored[0] > 0
    assert all(b >= a for a, b in zip(explored, explored[1:], strict=False))
    _, poses_again = _scripted_run(plan, seed=4)
    assert poses == poses_again
    _, other = _scripted_run(plan, seed=5)
    assert other != poses
