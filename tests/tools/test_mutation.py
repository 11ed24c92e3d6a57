"""tools/mutation.py's numba-cache pruning: a mutant's module and every module importing it are
compiled afresh, the rest is reused."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tools"))

import mutation  # noqa: E402


def test_the_mutated_module_and_its_importers_leave_the_numba_cache(tmp_path):
    explore, sim = tmp_path / "explore_0a1b", tmp_path / "sim_2c3d"
    names = {
        explore: ["viewpoints.find_viewpoint-84.py311.nbi", "frontiers._wavefront-85.py311.nbi",
                  "grid._navigable-215.py311.nbi", "navigation._dijkstra-107.py311.1.nbc"],
        sim: ["raycast._cast-40.py311.nbi"],
    }  # fmt: skip
    for folder, files in names.items():
        folder.mkdir()
        for name in files:
            (folder / name).write_text("")
    mutation.forget_importers(tmp_path, "l2e/explore/viewpoints.py")
    left = sorted(p.name for p in tmp_path.rglob("*") if p.is_file())
    # frontiers imports viewpoints; grid, navigation and the sensor do not
    assert left == sorted(["grid._navigable-215.py311.nbi", "navigation._dijkstra-107.py311.1.nbc",
                           "raycast._cast-40.py311.nbi"])  # fmt: skip
