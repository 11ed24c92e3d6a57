"""Rasterized plans: free area, reachable space, start poses with clearance, the explorable area."""

import numpy as np

from l2e.sim.floorplan import PlanBuilder, box
from l2e.sim.raster import drivable_component, explorable_free, rasterize, sample_start_pose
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


def test_explorable_area_is_what_the_sensor_sees_from_drivable_positions():
    # a room 6 m long: with a 4 m sensor everything is seen, since the robot drives anywhere;
    # a shut room beyond a wall is not, and nor is a nook too narrow to drive into and behind a
    # bend, where no ray from a drivable position reaches
    plan = (
        PlanBuilder()
        .outer(6.0, 3.0)
        .wall(4.0, 0.0, 4.0, 3.0)
        .build("shut", 60.0, ((1.0, 1.5, 0.0),))
    )
    raster = rasterize(plan)
    seen = explorable_free(raster, 0.22, 4.0)
    left = raster.free.copy()
    left[:, raster.xy_to_ij(4.0, 0.0)[1] :] = False
    assert seen.sum() == (left & raster.reachable_free).sum()
    assert not seen[raster.xy_to_ij(5.0, 1.5)]  # the shut room
    short = explorable_free(raster, 0.22, 0.1)
    assert short.sum() < seen.sum()  # a short sensor leaves the cells along the walls unseen...
    assert not short[raster.xy_to_ij(0.05, 1.5)]
    assert short[raster.xy_to_ij(1.0, 1.5)]  # ...but not where the robot drives


def test_furniture_hides_what_lies_behind_it_from_every_drivable_position():
    # a shelf 3 m long, 0.4 m from the top wall, with a divider in the middle: two slots too
    # narrow to drive into, open at their outer ends. A 1 m sensor looking along a slot from
    # its open end does not reach its inner end, and from below the shelf is in the way
    b = PlanBuilder().outer(5.0, 4.0)
    b.add(box(2.5, 3.5, 3.0, 0.1), box(2.5, 3.75, 0.1, 0.45))
    raster = rasterize(b.build("slots", 60.0, ((1.0, 1.0, 0.0),)))
    seen = explorable_free(raster, 0.22, 1.0)
    pocket = raster.xy_to_ij(2.3, 3.75)
    assert raster.reachable_free[pocket]
    assert raster.free[pocket] and not seen[pocket]
    assert seen.sum() < raster.reachable_free.sum()
