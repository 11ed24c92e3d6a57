"""The state of Sec. II-B: a rasterized map image plus robot and viewpoint feature vectors.

The image is kept as 1-byte palette indices (compact on the wire and in replay) and expanded to RGB
by `PALETTE_RGB[image]` where a network needs it. The whole map is fitted into a square, with
max-priority pooling so thin walls and frontiers survive downsampling.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from l2e.explore.grid import FREE, OCCUPIED, OccupancyGrid
from l2e.explore.planners import NFIG_LAMBDA_M, nfig_scores
from l2e.explore.viewpoints import Viewpoint

UNKNOWN_PX, FREE_PX, OBSTACLE_PX, FRONTIER_PX, ROBOT_PX, VIEWPOINT_PX = range(6)
PALETTE_RGB = np.array(
    [
        (0, 0, 0),  # unknown: black
        (255, 255, 255),  # free: white
        (0, 128, 128),  # obstacle: teal
        (128, 0, 128),  # frontier: purple
        (255, 0, 0),  # robot: red
        (0, 0, 255),  # viewpoint: blue
    ],
    dtype=np.uint8,
)
PATH_BIT = 8
"""with `StateConfig.path_in_image`, pixels the robot has passed through carry this bit on top of
their palette index; `to_rgb` tints them"""
PALETTE_MASK = PATH_BIT - 1
"""a pixel's palette index is `pixel & PALETTE_MASK`"""
PATH_TINT_RGB = np.array((255, 200, 0), dtype=np.uint16)
MAX_PIXEL_VALUE = VIEWPOINT_PX | PATH_BIT
FEATURE_LIMIT = 10.0
"""features are scaled to about [-1, 3] and clipped to +-FEATURE_LIMIT"""
ROBOT_FEATURES = 8
VIEWPOINT_FEATURES = 26
BASE_VIEWPOINT_FEATURES = 17
"""the feature set every checkpoint before the lookahead columns was trained on (ModelConfig)"""
ROBOT_FEATURE_NAMES = (
    "x/extent", "y/extent", "cos heading", "sin heading", "elapsed fraction",
    "explored m2 / 100", "remaining s / 100", "viewpoints / K_max",
)  # fmt: skip
VIEWPOINT_FEATURE_NAMES = (
    "forward m / 5", "left m / 5", "D m / 10", "(D - D_min) m / 5", "I m / 5", "I / I_max",
    "is nearest", "is largest", "cos bearing", "sin bearing", "straight-line m / 10",
    "unknown m2 near frontier / 9", "is current goal", "m from current goal / 5",
    "NF+IG score m / 10", "(NF+IG score - best) m / 5", "is NF+IG pick",
    "m to the nearest other viewpoint / 5", "other viewpoints within 3 m / 5",
    "unknown m2 near frontier, 2x window / 36", "(D + next - best) m / 5", "s spent within 2 m / 30",
    "image row / side", "image column / side",
    "position on the tour / 10", "(tour through it first - best tour) m / 5",
)  # fmt: skip
"""columns 15-17 carry the tuned NF+IG rule (lambda I - D, planners.NFIG_LAMBDA_M): a trade-off
the policy would otherwise have to rediscover from a linear mix of D and I in every new layout.
Columns 18-22 look past the next goal, which the per-viewpoint scoring net cannot do on its own
(the image reaches it only through global pooling): how isolated a viewpoint is (leave it now and
the robot comes back for it later), what a two-step nearest-first tour costs through it, the
unknown area on a larger scale, and how long the robot has already hovered near it. A network reads
the first `ModelConfig.viewpoint_features` columns, so older checkpoints keep their 17. The last two
place the viewpoint in the image (0-1), where a network with `local_features` samples its encoder's
feature maps; no scoring net reads them as features. The last two (`TOUR_COLUMNS`) are the tour
planner's view (`l2e.explore.tour.tour_features`): where the viewpoint comes in the shortest open
tour, and how much longer that tour gets if the robot goes to it first. They are zero unless
`StateConfig.tour_features`, and a network reads them with `ModelConfig.tour_features`."""
OBS_KEYS = ("image", "robot", "viewpoints", "action_mask")


