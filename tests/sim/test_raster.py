"""Rasterized plans: free area, reachable space, start poses with clearance."""

import numpy as np

from l2e.sim.floorplan import PlanBuilder
from l2e.sim.raster import drivable_component, rasterize, sample_start_pose
from tests.conftest import two_room_plan


def test_a_rectangle_has_its_area_free_and_all_of_it_reachable():
    plan = PlanBuilder().outer(4.0, 3.0).build("rect", 60.0, ((1.0, 1.0, 0.0),))
    raster = rasterize(plan)
    inside_m2 = (4.0 - 0.05) * (3.0 - 0.05)  # within the 5 cm walls
    assert 0.9 * inside_m2 < raster.reachable_free_m2 <= inside_m2
    assert (raster.free & raster.obstacle).sum() == 0


def test_a_closed_room_is_not_reachable_from_the_rest():
    # two rooms with no door: only the larger drivable part counts for start poses
    plan = (
        PlanBuilder()
        .outer(6.0, 3.0)
        .wall(2.0, 0.0, 2.0, 3.0)
        .build("shut", 60.0, ((4.0, 1.5, 0.0),))
    )
    raster = rasterize(plan)
    component = drivable_component(raster, 0.22)
    i, j = raster.xy_to_ij(4.0, 1.5)
    assert component[i, j] and not component[raster.xy_to_ij(1.0, 1.5)]


def test_start_poses_keep_their_clearance_and_repeat_per_seed():
    raster = rasterize(two_room_plan())
    poses = [sample_start_pose(raster, np.random.default_rng(seed)) for seed in range(20)]
    assert poses == [sample_start_pose(raster, np.random.default_rng(seed)) for seed in range(20)]
    for x, y, heading in poses:
        assert raster.clearance_m[raster.xy_to_ij(x, y)] >= 0.35 and -np.pi <= heading <= np.pi
    assert len(set(poses)) > 10
