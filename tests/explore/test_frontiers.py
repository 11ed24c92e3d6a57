import pytest

from l2e.explore.frontiers import find_frontiers
from l2e.explore.viewpoints import ViewpointConfig
from tests.conftest import grid_from_ascii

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
