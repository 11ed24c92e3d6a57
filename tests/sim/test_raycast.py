"""The numba ray caster gives pymunk's answers: every beam's hit and range against
`segment_query_first` on the same space, in generated homes and in hand-made corner cases."""

import math

import numpy as np
import pymunk
import pytest

from l2e.sim.home_source import resolve_home
from l2e.sim.raster import drivable_component, rasterize
from l2e.sim.raycast import cast_rays, query_rays, static_obstacles
from l2e.sim.robot import RobotConfig
from l2e.sim.world import HomeWorld


@pytest.mark.parametrize("home", ["furnished_home_1", "large:0", "generated:7"])
def test_every_beam_equals_pymunks_query_in_a_home(home):
    plan = resolve_home(home)
    world = HomeWorld(plan, RobotConfig(), plan.start_poses[0])
    raster = rasterize(plan)
    cells = np.argwhere(drivable_component(raster, 0.2))
    rng = np.random.default_rng(1)
    angles = np.linspace(-math.pi, math.pi, 90, endpoint=False)
    obstacles = static_obstacles(world.space)
    hits = 0
    for i, j in cells[rng.choice(len(cells), 60)]:
        # poses on and off the raster's cell centres, any heading
        x = raster.origin_xy_m[0] + (j + rng.random()) * raster.cell_size_m
        y = raster.origin_xy_m[1] + (i + rng.random()) * raster.cell_size_m
        beams = angles + rng.uniform(-math.pi, math.pi)
        reference = query_rays(world.space, x, y, beams, 6.0)
        ranges, hit = cast_rays(obstacles, x, y, beams, 6.0)
        np.testing.assert_array_equal(hit, reference[1])
        np.testing.assert_allclose(ranges, reference[0], rtol=0, atol=1e-9)
        hits += hit.sum()
    assert hits > 1000  # the poses see walls and furniture, not only open space


def _space_with(*shapes_of):
    space = pymunk.Space()
    for make in shapes_of:
        space.add(make(space.static_body))
    return space


CASES = {
    # a wall's flat side, its round ends, a ray along its axis from beyond its end (Chipmunk
    # tests only the flat side then: the beam runs on inside the wall), and a zero-thickness wall
    "thick wall": lambda b: pymunk.Segment(b, (1.0, -1.0), (1.0, 1.0), 0.1),
    "thin wall": lambda b: pymunk.Segment(b, (1.0, -1.0), (1.0, 1.0), 0.0),
    "wall along the beam": lambda b: pymunk.Segment(b, (0.5, 0.02), (3.0, 0.02), 0.05),
    "wall end inside the beam": lambda b: pymunk.Segment(b, (0.015, 0.645), (0.015, 6.685), 0.05),
    # a concave outline, which pymunk turns into its convex hull
    "concave furniture": lambda b: pymunk.Poly(b, [(1, -1), (2, -1), (1.5, 0), (2, 1), (1, 1)]),
    "furniture around the start": lambda b: pymunk.Poly(b, [(-1, -1), (1, -1), (1, 1), (-1, 1)]),
}


GRAZING_RAD = 1.5772236995343727
"""a beam that starts inside the slab of "wall end inside the beam" and runs nearly along it"""


def test_chipmunk_lets_a_grazing_beam_through_a_walls_end_and_so_does_the_caster():
    # the round end is 0.595 m away, yet Chipmunk tests only the flat side for this beam (its
    # line passes between the shifted ends) and meets it on the far side: the sensor every
    # recorded episode used, kept as it is
    space = _space_with(CASES["wall end inside the beam"])
    reference = query_rays(space, 0.0, 0.0, np.array([GRAZING_RAD]), 6.0)
    ranges, hit = cast_rays(static_obstacles(space), 0.0, 0.0, np.array([GRAZING_RAD]), 6.0)
    assert reference[0][0] > 5.0 and hit[0] and ranges[0] == pytest.approx(reference[0][0])


@pytest.mark.parametrize("case", sorted(CASES))
def test_corner_cases_equal_pymunk(case):
    space = _space_with(CASES[case])
    angles = np.append(np.linspace(-math.pi, math.pi, 721), GRAZING_RAD)
    reference = query_rays(space, 0.0, 0.0, angles, 4.0)
    ranges, hit = cast_rays(static_obstacles(space), 0.0, 0.0, angles, 4.0)
    np.testing.assert_array_equal(hit, reference[1])
    np.testing.assert_allclose(ranges, reference[0], rtol=0, atol=1e-9)
    assert hit.any()


def test_the_robot_and_other_moving_bodies_are_not_obstacles():
    space = _space_with(CASES["thin wall"])
    body = pymunk.Body(1.0, 1.0)
    body.position = (0.5, 0.0)
    space.add(body, pymunk.Circle(body, 0.2))
    ranges, hit = cast_rays(static_obstacles(space), 0.0, 0.0, np.zeros(1), 4.0)
    assert hit[0] and ranges[0] == pytest.approx(1.0)  # the wall behind the circle


def test_a_static_shape_it_cannot_cast_against_is_named():
    space = _space_with(lambda b: pymunk.Circle(b, 0.3, (1.0, 0.0)))
    with pytest.raises(ValueError, match="Circle"):
        static_obstacles(space)
