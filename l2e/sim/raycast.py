"""Exact ray casting against a world's static shapes in numba: what pymunk's `segment_query_first`
answers per beam, for a whole scan in one call.

    obstacles = static_obstacles(space)          # once per space: its walls and furniture
    ranges_m, hit = cast_rays(obstacles, x_m, y_m, angles_rad, max_range_m)

A Python loop over pymunk queries cost about 3 us per beam (most of a scan); here a scan of 40
beams takes a few us. The geometry is pymunk's own: a wall is a segment with a radius (a capsule),
a piece of furniture the convex polygon pymunk made of it; a ray that starts inside a shape stops
at 0, and a wall's round end is tested only where Chipmunk tests it (`_capsule_alpha`). Ranges equal pymunk's to float rounding (tests/sim/test_raycast.py
compares both on random poses), not on a raster, so the map does not change with the speedup.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numba
import numpy as np
import pymunk

from l2e.sim.robot import ROBOT_FILTER


@dataclass(frozen=True)
class StaticObstacles:
    """A space's static shapes as arrays.

    capsules: (n, 5) ax, ay, bx, by, radius per segment shape
    edges: (m, 4) x0, y0, x1, y1 of every polygon edge, counter-clockwise, polygon by polygon
    polygon_edges: (p + 1,) where each polygon's edges start in `edges` (the last is m)
    bounds: (n + p, 3) centre x, y and radius of a circle around each shape (capsules first)
    """

    capsules: np.ndarray
    edges: np.ndarray
    polygon_edges: np.ndarray
    bounds: np.ndarray


_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def static_obstacles(space: pymunk.Space) -> StaticObstacles:
    """The static shapes of `space`, read once per space (a HomeWorld never changes its walls or
    furniture; the robot is a dynamic body, so it is never among them)."""
    if space not in _CACHE:
        _CACHE[space] = _read_static_shapes(space)
    return _CACHE[space]


def _read_static_shapes(space: pymunk.Space) -> StaticObstacles:
    capsules, edges, starts = [], [], [0]
    capsule_bounds, polygon_bounds = [], []  # capsules first, as `_cast` numbers the shapes
    for shape in space.shapes:
        if shape.body.body_type != pymunk.Body.STATIC:
            continue
        if isinstance(shape, pymunk.Segment):
            (ax, ay), (bx, by), r = shape.a, shape.b, shape.radius
            capsules.append((ax, ay, bx, by, r))
            half = 0.5 * np.hypot(bx - ax, by - ay)
            capsule_bounds.append((0.5 * (ax + bx), 0.5 * (ay + by), half + r))
        elif isinstance(shape, pymunk.Poly):
            if shape.radius != 0:
                raise ValueError("polygons with a radius are not supported by the ray caster")
            points = np.array([tuple(v) for v in shape.get_vertices()], dtype=np.float64)
            x, y = points[:, 0], points[:, 1]
            if np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) < 0:  # make it counter-clockwise
                points = points[::-1]
            for k in range(len(points)):
                edges.append((*points[k], *points[(k + 1) % len(points)]))
            starts.append(len(edges))
            centre = points.mean(axis=0)
            polygon_bounds.append((*centre, np.hypot(*(points - centre).T).max()))
        else:
            raise ValueError(f"the ray caster has no rule for a static {type(shape).__name__}")
    return StaticObstacles(
        np.array(capsules, dtype=np.float64).reshape(-1, 5),
        np.array(edges, dtype=np.float64).reshape(-1, 4),
        np.array(starts, dtype=np.int64),
        np.array(capsule_bounds + polygon_bounds, dtype=np.float64).reshape(-1, 3),
    )


def cast_rays(
    obstacles: StaticObstacles, x_m: float, y_m: float, angles_rad: np.ndarray, max_range_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Per beam, the distance to the first shape along it (`max_range_m` where none) and
    whether one was hit."""
    angles = np.ascontiguousarray(angles_rad, dtype=np.float64)
    ranges = np.full(len(angles), float(max_range_m))
    hit = np.zeros(len(angles), dtype=np.bool_)
    _cast(obstacles.capsules, obstacles.edges, obstacles.polygon_edges, obstacles.bounds,
          float(x_m), float(y_m), angles, float(max_range_m), ranges, hit)  # fmt: skip
    return ranges, hit


def query_rays(space: pymunk.Space, x_m: float, y_m: float, angles_rad, max_range_m: float):
    """The same answer as `cast_rays` from pymunk itself, one `segment_query_first` per beam from
    Python (the sensor until the numba caster; 10x slower): the reference the tests and the
    benches hold it to."""
    ranges = np.full(len(angles_rad), float(max_range_m))
    hit = np.zeros(len(angles_rad), dtype=bool)
    for k, angle in enumerate(angles_rad):
        end = (x_m + max_range_m * math.cos(angle), y_m + max_range_m * math.sin(angle))
        info = space.segment_query_first((x_m, y_m), end, 0.0, ROBOT_FILTER)
        if info is not None:
            ranges[k], hit[k] = info.alpha * max_range_m, True
    return ranges, hit