@dataclass(frozen=True)
class ObservationSpec:
    """Shapes, dtypes and bounds of one observation (per state, without a batch axis)."""

    image_size_px: int
    max_viewpoints: int
    path_in_image: bool = False
    """pixels may carry PATH_BIT on top of a palette index"""

    @property
    def shapes(self) -> dict[str, tuple[tuple[int, ...], type]]:
        s, k = self.image_size_px, self.max_viewpoints
        return {
            "image": (
                (1, s, s),
                np.uint8,
            ),  # one channel, first: the image convention of torch and SB3
            "robot": ((ROBOT_FEATURES,), np.float32),
            "viewpoints": ((k, VIEWPOINT_FEATURES), np.float32),
            "action_mask": ((k,), np.int8),
        }

    @property
    def bounds(self) -> dict[str, tuple[float, float]]:
        """(low, high) of each key: palette indices (the path bit included), clipped features"""
        return {
            "image": (0, MAX_PIXEL_VALUE if self.path_in_image else VIEWPOINT_PX),
            "robot": (-FEATURE_LIMIT, FEATURE_LIMIT),
            "viewpoints": (-FEATURE_LIMIT, FEATURE_LIMIT),
            "action_mask": (0, 1),
        }

    def zeros(self, leading: int) -> dict[str, np.ndarray]:
        """Arrays for `leading` observations, all zero (a replay buffer's storage)."""
        return {k: np.zeros((leading, *shape), dtype) for k, (shape, dtype) in self.shapes.items()}

    def check(self, states: dict[str, np.ndarray], leading: int) -> None:
        """Raise ValueError unless `states` holds `leading` observations of this spec."""
        if set(states) != set(OBS_KEYS):
            raise ValueError(f"observation keys {sorted(states)}, expected {list(OBS_KEYS)}")
        for key, (shape, dtype) in self.shapes.items():
            array = states[key]
            if array.dtype != dtype or array.shape != (leading, *shape):
                raise ValueError(
                    f"{key} is {array.dtype}{array.shape}, expected "
                    f"{np.dtype(dtype).name}{(leading, *shape)}"
                )


POSITION_COLUMNS = slice(22, 24)
TOUR_COLUMNS = slice(24, 26)
NEIGHBOUR_RADIUS_M = 3.0
HOVER_RADIUS_M = 2.0
ISOLATION_CAP_M = 10.0
"""the isolation of a lone viewpoint (no other to go to next)"""
CURRENT_GOAL_RADIUS_M = 0.75
"""the viewpoint nearest the last chosen goal, within this, is that goal again (its frontier moves a
little as it is seen): without this the 1 Hz decision cannot tell keeping a goal from switching"""


@dataclass(frozen=True)
class StateConfig:
    """Sizes of the rasterized state."""

    image_size_px: int = 224
    """side of the square image (the paper's 224; 128 or 96 train faster on a CPU)"""
    unknown_window_m: float = 3.0
    """side of the box around a frontier midpoint whose unknown area is a viewpoint feature"""
    path_in_image: bool = False
    """mark the pixels of the robot's past path (PATH_BIT): where it has been, which the map alone
    does not say; a network reads it with `ModelConfig.path_channel`"""
    tour_features: bool = False
    """fill the tour columns (`TOUR_COLUMNS`) of the viewpoint features: a tour solve per decision
    (about 2-20 ms), so off unless a network reads them (`ModelConfig.tour_features`)"""
    time_horizon_s: float | None = 300.0
    """the time features look at most this far ahead: a longer budget reads as an episode of this
    length that starts when this much time is left (before that, as its first second). The
    default is the longest budget a training home has (`l2e.sim.houseexpo.MAX_BUDGET_S`), so
    every trained episode reads as it did, and a policy played at six times the budgets (the
    large suite's T90) sees times it was trained on, not six times them; None: no limit"""

    def __post_init__(self) -> None:
        if self.image_size_px < 16:
            raise ValueError(f"image_size_px must be at least 16, got {self.image_size_px}")
        if self.time_horizon_s is not None and not self.time_horizon_s > 0:
            raise ValueError(f"time_horizon_s must be positive or None, got {self.time_horizon_s}")


