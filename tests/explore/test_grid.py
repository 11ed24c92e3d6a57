import math

import numpy as np

from l2e.explore.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid


def test_beam_marks_free_cells_and_the_hit_cell():
    grid = OccupancyGrid((0, 0, 1.0, 0.5), cell_size_m=0.1, inflation_radius_m=0.0)
    # robot at (0.05, 0.25) facing +x; one beam hits at 0.6 m -> the cell at x in [0.6, 0.7)
    grid.update((0.05, 0.25, 0.0), [0.6], [True], [0.0], max_range_m=2.0)
    row = grid.data[2]
    assert list(row[:6]) == [FREE] * 6
    assert row[6] == OCCUPIED
    assert list(row[7:]) == [UNKNOWN] * 3
    assert (grid.data[[0, 1, 3, 4]] == UNKNOWN).all()
    assert math.isclose(grid.explored_m2, 7 * 0.01)


def test_beam_without_hit_clears_to_max_range_and_free_never_erases_occupied():
    grid = OccupancyGrid((0, 0, 1.0, 0.1), cell_size_m=0.1, inflation_radius_m=0.0)
    grid.update((0.05, 0.05, 0.0), [0.3], [True], [0.0], max_range_m=0.5)
    grid.update((0.05, 0.05, 0.0), [0.5], [False], [0.0], max_range_m=0.5)
    assert grid.data[0, 3] == OCCUPIED
    assert list(grid.data[0, :3]) == [FREE] * 3
    assert grid.data[0, 4] == FREE and grid.data[0, 6] == UNKNOWN


def test_inflation_blocks_cells_near_obstacles():
    grid = OccupancyGrid((0, 0, 1.0, 1.0), cell_size_m=0.1, inflation_radius_m=0.15)
    grid.update((0.05, 0.55, 0.0), [0.45], [True], [0.0], max_range_m=1.0)
    i, j = 5, 5
    assert grid.data[i, j] == OCCUPIED
    assert grid.blocked[i, j] and grid.blocked[i + 1, j] and grid.blocked[i, j - 1]
    assert not grid.blocked[i, j - 2]
    assert grid.navigable()[i, 1] is np.False_  # next to unknown space


def test_navigable_needs_known_free_space_away_from_obstacles_and_unknown():
    grid = OccupancyGrid((0, 0, 1.0, 1.0), cell_size_m=0.1, inflation_radius_m=0.15)
    data = np.full((10, 10), FREE, dtype=np.int8)
    data[5, 9] = OCCUPIED
    data[0, 0] = UNKNOWN
    grid.set_cells(data)
    navigable = grid.navigable()
    assert navigable[5, 5] and not navigable[5, 8] and not navigable[4, 9]
    assert (
        not navigable[0, 0] and not navigable[3, 3] and navigable[4, 4]
    )  # three cells from unknown


def test_footprint_is_known_free():
    grid = OccupancyGrid((0, 0, 1.0, 1.0), cell_size_m=0.05)
    grid.mark_free_disk(0.5, 0.5, 0.17)
    assert np.isclose(grid.explored_m2, math.pi * 0.17**2, rtol=0.15)


def test_cells_the_robot_passed_keep_only_the_traversed_radius():
    """A 0.5 m doorway: the usual 0.25 m inflation closes it, but the robot drove through it, so
    the cells on its way keep 0.22 m and the way back stays open; nowhere else changes."""
    from l2e.explore.navigation import compute_distance_field

    grid = OccupancyGrid((0, 0, 3.0, 2.0), cell_size_m=0.05, inflation_radius_m=0.25)
    data = np.full(grid.shape, FREE, dtype=np.int8)
    data[:, 30] = OCCUPIED  # a wall at x = 1.5 m ...
    data[16:25, 30] = FREE  # ... with an opening between cell centres 0.5 m apart (i 15 and 25)
    grid.set_cells(data)
    grid.traversed_radius_m = 0.22
    left, right = (0.5, 1.0), (2.5, 1.0)
    assert not grid.navigable()[20, 30]
    field = compute_distance_field(grid, left, proximity_weight=2.0)
    assert not np.isfinite(field.distance_m[grid.xy_to_ij(*right)])
    for x in np.arange(0.5, 2.5, 0.025):  # the robot's centre crosses the doorway at y = 1.0 m
        grid.mark_traversed(x, 1.0)
    navigable = grid.navigable()
    assert navigable[20, 30] and grid.blocked[20, 30] != navigable[20, 30]
    assert not navigable[17, 30]  # 0.1 m from a jamb: too close even for the traversed radius
    assert not grid.blocked_at(np.array([[20, 30]]))[0] and grid.blocked_at(np.array([[22, 30]]))[0]
    field = compute_distance_field(grid, right, proximity_weight=2.0)
    assert np.isfinite(field.distance_m[grid.xy_to_ij(*left)])
    grid.traversed_radius_m = grid.inflation_radius_m  # the same radius: nothing relaxed
    assert not grid.navigable()[20, 30]
