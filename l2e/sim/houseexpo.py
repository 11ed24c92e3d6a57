"""Load floor plans in the HouseExpo JSON schema (outline `verts` in metres, y down; `holes`).

Each outline edge and hole edge becomes a thin wall, so interior walls (HouseExpo's thin notches)
and doorways (gaps in the outline) come out as they are drawn. The time budget scales with the
free area: `budget_s = clip(SECONDS_PER_M2 * free_m2, 60, 300)` (the paper's homes get 0.8 to
2.3 s per m2; 1.5 is the middle).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from l2e.sim.floorplan import FloorPlan, Wall

WALL_THICKNESS_M = 0.05
SECONDS_PER_M2 = 1.5
MIN_BUDGET_S, MAX_BUDGET_S = 60.0, 300.0


class FloorPlanError(ValueError):
    """A floor-plan file that cannot be used; the message names the file and the problem."""


def budget_for_area_s(free_m2: float) -> float:
    return float(min(max(SECONDS_PER_M2 * free_m2, MIN_BUDGET_S), MAX_BUDGET_S))


def load_houseexpo(path: str | Path) -> FloorPlan:
    """Read one HouseExpo-schema JSON file into a FloorPlan (y flipped to point up)."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise FloorPlanError(f"{path}: file not found") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise FloorPlanError(f"{path}: not valid JSON ({error})") from None
    if not isinstance(data, dict):
        raise FloorPlanError(f"{path}: expected a JSON object, got {type(data).__name__}")
    if "verts" not in data:
        raise FloorPlanError(f"{path}: missing the 'verts' outline")
    outline = _polygon(data["verts"], path, "verts")
    holes = data.get("holes") or []
    if not isinstance(holes, list):
        raise FloorPlanError(f"{path}: 'holes' must be a list of polygons")
    hole_polygons = [_polygon(hole, path, f"holes[{k}]") for k, hole in enumerate(holes)]

    area_m2 = abs(_signed_area(outline)) - sum(abs(_signed_area(h)) for h in hole_polygons)
    if area_m2 < 1.0:
        raise FloorPlanError(f"{path}: the outline encloses {area_m2:.2f} m2, too small for a home")
    walls = [
        Wall(a, b, WALL_THICKNESS_M)
        for polygon in [outline, *hole_polygons]
        for a, b in zip(polygon, polygon[1:] + polygon[:1], strict=True)
        if a != b
    ]
    return FloorPlan(
        name=str(data.get("id") or path.stem),
        walls=tuple(walls),
        time_budget_s=budget_for_area_s(area_m2),
        outline=outline,
    )


def _polygon(points, path: Path, key: str) -> tuple[tuple[float, float], ...]:
    if not isinstance(points, list) or len(points) < 3:
        raise FloorPlanError(f"{path}: '{key}' must be a list of at least 3 [x, y] points")
    polygon = []
    for k, point in enumerate(points):
        ok = isinstance(point, list | tuple) and len(point) == 2
        ok = ok and all(isinstance(v, int | float) and not isinstance(v, bool) for v in point)
        if not ok or not all(math.isfinite(v) for v in point):
            raise FloorPlanError(f"{path}: '{key}'[{k}] is not a finite [x, y] point: {point!r}")
        polygon.append((float(point[0]), -float(point[1])))  # HouseExpo's y points down
    return tuple(polygon)


def _signed_area(polygon) -> float:
    return 0.5 * sum(
        x0 * y1 - x1 * y0
        for (x0, y0), (x1, y1) in zip(polygon, polygon[1:] + polygon[:1], strict=True)
    )
