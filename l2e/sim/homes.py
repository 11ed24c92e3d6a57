"""The built-in homes, modelled on the paper's Fig. 3, and the registry of home names.

Areas and budgets follow the paper (Sec. III-B): empty_home_1 about 45 m2 / 60 s,
empty_home_2 about 230 m2 / 300 s, furnished homes 1-3 about 110, 100, 130 m2 with 300, 250, 200 s.
Furniture is what a floor-level range sensor sees: tables and chairs are their legs.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable

from l2e.sim.floorplan import FloorPlan, PlanBuilder, box, legs


def _dining_set(cx: float, cy: float, w: float, h: float, chairs_per_side: int = 2):
    """A table (legs) with chairs (legs) along its two long sides."""
    parts = list(legs(cx, cy, w, h))
    for k in range(chairs_per_side):
        x = cx - w / 2 + w * (k + 0.5) / chairs_per_side
        parts += legs(x, cy - h / 2 - 0.3, 0.42, 0.42)
        parts += legs(x, cy + h / 2 + 0.3, 0.42, 0.42)
    return parts


def empty_home_1() -> FloorPlan:
    """A small two-room apartment with a bathroom, no furniture."""
    b = PlanBuilder().outer(8.0, 6.2)
    b.wall(5.0, 0.0, 5.0, 6.2, (2.0, 0.9))
    b.wall(5.0, 3.6, 8.0, 3.6, (1.2, 0.8))
    b.room(0, 0, 5, 6.2).room(5, 0, 8, 3.6).room(5, 3.6, 8, 6.2)
    return b.build("empty_home_1", 60.0, ((1.5, 3.0, 0.0),))


def empty_home_2() -> FloorPlan:
    """A large house: a corridor with four rooms on one side and three on the other."""
    w, h, lo, hi = 18.5, 12.8, 5.5, 7.1
    b = PlanBuilder().outer(w, h)
    b.wall(0, lo, w, lo, (3.4, 0.9), (9.8, 0.9), (15.8, 0.9))
    b.wall(0, hi, w, hi, (2.4, 0.9), (6.9, 0.9), (11.3, 0.9), (16.2, 0.9))
    b.wall(6.8, 0, 6.8, lo, (2.8, 0.9))
    b.wall(12.8, 0, 12.8, lo)
    b.wall(4.9, hi, 4.9, h)
    b.wall(8.8, hi, 8.8, h, (3.0, 0.9))
    b.wall(13.7, hi, 13.7, h)
    b.room(0, 0, 6.8, lo).room(6.8, 0, 12.8, lo).room(12.8, 0, w, lo).room(0, lo, w, hi)
    b.room(0, hi, 4.9, h).room(4.9, hi, 8.8, h).room(8.8, hi, 13.7, h).room(13.7, hi, w, h)
    return b.build("empty_home_2", 300.0, ((1.0, 6.3, 0.0),))


def furnished_home_1() -> FloorPlan:
    """Living room, kitchen-diner with an island, two bedrooms and a bathroom."""
    b = PlanBuilder().outer(13.0, 10.5)
    b.wall(7.0, 0.0, 7.0, 6.0, (2.6, 1.6))
    b.wall(0.0, 6.0, 13.0, 6.0, (4.0, 0.9), (7.6, 0.9), (11.0, 0.8))
    b.wall(5.0, 6.0, 5.0, 10.5)
    b.wall(9.0, 6.0, 9.0, 10.5)
    b.room(0, 0, 7, 6).room(7, 0, 13, 6).room(0, 6, 5, 10.5).room(5, 6, 9, 10.5)
    b.room(9, 6, 13, 10.5)
    # living room: sofa, armchair, coffee table, TV shelf
    b.add(box(3.4, 0.55, 2.4, 0.9), box(0.55, 2.2, 0.9, 1.6), box(5.9, 1.4, 0.8, 0.8))
    b.add(*legs(3.4, 2.1, 1.2, 0.6), box(2.0, 5.75, 2.0, 0.4))
    # kitchen: counters, island (a 0.7 m passage to the counter), dining set
    b.add(box(12.7, 2.8, 0.6, 4.0), box(9.8, 0.3, 3.0, 0.6), box(10.2, 2.3, 2.0, 0.9))
    b.add(*_dining_set(9.6, 4.6, 1.6, 0.8))
    # bedroom 1: bed, wardrobe, nightstand, desk with chair
    b.add(box(2.0, 9.4, 1.6, 2.0), box(4.65, 8.4, 0.6, 1.6), box(0.5, 10.2, 0.5, 0.4))
    b.add(*legs(0.5, 7.2, 0.6, 1.2), *legs(1.1, 7.2, 0.42, 0.42))
    # bedroom 2: bed, shelf
    b.add(box(7.0, 9.5, 1.4, 1.9), box(5.25, 7.8, 0.4, 1.6))
    # bathroom: tub, toilet, sink
    b.add(box(11.0, 10.1, 1.7, 0.75), box(12.65, 7.0, 0.6, 0.45), box(9.3, 9.0, 0.5, 0.6))
    return b.build("furnished_home_1", 300.0, ((2.0, 3.5, 0.0),))


def furnished_home_2() -> FloorPlan:
    """Living room, kitchen with a dining table, bedroom, study and bathroom (the training home)."""
    b = PlanBuilder().outer(12.0, 9.8)
    b.wall(6.5, 0.0, 6.5, 5.5, (3.8, 1.2))
    b.wall(0.0, 5.5, 12.0, 5.5, (1.5, 0.9), (5.8, 0.9), (9.8, 0.8))
    b.wall(4.5, 5.5, 4.5, 9.8)
    b.wall(8.0, 5.5, 8.0, 9.8)
    b.room(0, 0, 6.5, 5.5).room(6.5, 0, 12, 5.5).room(0, 5.5, 4.5, 9.8).room(4.5, 5.5, 8, 9.8)
    b.room(8, 5.5, 12, 9.8)
    # living room: L sofa, coffee table, shelf, plant stand
    b.add(box(2.6, 0.5, 2.2, 0.85), box(0.5, 2.4, 0.85, 1.8), box(6.25, 1.6, 0.4, 2.0))
    b.add(*legs(2.6, 2.0, 1.0, 0.6), box(4.8, 4.9, 0.4, 0.4))
    # kitchen: counters, island, dining set
    b.add(box(9.6, 0.3, 4.4, 0.6), box(11.7, 2.6, 0.6, 3.0), box(9.2, 2.4, 1.8, 0.8))
    b.add(*_dining_set(8.8, 4.3, 1.4, 0.7))
    # bedroom: bed, wardrobe, nightstands
    b.add(box(2.2, 8.8, 1.6, 2.0), box(4.2, 6.4, 0.5, 1.4), box(0.35, 9.5, 0.45, 0.4))
    # study: desk (legs) and chair, bookshelf leaving a 0.6 m passage, armchair
    b.add(*legs(6.4, 9.45, 1.3, 0.6), *legs(6.4, 8.75, 0.42, 0.42))
    b.add(box(4.75, 7.9, 0.4, 1.6), box(7.55, 6.3, 0.7, 0.7))
    # bathroom: tub, toilet, sink
    b.add(box(10.9, 9.4, 1.7, 0.75), box(11.7, 6.2, 0.6, 0.45), box(8.3, 8.5, 0.5, 0.6))
    return b.build("furnished_home_2", 250.0, ((3.0, 3.2, 0.0),))


def furnished_home_3() -> FloorPlan:
    """An open-plan living-dining-kitchen, a family room and three bedrooms, densely furnished."""
    b = PlanBuilder().outer(14.0, 11.0)
    b.wall(0.0, 6.5, 14.0, 6.5, (2.0, 0.9), (6.0, 0.9), (10.8, 0.9))
    b.wall(9.0, 0.0, 9.0, 6.5, (3.0, 1.0))
    b.wall(4.5, 6.5, 4.5, 11.0)
    b.wall(8.5, 6.5, 8.5, 11.0)
    b.room(0, 0, 9, 6.5).room(9, 0, 14, 6.5).room(0, 6.5, 4.5, 11).room(4.5, 6.5, 8.5, 11)
    b.room(8.5, 6.5, 14, 11)
    # open plan: sofa, coffee table, kitchen counter and island, two dining sets
    b.add(box(2.0, 0.5, 2.4, 0.85), *legs(2.0, 1.9, 1.1, 0.6), box(0.3, 4.0, 0.5, 2.2))
    b.add(box(7.5, 0.3, 2.6, 0.6), box(6.2, 2.4, 1.6, 0.8))
    b.add(*_dining_set(3.6, 4.4, 1.6, 0.8), *_dining_set(7.3, 5.0, 1.0, 0.6, 1))
    # family room: sofa, shelves, a table with chairs, toy box
    b.add(
        box(11.5, 0.5, 2.2, 0.85), box(13.75, 3.5, 0.4, 2.4), *_dining_set(11.3, 3.6, 1.2, 0.7, 1)
    )
    b.add(box(10.0, 5.8, 0.6, 0.5))
    # bedrooms: beds, wardrobes, desks
    b.add(box(2.0, 9.9, 1.6, 2.0), box(4.2, 7.6, 0.5, 1.4), *legs(0.6, 7.3, 0.6, 1.0))
    b.add(box(6.5, 10.0, 1.4, 1.9), box(4.8, 8.0, 0.4, 1.6), *legs(8.1, 7.4, 0.6, 1.0))
    b.add(box(11.5, 9.9, 1.8, 2.0), box(13.7, 7.6, 0.5, 1.6), *legs(9.2, 10.3, 1.2, 0.6))
    b.add(*legs(9.2, 9.6, 0.42, 0.42), box(10.0, 7.0, 0.5, 0.4))
    return b.build("furnished_home_3", 200.0, ((1.5, 3.0, 0.0),))


BUILTIN_HOMES: dict[str, Callable[[], FloorPlan]] = {
    "empty_home_1": empty_home_1,
    "empty_home_2": empty_home_2,
    "furnished_home_1": furnished_home_1,
    "furnished_home_2": furnished_home_2,
    "furnished_home_3": furnished_home_3,
}


def make_home(name: str) -> FloorPlan:
    """A built-in home by name; an unknown name suggests the nearest one."""
    if name not in BUILTIN_HOMES:
        close = difflib.get_close_matches(name, BUILTIN_HOMES, n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise ValueError(
            f"unknown home '{name}'{hint} (built-in homes: {', '.join(BUILTIN_HOMES)})"
        )
    return BUILTIN_HOMES[name]()
