"""Floor plans: walls with doors, boxes and legs, bounds."""

import math

import pytest

from l2e.sim.floorplan import PlanBuilder, box, legs


def test_a_door_leaves_a_gap_in_its_wall():
    builder = PlanBuilder().wall(0.0, 0.0, 4.0, 0.0, (2.0, 0.8))
    assert len(builder.walls) == 2  # the wall either side of the door
    (gap,) = builder.doorways
    assert math.dist(*gap) == pytest.approx(0.8)
    (left, right) = sorted(builder.walls, key=lambda w: w.start_xy_m[0])
    assert max(left.start_xy_m[0], left.end_xy_m[0]) == pytest.approx(1.6)
    assert min(right.start_xy_m[0], right.end_xy_m[0]) == pytest.approx(2.4)


def test_an_outer_rectangle_bounds_the_plan():
    plan = PlanBuilder().outer(5.0, 3.0).room(0, 0, 5, 3).build("box", 60.0, ((1.0, 1.0, 0.0),))
    xmin, ymin, xmax, ymax = plan.bounds_m()
    assert xmin <= 0.0 and ymin <= 0.0 and xmax >= 5.0 and ymax >= 3.0
    assert xmax - xmin < 5.2 and plan.rooms == ((0, 0, 5, 3),)


def test_a_box_and_its_legs():
    corners = box(1.0, 1.0, 2.0, 1.0)
    assert sorted(corners) == sorted([(0.0, 0.5), (2.0, 0.5), (2.0, 1.5), (0.0, 1.5)])
    four = legs(1.0, 1.0, 2.0, 1.0)
    assert len(four) == 4 and all(len(leg) == 4 for leg in four)
