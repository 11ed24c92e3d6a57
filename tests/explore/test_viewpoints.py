"""Viewpoints: the BFS from a frontier's midpoint to a safe cell that sees it."""

import math
from dataclasses import FrozenInstanceError, asdict, replace

import numpy as np
import pytest
import torch

from l2e.explore.frontiers import find_frontiers
from l2e.explore.grid import FREE, OCCUPIED
from l2e.explore.viewpoints import (
    Viewpoint,
    ViewpointConfig,
    find_viewpoint,
    line_of_sight,
)
from tests.conftest import grid_from_ascii
from tests.explore.reference_wfd import random_grid, reference_viewpoint, sight


def test_viewpoint_keeps_clearance_distance_and_line_of_sight():
    # 0.1 m cells; inflation 0.2 m = 2 cells; viewpoint at least 0.3 m = 3 cells from the midpoint
    picture = """
        ???????????
        ...........
        ...........
        ...........
        ...........
        ...........
        ...........
        .....R.....
        ...........
        ...........
        ###########
    """
    grid, start = grid_from_ascii(picture, cell_size_m=0.1, inflation_radius_m=0.2)
    config = ViewpointConfig(
        min_frontier_cells=1, min_frontier_distance_m=0.3, max_search_radius_m=2.0
    )
    (frontier,) = find_frontiers(grid, start, config)
    vi, vj = frontier.viewpoint_ij
    mi, mj = frontier.midpoint_ij
    assert (vi - mi) ** 2 + (vj - mj) ** 2 >= 9  # distance from the frontier
    assert grid.navigable()[vi, vj]  # clearance from obstacles (and unknown space)
    assert vi >= 4  # two unknown-clearance cells below the frontier row, then navigable


@pytest.mark.parametrize(
    "a, b, clear",
    [
        ((0, 0), (0, 4), True),
        ((1, 0), (1, 4), False),
        ((0, 0), (2, 4), False),
        ((2, 0), (2, 4), True),
    ],
)
def test_line_of_sight(a, b, clear):
    grid, _ = grid_from_ascii(".....\n..#..\n.....")
    assert line_of_sight(grid.data, *a, *b) is clear


def test_viewpoint_search_skips_cells_without_line_of_sight():
    # the frontier (top left) is round a corner: the nearby cells below the wall cannot see it,
    # so the BFS goes on to the open cells at the right end of the top row
    picture = """
        ?.......
        #####...
        ........
        ...R....
    """
    grid, start = grid_from_ascii(picture, cell_size_m=0.1)
    config = ViewpointConfig(
        min_frontier_cells=1, min_frontier_distance_m=0.2, max_search_radius_m=1.0
    )
    (frontier,) = [f for f in find_frontiers(grid, start, config) if f.midpoint_ij == (0, 1)]
    vi, vj = frontier.viewpoint_ij
    assert line_of_sight(grid.data, vi, vj, 0, 1)
    assert vi == 0 and vj >= 3
    # below the wall, every cell far enough from the midpoint is blind to it: none is chosen
    assert not (vi >= 2 and vj <= 4)
    tight = ViewpointConfig(
        min_frontier_cells=1, min_frontier_distance_m=0.3, max_search_radius_m=0.3
    )
    (blind,) = [f for f in find_frontiers(grid, start, tight) if f.midpoint_ij == (0, 1)]
    # (0, 4), 3 cells away, is outside the search: 0.3 m / 0.1 m is 2.9999999999999996 cells in
    # floating point (a radius at an exact multiple of the cell size excludes its last ring)
    assert blind.viewpoint_ij is None


@pytest.mark.parametrize("seed", range(6))
def test_line_of_sight_equals_the_textbook_bresenham_both_ways(seed):
    rng = np.random.default_rng(seed)
    grid, _ = random_grid(rng, 25, 25)
    cells = rng.integers(0, 25, size=(400, 4))
    for i0, j0, i1, j1 in cells.tolist():
        assert line_of_sight(grid.data, i0, j0, i1, j1) is sight(grid.data, (i0, j0), (i1, j1))
    blocked = sum(not line_of_sight(grid.data, *c) for c in cells.tolist())
    assert 40 < blocked < 360  # both answers are common on these grids


