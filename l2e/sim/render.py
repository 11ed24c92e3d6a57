"""Pictures of homes for the docs and `l2e homes --render`."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from l2e.sim.floorplan import FloorPlan  # noqa: E402
from l2e.sim.raster import rasterize  # noqa: E402


def render_home(plan: FloorPlan, path: str | Path, title: str | None = None) -> Path:
    """Draw the plan's free space, walls, furniture and start poses to a PNG."""
    raster = rasterize(plan)
    image = np.full(raster.obstacle.shape + (3,), 0.85)
    image[raster.reachable_free] = 1.0
    image[raster.obstacle] = (0.15, 0.45, 0.5)
    x0, y0 = raster.origin_xy_m
    h, w = raster.obstacle.shape
    extent = (x0, x0 + w * raster.cell_size_m, y0, y0 + h * raster.cell_size_m)
    fig, ax = plt.subplots(figsize=(6, 6 * h / w + 0.4), dpi=110)
    ax.imshow(image, origin="lower", extent=extent, interpolation="nearest")
    for x, y, heading in plan.start_poses:
        ax.plot([x], [y], "o", color="red", markersize=6)
        ax.arrow(x, y, 0.5 * np.cos(heading), 0.5 * np.sin(heading), color="red", width=0.04)
    ax.set_title(
        title or f"{plan.name}: {raster.reachable_free_m2:.0f} m2, {plan.time_budget_s:.0f} s"
    )
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