def render_image(
    grid: OccupancyGrid,
    robot_xy_m: tuple[float, float],
    viewpoints: list[Viewpoint],
    size_px: int,
    robot_radius_m: float,
    path_xy_m: np.ndarray | None = None,
) -> np.ndarray:
    """The (size_px, size_px) uint8 palette image; row 0 is the map's lowest y. With `path_xy_m`
    (N, 2), the pixels of those positions also carry PATH_BIT."""
    rows, cols = grid.shape
    scale = size_px / max(rows, cols)  # pixels per cell
    frontier = np.zeros(grid.shape, dtype=np.bool_)
    for v in viewpoints:
        frontier[v.frontier_cells[:, 0], v.frontier_cells[:, 1]] = True
    image = _pool(grid.data, frontier, size_px, scale)
    c = grid.cell_size_m
    radius_px = max(1.5, robot_radius_m / c * scale)
    for v in viewpoints:
        _disk(image, (v.ij[0] + 0.5) * scale, (v.ij[1] + 0.5) * scale, radius_px, VIEWPOINT_PX)
    ri, rj = grid.xy_to_ij(*robot_xy_m)
    _disk(image, (ri + 0.5) * scale, (rj + 0.5) * scale, radius_px, ROBOT_PX)
    if path_xy_m is not None and len(path_xy_m):
        c, (x0, y0) = grid.cell_size_m, grid.origin_xy_m
        cell_i, cell_j = np.floor((path_xy_m[:, 1] - y0) / c), np.floor((path_xy_m[:, 0] - x0) / c)
        i = np.clip((cell_i * scale).astype(int), 0, size_px - 1)  # as _pool maps cells
        j = np.clip((cell_j * scale).astype(int), 0, size_px - 1)
        image[i, j] |= PATH_BIT
    return image


@numba.njit(cache=True)
def _pool(data, frontier, size, scale):
    # priority: unknown < free < frontier < obstacle, so thin structures survive
    priority_to_px = np.array([UNKNOWN_PX, FREE_PX, FRONTIER_PX, OBSTACLE_PX], dtype=np.uint8)
    best = np.zeros((size, size), dtype=np.uint8)
    rows, cols = data.shape
    for i in range(rows):
        pi = min(int(i * scale), size - 1)
        for j in range(cols):
            value = data[i, j]
            p = 3 if value == OCCUPIED else (2 if frontier[i, j] else (1 if value == FREE else 0))
            pj = min(int(j * scale), size - 1)
            if p > best[pi, pj]:
                best[pi, pj] = p
    return priority_to_px[best]


@numba.njit(cache=True)
def _disk(image, ci, cj, radius, value):
    size = image.shape[0]
    r = int(math.ceil(radius))
    for i in range(int(ci) - r, int(ci) + r + 1):
        for j in range(int(cj) - r, int(cj) + r + 1):
            if (
                0 <= i < size
                and 0 <= j < size
                and (i + 0.5 - ci) ** 2 + (j + 0.5 - cj) ** 2 <= radius**2
            ):
                image[i, j] = value


def robot_features(
    grid, pose, elapsed_s, budget_s, n_viewpoints, max_viewpoints, horizon_s: float | None = None
) -> np.ndarray:
    """The robot's features (`ROBOT_FEATURE_NAMES`). With `horizon_s` below `budget_s`, the clock
    is that of a `horizon_s` episode that starts when `horizon_s` is left (`StateConfig.time_horizon_s`)."""
    x, y, heading = pose
    if horizon_s is not None and budget_s > horizon_s:
        remaining_s = min(max(budget_s - elapsed_s, 0.0), horizon_s)
        budget_s, elapsed_s = horizon_s, horizon_s - remaining_s
    rows, cols = grid.shape
    extent = max(rows, cols) * grid.cell_size_m
    return np.array(
        [
            (x - grid.origin_xy_m[0]) / extent,
            (y - grid.origin_xy_m[1]) / extent,
            math.cos(heading),
            math.sin(heading),
            min(elapsed_s / budget_s, 1.0),
            grid.explored_m2 / 100.0,
            max(budget_s - elapsed_s, 0.0) / 100.0,
            n_viewpoints / max_viewpoints,
        ],
        dtype=np.float32,
    ).clip(-FEATURE_LIMIT, FEATURE_LIMIT)


