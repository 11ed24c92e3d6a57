import numpy as np
import pytest

from l2e.explore.frontiers import _wavefront, find_frontiers
from l2e.explore.grid import FREE, UNKNOWN
from l2e.explore.viewpoints import ViewpointConfig
from tests.conftest import grid_from_ascii
from tests.explore.reference_wfd import random_grid, reference_frontiers

ONE_CELL = ViewpointConfig(min_frontier_cells=1, min_frontier_distance_m=0.0)


@pytest.mark.parametrize(
    "picture, expected",
    [
        ("#####\n#R.?#\n#####", [[(1, 2)]]),  # one frontier, one cell
        ("#####\n#R..#\n#####", []),  # fully known: none
        ("#######\n#?.R.?#\n#######", [[(1, 2)], [(1, 4)]]),  # two separate frontiers
    ],
)
def test_find_frontiers(picture, expected):
    grid, start = grid_from_ascii(picture)
    frontiers = find_frontiers(grid, start, ONE_CELL, with_viewpoints=False)
    assert sorted(f.cells for f in frontiers) == sorted(expected)


def test_clusters_are_8_connected_and_small_ones_dropped():
    picture = """
        #######
        #?....#
        #.?...#
        #..R..#
        #....?#
        #######
    """
    grid, start = grid_from_ascii(picture)
    frontiers = find_frontiers(grid, start, ONE_CELL, with_viewpoints=False)
    # the two unknown cells at top-left touch diagonally: their frontier cells form one cluster
    sizes = sorted(len(f.cells) for f in frontiers)
    assert sizes == [2, 4]
    big_only = ViewpointConfig(min_frontier_cells=3, min_frontier_distance_m=0.0)
    assert [len(f.cells) for f in find_frontiers(grid, start, big_only, with_viewpoints=False)] == [
        4
    ]


def test_frontiers_behind_walls_are_not_reached():
    picture = """
        #########
        #R..#..?#
        #########
    """
    grid, start = grid_from_ascii(picture)
    assert find_frontiers(grid, start, ONE_CELL, with_viewpoints=False) == []


def test_midpoint_is_the_cluster_cell_nearest_the_centroid():
    picture = """
        ?????????
        .........
        .........
        ....R....
    """
    grid, start = grid_from_ascii(picture)
    (frontier,) = find_frontiers(grid, start, ONE_CELL, with_viewpoints=False)
    assert len(frontier.cells) == 9
    assert frontier.midpoint_ij == (1, 4)


def test_a_cluster_of_exactly_min_frontier_cells_is_kept_and_one_fewer_dropped():
    grid, start = grid_from_ascii("#######\n#?....#\n#?....#\n#?.R..#\n#######")
    three = ViewpointConfig(min_frontier_cells=3, min_frontier_distance_m=0.0)
    four = ViewpointConfig(min_frontier_cells=4, min_frontier_distance_m=0.0)
    assert [len(f.cells) for f in find_frontiers(grid, start, three, with_viewpoints=False)] == [3]
    assert find_frontiers(grid, start, four, with_viewpoints=False) == []


def test_frontiers_reach_the_grid_border():
    # no wall around the map: the unknown column is the grid's last one
    grid, start = grid_from_ascii("..R..?\n.....?\n.....?")
    (frontier,) = find_frontiers(grid, start, ONE_CELL, with_viewpoints=False)
    assert sorted(frontier.cells) == [(0, 4), (1, 4), (2, 4)]


def test_an_all_unknown_grid_has_no_frontier_to_reach():
    grid, _ = grid_from_ascii("???\n???\n???")
    assert find_frontiers(grid, (1, 1), ONE_CELL, with_viewpoints=False) == []