def test_a_frontier_on_a_diagonal_ray_seen_through_a_door_gets_a_viewpoint_in_the_room():
    # a beam through the doorway left a thin diagonal line of free cells in unknown space: its
    # cells touch only at corners, so the 4-connected search from the ray's midpoint is stuck on
    # it; the diagonal search walks back through the door to a safe cell that looks up the ray
    picture = """
        ????????????????
        ?????????????.??
        ????????????.???
        ???????????.????
        ??????????.?????
        ?????????.??????
        #######..#######
        ................
        ................
        ................
        ................
        ................
        .......R........
        ................
    """
    grid, start = grid_from_ascii(picture, cell_size_m=0.1, inflation_radius_m=0.2)
    config = ViewpointConfig(
        min_frontier_cells=1, min_frontier_distance_m=0.3, max_search_radius_m=2.0
    )
    (frontier,) = find_frontiers(grid, start, replace(config, diagonal_fallback=False))
    assert frontier.midpoint_ij == (4, 10)  # on the ray, beyond the door
    assert frontier.viewpoint_ij is None  # without the fallback: the episode would end here
    (frontier,) = find_frontiers(grid, start, config)  # the default, with the fallback
    vi, vj = frontier.viewpoint_ij
    assert vi >= 7 and grid.navigable()[vi, vj]  # inside the room, clear of the wall
    assert line_of_sight(grid.data, vi, vj, *frontier.midpoint_ij)
    # the 4-connected search alone finds nothing from the midpoint
    seen = np.zeros(grid.data.shape, np.int32)
    queues = [np.empty(grid.data.size, np.int64) for _ in range(2)]
    navigable = grid.navigable()
    args = (grid.data, navigable, navigable, 4, 10, 3.0, 20.0, seen, 1, *queues)
    assert tuple(find_viewpoint(*args)) == (-1, -1)
    assert tuple(find_viewpoint(*args, True)) == (vi, vj)


@pytest.mark.parametrize("diagonal", [False, True])
@pytest.mark.parametrize("seed", range(6))
def test_find_viewpoint_equals_the_reference_bfs_with_one_seen_array_for_all_searches(
    seed, diagonal
):
    rng = np.random.default_rng(seed)
    grid, _ = random_grid(rng, 24, 24)
    navigable = grid.navigable()
    reachable = navigable & (rng.random(navigable.shape) < 0.7)
    seen = np.zeros(grid.data.shape, np.int32)
    queue_i, queue_j = (np.empty(grid.data.size, np.int64) for _ in range(2))
    free = np.argwhere(grid.data == FREE)
    found = 0
    for stamp, k in enumerate(rng.integers(len(free), size=60), start=1):
        mi, mj = (int(v) for v in free[k])
        min_d, max_r = float(rng.uniform(0, 5)), float(rng.uniform(0.5, 10))
        got = find_viewpoint(grid.data, navigable, reachable, mi, mj, min_d, max_r, seen, stamp,
                             queue_i, queue_j, diagonal)  # fmt: skip
        want = reference_viewpoint(
            grid.data, navigable, reachable, (mi, mj), min_d, max_r, diagonal
        )
        assert (None if got[0] < 0 else (int(got[0]), int(got[1]))) == want
        found += want is not None
    assert 10 < found < 55


def test_the_defaults_are_the_shipped_policys():
    """The shipped policy was trained and is evaluated with these; a changed default changes every
    episode (and docs/exploration.md's reasons for them). One field added since changes how it
    explores, on purpose and measured: the diagonal fallback (on since 2026-12-24); the last
    resort's wider search is off by default."""
    shipped = torch.load("l2e/checkpoints/l2e_default.pt", weights_only=True)["extra"]["config"]
    config = asdict(ViewpointConfig())
    # fields added since: the fallback, which it was not trained with
    added = {key: config.pop(key) for key in set(config) - set(shipped["sim"]["viewpoints"])}
    assert config == shipped["sim"]["viewpoints"]
    assert added == {"diagonal_fallback": True, "last_resort_radius_m": 0.0}


@pytest.mark.parametrize("field", ["min_frontier_cells", "max_viewpoints"])
def test_counts_below_one_are_refused_and_one_is_accepted(field):
    assert getattr(ViewpointConfig(**{field: 1}), field) == 1
    with pytest.raises(ValueError, match=f"{field} must be >= 1, got 0"):
        ViewpointConfig(**{field: 0})