@numba.njit(cache=True)
def _cast(capsules, edges, polygon_edges, bounds, x, y, angles, max_range, ranges, hit):
    n_capsules = len(capsules)
    n_polygons = len(polygon_edges) - 1
    # only the shapes that reach into the sensor's circle
    near = np.empty(n_capsules + n_polygons, dtype=np.int64)
    n_near = 0
    for s in range(n_capsules + n_polygons):
        dx, dy = bounds[s, 0] - x, bounds[s, 1] - y
        reach = max_range + bounds[s, 2]
        if dx * dx + dy * dy <= reach * reach:
            near[n_near] = s
            n_near += 1
    for k in range(len(angles)):
        dx, dy = max_range * np.cos(angles[k]), max_range * np.sin(angles[k])
        best = 2.0  # alpha runs 0 .. 1 along the beam
        for q in range(n_near):
            s = near[q]
            if s < n_capsules:
                alpha = _capsule_alpha(capsules[s], x, y, dx, dy)
            else:
                p = s - n_capsules
                alpha = _polygon_alpha(edges, polygon_edges[p], polygon_edges[p + 1], x, y, dx, dy)
            if 0.0 <= alpha < best:
                best = alpha
        if best <= 1.0:
            ranges[k] = best * max_range
            hit[k] = True


@numba.njit(cache=True)
def _capsule_alpha(capsule, x, y, dx, dy):
    """The alpha in [0, 1] where (x, y) + alpha (dx, dy) first touches the capsule, as Chipmunk's
    segment-shape query decides it; -1 if none.

    Chipmunk shifts the segment towards the ray's start by the radius; when the ray's line passes
    between the shifted ends, only the flat side is tested, else only the round ends. So a beam
    that starts within a wall's thickness beyond its end and runs nearly along it is not stopped
    by that end (it sees along the inside of the wall). That is the simulator's sensor as every
    recorded episode saw it, so it is kept here to the letter."""
    ax, ay, bx, by, r = capsule[0], capsule[1], capsule[2], capsule[3], capsule[4]
    ex, ey = bx - ax, by - ay
    length2 = ex * ex + ey * ey
    # the start inside (or on) the capsule: Chipmunk answers 0
    s0 = 0.0 if length2 == 0.0 else min(max(((x - ax) * ex + (y - ay) * ey) / length2, 0.0), 1.0)
    cx, cy = ax + s0 * ex - x, ay + s0 * ey - y
    if cx * cx + cy * cy <= r * r:
        return 0.0
    length = np.sqrt(length2)
    nx, ny = (-ey / length, ex / length) if length > 0.0 else (0.0, 0.0)
    d = (ax - x) * nx + (ay - y) * ny  # the line's signed distance from the start, along n
    towards = -r if d > 0.0 else r  # the shift that brings the segment's side to the start
    # the shifted ends, relative to the start
    sax, say = ax + towards * nx - x, ay + towards * ny - y
    sbx, sby = bx + towards * nx - x, by + towards * ny - y
    if (dx * say - dy * sax) * (dx * sby - dy * sbx) <= 0.0:
        d_side = d - r if d > 0.0 else d + r
        at_start = -d_side
        at_end = dx * nx + dy * ny - d_side
        if at_start * at_end < 0.0:
            return at_start / (at_start - at_end)
        return -1.0
    if r == 0.0:
        return -1.0
    best = 2.0
    for cx, cy in ((ax, ay), (bx, by)):
        t = _circle_alpha(cx, cy, r, x, y, dx, dy)
        if 0.0 <= t < best:
            best = t
    return best if best <= 1.0 else -1.0


@numba.njit(cache=True)
def _circle_alpha(cx, cy, r, x, y, dx, dy):
    """The first alpha >= 0 where the ray enters the circle; -1 if it never does."""
    fx, fy = x - cx, y - cy
    a = dx * dx + dy * dy
    b = 2.0 * (fx * dx + fy * dy)
    c = fx * fx + fy * fy - r * r
    disc = b * b - 4.0 * a * c
    if disc < 0.0 or a == 0.0:
        return -1.0
    return (-b - np.sqrt(disc)) / (2.0 * a)


@numba.njit(cache=True)
def _polygon_alpha(edges, first, last, x, y, dx, dy):
    """Cyrus-Beck clipping of the ray against one convex counter-clockwise polygon: the alpha
    where it enters; 0 from inside; -1 if it misses."""
    enter, leave = 0.0, 1.0
    inside = True
    for e in range(first, last):
        x0, y0, x1, y1 = edges[e, 0], edges[e, 1], edges[e, 2], edges[e, 3]
        nx, ny = y1 - y0, x0 - x1  # outward for counter-clockwise edges
        distance = (x - x0) * nx + (y - y0) * ny  # > 0: the start is outside this edge
        if distance > 0.0:
            inside = False
        closing = dx * nx + dy * ny
        if closing == 0.0:
            if distance > 0.0:
                return -1.0  # parallel to the edge, outside it
            continue
        t = -distance / closing
        if closing < 0.0:
            if t > enter:
                enter = t
        elif t < leave:
            leave = t
        if enter > leave:
            return -1.0
    if inside:
        return 0.0
    return enter