@pytest.mark.parametrize("seed", range(12))
def test_frontiers_and_viewpoints_equal_the_reference_on_random_grids(seed):
    rng = np.random.default_rng(seed)
    for _ in range(25):
        grid, robot = random_grid(rng, int(rng.integers(6, 30)), int(rng.integers(6, 30)))
        navigable = grid.navigable()
        reachable = navigable & (rng.random(navigable.shape) < 0.8)  # not every navigable cell
        config = ViewpointConfig(
            min_frontier_cells=int(rng.integers(1, 5)),
            min_frontier_distance_m=float(rng.uniform(0.0, 0.3)),
            max_search_radius_m=float(rng.uniform(0.05, 0.8)),
        )
        got = find_frontiers(grid, robot, config, reachable=reachable, navigable=navigable)
        c = grid.cell_size_m
        want = reference_frontiers(
            grid.data, navigable, reachable, robot, config.min_frontier_cells,
            config.min_frontier_distance_m / c, config.max_search_radius_m / c,
        )  # fmt: skip
        assert [(f.cells, f.midpoint_ij, f.viewpoint_ij) for f in got] == want
        without = find_frontiers(grid, robot, config, reachable=reachable, with_viewpoints=False)
        assert [(f.cells, f.midpoint_ij, f.viewpoint_ij) for f in without] == [
            (cells, midpoint, None) for cells, midpoint, _ in want
        ]


def test_the_random_grids_exercise_every_case():
    """Many clusters, with and without a viewpoint, some smaller than the drop size, some on the
    grid's border: the comparison above is not between two empty lists."""
    rng = np.random.default_rng(0)
    sizes, with_view, on_border = [], 0, 0
    for _ in range(50):
        grid, robot = random_grid(rng, 20, 20)
        nav = grid.navigable()
        for cells, _, view in reference_frontiers(grid.data, nav, nav, robot, 1, 2.0, 8.0):
            sizes.append(len(cells))
            with_view += view is not None
            on_border += any(i in (0, 19) or j in (0, 19) for i, j in cells)
    assert len(sizes) > 150 and 0.3 * len(sizes) < with_view < len(sizes)
    assert 0.1 * len(sizes) < sum(n < 4 for n in sizes) < 0.9 * len(sizes)
    assert on_border > 20


@pytest.mark.parametrize(
    "robot", [(0, 0), (2, 2), (3, 0), (-1, 1), (1, -1), (1, 5), (4, 1), (100, 1), (1, 100)]
)
def test_a_robot_off_free_space_or_off_the_grid_finds_nothing(robot):
    grid, _ = grid_from_ascii("#####\n#..?#\n#####\n?....")
    assert find_frontiers(grid, (1, 1), ONE_CELL) != []  # from the free cell there is one
    assert find_frontiers(grid, robot, ONE_CELL) == []


def test_the_wavefront_does_not_pass_through_a_clustered_cell():
    """WFD's map-close list: F waits in the queue when G's cluster takes it in; it is then closed,
    so the room behind it (X, and Y's frontier) is not reached through it."""
    picture = """
        ####?#
        #R...#
        #.?###
        ######
    """
    grid, start = grid_from_ascii(picture)  # G = (2, 1) and F = (1, 2) are one cluster
    frontiers = find_frontiers(grid, start, ONE_CELL, with_viewpoints=False)
    assert [f.cells for f in frontiers] == [[(2, 1), (1, 2)]]


@pytest.mark.parametrize("robot", [(4, 0), (6, 2), (0, 6), (1, 9)])
def test_a_robot_index_past_the_grid_never_reads_past_it(robot):
    """numba does not check bounds: a row or column past the grid must be refused before it is
    read. The grid here is a view into a larger map whose cells past it are free frontier cells
    (a checkerboard with unknown space), so a read past it would find frontiers; so would a search
    from the flat index of a column past the last, which wraps into the next row."""
    big = np.full((10, 12), FREE, np.int8)
    i, j = np.indices(big.shape)
    big[((i + j) % 2 == 1) & ((i >= 4) | (j >= 6))] = UNKNOWN
    big[3, 5] = UNKNOWN  # and one inside: a flat index past a row's end lands in the grid
    data = big[:4, :6]
    assert big[robot] == FREE
    navigable = np.ones(data.shape, bool)
    cells, starts, midpoints, _ = _wavefront(
        data, navigable, navigable, robot[0], robot[1], 1, 0.0, 10.0, False, False
    )
    assert len(cells) == 0 and len(midpoints) == 0 and starts.tolist() == [0]


@pytest.mark.parametrize("robot", [(-1, 1), (1, -1), (-3, -4)])
def test_a_negative_robot_index_is_refused_not_wrapped_around(robot):
    """numba wraps negative indices as Python does: (-1, 1) would be the last row's free cell."""
    grid, _ = grid_from_ascii("....?\n.....\n.....")
    assert find_frontiers(grid, (1, 1), ONE_CELL) != []
    assert find_frontiers(grid, robot, ONE_CELL) == []
