"""The built-in homes: the paper's sizes, names."""

import pytest

from l2e.sim.homegen import all_rooms_reachable
from l2e.sim.homes import BUILTIN_HOMES, make_home
from l2e.sim.raster import rasterize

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
