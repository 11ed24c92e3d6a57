"""The HouseExpo loader: the shared plans, malformed files, the y flip."""

import json
from pathlib import Path

import pytest

from l2e.sim.houseexpo import FloorPlanError, load_houseexpo
from l2e.sim.raster import rasterize

FLOORPLANS = Path(__file__).resolve().parents[3] / "shared" / "maps" / "floorplans"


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
