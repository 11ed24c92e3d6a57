"""FloorPlan: the geometry of one home (walls, doorways, furniture, start poses, time budget)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

XY = tuple[float, float]
Polygon = tuple[XY, ...]


@dataclass(frozen=True)
class Wall:
    """A straight wall piece; doorways are the gaps between pieces."""

    start_xy_m: XY
    end_xy_m: XY
    thickness_m: float = 0.1


@dataclass(frozen=True)
class FloorPlan:
    """A home in world coordinates (metres, x right, y up).

    Furniture polygons are convex footprints as a floor-level range sensor sees them:
    a table is its four legs, a sofa its whole base.
    """

    name: str
    walls: tuple[Wall, ...]
    furniture: tuple[Polygon, ...] = ()
    doorways: tuple[tuple[XY, XY], ...] = ()
    start_poses: tuple[tuple[float, float, float], ...] = ()
    """(x_m, y_m, heading_rad) poses known to be free; may be empty (sampled from the raster)"""
    time_budget_s: float = 120.0
    outline: Polygon | None = None
    """free-space outline, when the plan comes from one (HouseExpo); else the walls enclose it"""
    rooms: tuple[tuple[float, float, float, float], ...] = field(default=())
    """(xmin, ymin, xmax, ymax) room boxes, where known: used to check that every room is reachable"""

    def bounds_m(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) over walls, furniture and outline."""
        xs: list[float] = []
        ys: list[float] = []
        for wall in self.walls:
            for x, y in (wall.start_xy_m, wall.end_xy_m):
                xs.append(x)
                ys.append(y)
        for polygon in self.furniture + ((self.outline,) if self.outline else ()):
            for x, y in polygon:
                xs.append(x)
                ys.append(y)
        return min(xs), min(ys), max(xs), max(ys)


def box(cx: float, cy: float, w: float, h: float, angle_rad: float = 0.0) -> Polygon:
    """A solid rectangle (sofa, bed, shelf, island) centred at (cx, cy)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    corners = ((-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2))
    return tuple((cx + c * x - s * y, cy + s * x + c * y) for x, y in corners)


def legs(cx: float, cy: float, w: float, h: float, leg_m: float = 0.05) -> tuple[Polygon, ...]:
    """Four leg footprints of a table or chair: what a floor-level sensor sees of it."""
    dx, dy = w / 2 - leg_m / 2, h / 2 - leg_m / 2
    return tuple(box(cx + sx * dx, cy + sy * dy, leg_m, leg_m) for sx in (-1, 1) for sy in (-1, 1))


def wall_line(
    x0: float, y0: float, x1: float, y1: float, doors: tuple[tuple[float, float], ...] = ()
) -> tuple[list[Wall], list[tuple[XY, XY]]]:
    """An axis-aligned wall from (x0, y0) to (x1, y1), cut by doors given as (offset_m, width_m)
    measured along the wall from its start. Returns the wall pieces and the doorway gaps."""
    length = math.hypot(x1 - x0, y1 - y0)
    ux, uy = (x1 - x0) / length, (y1 - y0) / length
    cuts = sorted((offset - width / 2, offset + width / 2) for offset, width in doors)
    pieces, gaps, cursor = [], [], 0.0
    for lo, hi in cuts:
        if lo > cursor:
            pieces.append((cursor, lo))
        gaps.append((lo, hi))
        cursor = hi
    if cursor < length:
        pieces.append((cursor, length))

    def at(t: float) -> XY:
        return (round(x0 + ux * t, 4), round(y0 + uy * t, 4))

    walls = [Wall(at(a), at(b)) for a, b in pieces if b - a > 1e-6]
    return walls, [(at(a), at(b)) for a, b in gaps]


class PlanBuilder:
    """Collects walls, doors and furniture for a hand-written or generated home."""

    def __init__(self) -> None:
        self.walls: list[Wall] = []
        self.doorways: list[tuple[XY, XY]] = []
        self.furniture: list[Polygon] = []
        self.rooms: list[tuple[float, float, float, float]] = []

    def wall(self, x0: float, y0: float, x1: float, y1: float, *doors: tuple[float, float]):
        walls, gaps = wall_line(x0, y0, x1, y1, tuple(doors))
        self.walls += walls
        self.doorways += gaps
        return self

    def outer(self, width_m: float, height_m: float):
        """The closed exterior rectangle (0, 0)-(width, height)."""
        w, h = width_m, height_m
        return self.wall(0, 0, w, 0).wall(w, 0, w, h).wall(w, h, 0, h).wall(0, h, 0, 0)

    def room(self, xmin: float, ymin: float, xmax: float, ymax: float):
        self.rooms.append((xmin, ymin, xmax, ymax))
        return self

    def add(self, *polygons: Polygon):
        self.furniture += polygons
        return self

    def build(
        self, name: str, time_budget_s: float, start_poses: tuple[tuple[float, float, float], ...]
    ) -> FloorPlan:
        return FloorPlan(
            name=name,
            walls=tuple(self.walls),
            furniture=tuple(self.furniture),
            doorways=tuple(self.doorways),
            start_poses=start_poses,
            time_budget_s=time_budget_s,
            rooms=tuple(self.rooms),
        )