def viewpoint_features(
    grid: OccupancyGrid,
    pose,
    viewpoints: list[Viewpoint],
    max_viewpoints: int,
    window_m: float,
    current_goal_xy_m: tuple[float, float] | None = None,
    path_xy_m: np.ndarray | None = None,
    path_period_s: float = 0.0,
    tour: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """(max_viewpoints, VIEWPOINT_FEATURES), zero rows for padding. `path_xy_m` (N, 2) are the
    robot's past positions, one every `path_period_s` seconds; `tour` is each viewpoint's position
    on the tour and the tour's extra metres through it first (`tour.tour_features`), or None
    (zero columns)."""
    out = np.zeros((max_viewpoints, VIEWPOINT_FEATURES), dtype=np.float32)
    if not viewpoints:
        return out
    x, y, heading = pose
    c = grid.cell_size_m
    cos_h, sin_h = math.cos(heading), math.sin(heading)
    m = _across_viewpoints(grid, viewpoints, window_m, current_goal_xy_m, path_xy_m, path_period_s)
    side_cells = max(grid.shape)  # render_image fits the longer side of the map into the image
    for k, v in enumerate(viewpoints[:max_viewpoints]):
        dx, dy = v.xy_m[0] - x, v.xy_m[1] - y
        forward, left = cos_h * dx + sin_h * dy, -sin_h * dx + cos_h * dy
        bearing = math.atan2(left, forward)
        out[k] = (
            forward / 5.0,
            left / 5.0,
            v.distance_m / 10.0,
            (v.distance_m - m.distances.min()) / 5.0,
            v.frontier_size * c / 5.0,
            v.frontier_size / m.sizes.max(),
            float(k == m.nearest),
            float(k == m.largest),
            math.cos(bearing),
            math.sin(bearing),
            math.hypot(dx, dy) / 10.0,
            m.unknown_m2[k] / window_m**2,
            float(k == m.current),
            m.from_goal[k] / 5.0,
            m.nfig_m[k] / 10.0,
            (m.nfig_m[k] - m.nfig_m[m.nfig_pick]) / 5.0,
            float(k == m.nfig_pick),
            m.isolation_m[k] / 5.0,
            m.neighbours[k] / 5.0,
            m.wide_unknown_m2[k] / (2 * window_m) ** 2,
            (m.two_step_m[k] - m.two_step_m.min()) / 5.0,
            m.hover_s[k] / 30.0,
            (v.ij[0] + 0.5) / side_cells,
            (v.ij[1] + 0.5) / side_cells,
            0.0,  # the tour columns, below
            0.0,
        )
    if tour is not None:
        n = min(len(viewpoints), max_viewpoints)
        out[:n, TOUR_COLUMNS] = np.stack([tour[0][:n] / 10.0, tour[1][:n] / 5.0], axis=1)
    return out.clip(-FEATURE_LIMIT, FEATURE_LIMIT)


@dataclass(frozen=True)
class _AcrossViewpoints:
    """What a viewpoint's row compares it with: measures over all of a decision's viewpoints."""

    distances: np.ndarray
    sizes: np.ndarray
    nfig_m: np.ndarray
    nearest: int
    largest: int
    nfig_pick: int
    unknown_m2: np.ndarray
    wide_unknown_m2: np.ndarray
    current: int
    """the viewpoint at the kept goal, -1 when none is"""
    from_goal: np.ndarray
    isolation_m: np.ndarray
    neighbours: np.ndarray
    two_step_m: np.ndarray
    hover_s: np.ndarray


def _across_viewpoints(grid, viewpoints, window_m, current_goal_xy_m, path_xy_m, path_period_s):
    distances = np.array([v.distance_m for v in viewpoints])
    sizes = np.array([v.frontier_size for v in viewpoints])
    nfig_m = nfig_scores(viewpoints, NFIG_LAMBDA_M)
    unknown_m2, wide_unknown_m2 = _unknown_near(
        grid, [v.midpoint_ij for v in viewpoints], (window_m, 2 * window_m)
    )
    from_goal = _distances_from(viewpoints, current_goal_xy_m)
    current = _nearest_within(from_goal, CURRENT_GOAL_RADIUS_M)
    xy = np.array([v.xy_m for v in viewpoints])
    isolation_m, neighbours = _isolation(xy)
    return _AcrossViewpoints(
        distances, sizes, nfig_m, np.argmin(distances), np.argmax(sizes), np.argmax(nfig_m),
        unknown_m2, wide_unknown_m2, current,
        np.zeros(len(viewpoints)) if from_goal is None else from_goal,
        isolation_m, neighbours, distances + isolation_m, _time_near(xy, path_xy_m, path_period_s),
    )  # fmt: skip


def _isolation(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per viewpoint (xy (n, 2)): straight-line m to the nearest other one (ISOLATION_CAP_M when
    alone) and the number of others within NEIGHBOUR_RADIUS_M."""
    apart = np.linalg.norm(xy[:, None, :] - xy[None, :, :], axis=2)
    np.fill_diagonal(apart, np.inf)
    isolation = np.minimum(apart.min(axis=1), ISOLATION_CAP_M)
    return isolation, (apart <= NEIGHBOUR_RADIUS_M).sum(axis=1).astype(np.float64)


def _time_near(xy: np.ndarray, path_xy_m, period_s: float) -> np.ndarray:
    """Seconds of the robot's past path spent within HOVER_RADIUS_M of each viewpoint (xy)."""
    if path_xy_m is None or len(path_xy_m) == 0:
        return np.zeros(len(xy))
    apart = np.linalg.norm(xy[:, None, :] - np.asarray(path_xy_m)[None, :, :2], axis=2)
    return (apart <= HOVER_RADIUS_M).sum(axis=1) * period_s


def current_goal_index(
    viewpoints: list[Viewpoint], current_goal_xy_m: tuple[float, float] | None
) -> int:
    """The index of the viewpoint that is the last chosen goal again, or -1 where none is."""
    return _nearest_within(_distances_from(viewpoints, current_goal_xy_m), CURRENT_GOAL_RADIUS_M)


def _distances_from(viewpoints: list[Viewpoint], xy_m) -> np.ndarray | None:
    if xy_m is None or not viewpoints:
        return None
    return np.array([math.dist(v.xy_m, xy_m) for v in viewpoints])


def _nearest_within(distances: np.ndarray | None, radius_m: float) -> int:
    if distances is None:
        return -1
    nearest = int(np.argmin(distances))
    return nearest if distances[nearest] <= radius_m else -1


def _unknown_near(grid: OccupancyGrid, midpoints_ij, windows_m) -> list[np.ndarray]:
    """Unknown area (m2) in a window around each midpoint, per window side in `windows_m`, from
    one integral image."""
    unknown = (grid.data < 0).astype(np.int32)
    integral = np.zeros((unknown.shape[0] + 1, unknown.shape[1] + 1), dtype=np.int64)
    integral[1:, 1:] = unknown.cumsum(0).cumsum(1)
    rows, cols = unknown.shape
    areas = []
    for window_m in windows_m:
        half = int(window_m / grid.cell_size_m / 2)
        out = np.zeros(len(midpoints_ij))
        for k, (i, j) in enumerate(midpoints_ij):
            i0, i1 = max(i - half, 0), min(i + half + 1, rows)
            j0, j1 = max(j - half, 0), min(j + half + 1, cols)
            out[k] = integral[i1, j1] - integral[i0, j1] - integral[i1, j0] + integral[i0, j0]
        areas.append(out * grid.cell_size_m**2)
    return areas


def to_rgb(image: np.ndarray) -> np.ndarray:
    """Palette indices (..., H, W) to RGB (..., H, W, 3); path pixels half-tinted."""
    rgb = PALETTE_RGB[image & PALETTE_MASK]
    on_path = (image & PATH_BIT) > 0
    rgb[on_path] = ((rgb[on_path] + PATH_TINT_RGB) // 2).astype(np.uint8)
    return rgb
