"""Draw an exploration run: the map, the robot's trajectory and path, viewpoints (PNG or GIF)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

from l2e.explore.grid import FREE, OCCUPIED  # noqa: E402
from l2e.sim.env import ExplorationEnv  # noqa: E402


def draw_frame(env: ExplorationEnv, title: str = "") -> np.ndarray:
    """One RGB frame of the env's current state."""
    grid = env.grid
    image = np.zeros(grid.shape + (3,))
    image[grid.data == FREE] = 1.0
    image[grid.data == OCCUPIED] = (0.0, 0.5, 0.5)
    image[grid.data < 0] = 0.1
    for v in env.decision.viewpoints:
        image[v.frontier_cells[:, 0], v.frontier_cells[:, 1]] = (0.5, 0.0, 0.5)
    x0, y0, x1, y1 = env.raster.bounds_m()
    fig, ax = plt.subplots(figsize=(6, 6 * grid.shape[0] / grid.shape[1] + 0.3), dpi=80)
    ax.imshow(image, origin="lower", extent=(x0, x1, y0, y1), interpolation="nearest")
    trajectory = np.array(env.trajectory)
    ax.plot(trajectory[:, 0], trajectory[:, 1], "-", color="orange", lw=1)
    if len(env.path_xy_m):
        ax.plot(env.path_xy_m[:, 0], env.path_xy_m[:, 1], "--", color="green", lw=1)
    for v in env.decision.viewpoints:
        ax.plot(*v.xy_m, "o", color="blue", markersize=4)
    x, y, heading = env.world.robot.pose
    ax.plot([x], [y], "o", color="red", markersize=7)
    ax.arrow(x, y, 0.4 * np.cos(heading), 0.4 * np.sin(heading), color="red", width=0.03)
    ax.set_title(title, fontsize=9)
    ax.set_axis_off()
    fig.tight_layout()
    fig.canvas.draw()
    frame = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return frame


class RunRecorder:
    """Collects frames every `every` decisions; `save` writes a GIF (all frames) or PNG (last)."""

    def __init__(self, path: str | Path, every: int = 2) -> None:
        self.path = Path(path)
        if self.path.suffix.lower() not in (".gif", ".png"):
            raise ValueError(f"--render expects a .gif or .png path, got '{path}'")
        self.every = every
        self.frames: list[np.ndarray] = []
        self._count = 0

    def on_step(self, env: ExplorationEnv, action: int, info: dict) -> None:
        self._count += 1
        if self.path.suffix.lower() == ".gif" and self._count % self.every == 0:
            self.frames.append(self._frame(env, info))

    def _frame(self, env, info) -> np.ndarray:
        return draw_frame(
            env, f"t = {info['sim_time_s']:.0f} s, explored {info['explored_m2']:.1f} m2"
        )

    def save(self, env: ExplorationEnv, info: dict) -> Path:
        self.frames.append(self._frame(env, info))
        self.path.parent.mkdir(parents=True, exist_ok=True)
        images = [Image.fromarray(f) for f in self.frames]
        if self.path.suffix.lower() == ".gif":
            images[0].save(self.path, save_all=True, append_images=images[1:], duration=100, loop=0)
        else:
            images[-1].save(self.path)
        return self.path