@pytest.mark.parametrize(
    "midpoint, expected",
    [
        ((1.0, 0.0), 0.0),
        ((0.0, 1.0), math.pi / 2),
        ((-1.0, 0.0), math.pi),
        ((0.0, -1.0), -math.pi / 2),
    ],
)
def test_the_heading_at_a_viewpoint_faces_its_frontier(midpoint, expected):
    view = Viewpoint((0, 0), (0.0, 0.0), 1, 0.0, (0, 0), midpoint, np.zeros((1, 2), int), 0.05)
    assert view.heading_to_frontier_rad == pytest.approx(expected)
    moved = Viewpoint((0, 0), (2.0, 3.0), 1, 0.0, (0, 0), (2.0 + midpoint[0], 3.0 + midpoint[1]),
                      np.zeros((1, 2), int), 0.05)  # fmt: skip
    assert moved.heading_to_frontier_rad == pytest.approx(expected)


def _search(picture, midpoint, min_distance_cells, max_radius_cells=10.0):
    grid, _ = grid_from_ascii(picture)
    navigable = grid.data == FREE
    seen = np.zeros(grid.data.shape, np.int32)
    queue_i, queue_j = (np.empty(grid.data.size, np.int64) for _ in range(2))
    vi, vj = find_viewpoint(grid.data, navigable, navigable, *midpoint, min_distance_cells,
                            max_radius_cells, seen, 1, queue_i, queue_j)  # fmt: skip
    return None if vi < 0 else (int(vi), int(vj))


def test_a_cell_exactly_the_minimum_distance_away_qualifies():
    assert _search(".....", (0, 0), 2.0) == (0, 2)
    assert _search(".....", (0, 0), 2.0001) == (0, 3)


@pytest.mark.parametrize("transpose", [False, True])
def test_the_search_reaches_the_first_row_and_column_and_never_wraps_past_them(transpose):
    def shown(picture, midpoint):
        if not transpose:
            return picture, midpoint
        rows = picture.split("\n")
        return "\n".join("".join(r[k] for r in rows) for k in range(len(rows[0]))), midpoint[::-1]

    # only the first column is far enough from the midpoint
    assert _search(*shown("...\n...\n...", (1, 2)), 2.0) == shown("", (1, 0))[1]
    # a wall cuts the first column off from the rest, and no cell of it is 1.4 cells from the
    # midpoint; through index -1 the search would find one in the last column, at (0, -1)
    assert _search(*shown(".#......\n.#......\n.#......", (1, 0)), 1.4) is None
    # the first row, a wall below it but for the last column: the viewpoint is two cells along;
    # through index -1 the search would reach the last row first and report a negative cell
    assert _search(*shown(".......\n######.\n.......", (0, 3)), 1.4) == shown("", (0, 5))[1]


@pytest.mark.parametrize("transpose", [False, True])
def test_the_search_never_steps_past_the_last_row_or_column(transpose):
    """numba does not check bounds: the arrays here are views into larger free ones, so a step
    past the last row (or column) would find free, navigable cells there."""
    big = np.full((6, 7), OCCUPIED, np.int8)
    big[3:] = FREE  # past the grid's three rows
    big[2, 3] = FREE  # the midpoint, walled in within the grid
    if transpose:
        big = np.ascontiguousarray(big.T)
    shape = (7, 3) if transpose else (3, 7)
    midpoint = (3, 2) if transpose else (2, 3)
    data = big[: shape[0], : shape[1]]
    navigable = (big == FREE)[: shape[0], : shape[1]]
    seen = np.zeros(big.shape, np.int32)[: shape[0], : shape[1]]
    queue_i, queue_j = (np.empty(big.size, np.int64) for _ in range(2))
    vi, _ = find_viewpoint(data, navigable, navigable, *midpoint, 1.4, 10.0, seen, 1, queue_i,
                           queue_j)  # fmt: skip
    assert vi == -1


def test_a_cell_exactly_the_search_radius_away_is_searched():
    assert _search(".....", (0, 0), 2.0, max_radius_cells=2.0) == (0, 2)
    assert _search(".....", (0, 0), 2.0, max_radius_cells=1.9999) is None


def test_viewpoints_and_their_config_are_values_that_cannot_change():
    view = Viewpoint((0, 0), (0.0, 0.0), 1, 0.0, (0, 0), (1.0, 0.0), np.zeros((1, 2), int), 0.05)
    with pytest.raises(FrozenInstanceError):
        view.distance_m = 1.0
    with pytest.raises(FrozenInstanceError):
        ViewpointConfig().max_viewpoints = 2


@pytest.mark.parametrize("radius_m", [-0.1, 101.0])
def test_a_last_resort_radius_out_of_range_is_refused(radius_m):
    with pytest.raises(ValueError, match="last_resort_radius_m"):
        ViewpointConfig(last_resort_radius_m=radius_m)
