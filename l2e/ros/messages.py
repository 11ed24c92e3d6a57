"""The ROS 2 messages `l2e serve` reads and writes, as CDR from `rosbags`' typestores, and their
conversion to and from what the explorer holds (an occupancy grid, poses in the map frame).

Every decode is of bytes from the network: `decode` raises ValueError for anything that does not
parse as the type, and the map and pose checks reject values the explorer cannot use (a map with
no cells or a billion, a rotated map origin, NaN poses).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from rosbags.typesys import Stores, get_typestore

from l2e.explore.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid

DISTROS = {"jazzy": Stores.ROS2_JAZZY, "kilted": Stores.ROS2_KILTED}
"""the ROS 2 distributions whose message definitions (and so type hashes) this package speaks;
rmw_zenoh ships from Jazzy on"""
OCCUPANCY_GRID = "nav_msgs/msg/OccupancyGrid"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
MARKER_ARRAY = "visualization_msgs/msg/MarkerArray"
CLOCK = "rosgraph_msgs/msg/Clock"
STRING = "std_msgs/msg/String"
MAX_MAP_CELLS = 64_000_000
"""8000 x 8000 cells (400 m square at 5 cm): more is refused rather than allocated"""
FREE_THRESHOLD, OCCUPIED_THRESHOLD = 25, 65
"""map_server's free_thresh 0.25 and occupied_thresh 0.65, in the grid's 0-100 scale"""


class Messages:
    """The typestore of one distribution: encode, decode and type hashes."""

    def __init__(self, distro: str = "jazzy") -> None:
        if distro not in DISTROS:
            raise ValueError(f"unknown ROS 2 distribution '{distro}' (known: {', '.join(DISTROS)})")
        self.distro = distro
        self.store = get_typestore(DISTROS[distro])
        self.types = self.store.types

    def type_hash(self, ros_type: str) -> str:
        """REP-2016's RIHS01 hash of the type's definition, as rosidl computes it."""
        return self.store.hash_rihs01(ros_type)

    def encode(self, message, ros_type: str) -> bytes:
        return bytes(self.store.serialize_cdr(message, ros_type))

    def decode(self, data: bytes, ros_type: str):
        """ValueError for bytes that are not a CDR `ros_type` (truncated, wrong lengths, junk)."""
        if len(data) < 4 or data[:2] not in (b"\x00\x00", b"\x00\x01"):
            raise ValueError(f"not a CDR {ros_type}: bad encapsulation header")
        try:
            return self.store.deserialize_cdr(bytes(data), ros_type)
        except Exception as error:  # rosbags raises struct, index and value errors alike
            raise ValueError(f"not a CDR {ros_type}: {type(error).__name__}") from None

    # --- building blocks -------------------------------------------------------------------
    def time(self, t_s: float):
        sec = math.floor(t_s)
        return self.types["builtin_interfaces/msg/Time"](
            sec=int(sec), nanosec=int(round((t_s - sec) * 1e9)) % 1_000_000_000
        )

    def header(self, t_s: float, frame_id: str):
        return self.types["std_msgs/msg/Header"](stamp=self.time(t_s), frame_id=frame_id)

    def pose(self, x_m: float, y_m: float, yaw_rad: float):
        t = self.types
        return t["geometry_msgs/msg/Pose"](
            position=t["geometry_msgs/msg/Point"](x=float(x_m), y=float(y_m), z=0.0),
            orientation=t["geometry_msgs/msg/Quaternion"](
                x=0.0, y=0.0, z=math.sin(yaw_rad / 2), w=math.cos(yaw_rad / 2)
            ),
        )

    # --- messages --------------------------------------------------------------------------
    def occupancy_grid(self, grid: OccupancyGrid, t_s: float, frame_id: str = "map"):
        """The grid as nav_msgs/OccupancyGrid: row-major from the lower-left cell, -1/0/100."""
        t = self.types
        rows, cols = grid.shape
        info = t["nav_msgs/msg/MapMetaData"](
            map_load_time=self.time(t_s),
            resolution=float(grid.cell_size_m),
            width=cols,
            height=rows,
            origin=self.pose(*grid.origin_xy_m, 0.0),
        )
        return t[OCCUPANCY_GRID](
            header=self.header(t_s, frame_id), info=info,
            data=np.ascontiguousarray(grid.data, dtype=np.int8).reshape(-1),
        )  # fmt: skip

    def pose_stamped(self, x_m: float, y_m: float, yaw_rad: float, t_s: float, frame_id: str):
        return self.types[POSE_STAMPED](
            header=self.header(t_s, frame_id), pose=self.pose(x_m, y_m, yaw_rad)
        )

    def transform(
        self, parent: str, child: str, x_m: float, y_m: float, yaw_rad: float, t_s: float
    ):
        t = self.types
        return t["geometry_msgs/msg/TransformStamped"](
            header=self.header(t_s, parent),
            child_frame_id=child,
            transform=t["geometry_msgs/msg/Transform"](
                translation=t["geometry_msgs/msg/Vector3"](x=float(x_m), y=float(y_m), z=0.0),
                rotation=t["geometry_msgs/msg/Quaternion"](
                    x=0.0, y=0.0, z=math.sin(yaw_rad / 2), w=math.cos(yaw_rad / 2)
                ),
            ),
        )

    def tf_message(self, transforms: list):
        return self.types[TF_MESSAGE](transforms=transforms)

    def clock(self, t_s: float):
        return self.types[CLOCK](clock=self.time(t_s))

    def string(self, text: str):
        return self.types[STRING](data=text)

    def viewpoint_markers(
        self,
        viewpoints_xy_m: list[tuple[float, float]],
        goal: tuple[float, float, float] | None,
        t_s: float,
        frame_id: str = "map",
    ):
        """RViz/Foxglove markers: the candidate viewpoints as blue spheres and the chosen goal as
        a red arrow, after a DELETEALL so that stale ones go."""
        t = self.types
        marker_type = t["visualization_msgs/msg/Marker"]
        header = self.header(t_s, frame_id)

        def marker(**fields):
            base = dict(
                header=header, ns="l2e", id=0, type=marker_type.SPHERE_LIST,
                action=marker_type.ADD, pose=self.pose(0.0, 0.0, 0.0),
                scale=t["geometry_msgs/msg/Vector3"](x=0.15, y=0.15, z=0.15),
                color=t["std_msgs/msg/ColorRGBA"](r=0.0, g=0.0, b=1.0, a=1.0),
                lifetime=t["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
                frame_locked=False, points=[], colors=[], texture_resource="",
                texture=t["sensor_msgs/msg/CompressedImage"](header=header, format="", data=np.zeros(0, np.uint8)),
                uv_coordinates=[], text="", mesh_resource="",
                mesh_file=t["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, np.uint8)),
                mesh_use_embedded_materials=False,
            )  # fmt: skip
            base.update(fields)
            return marker_type(**base)

        point = t["geometry_msgs/msg/Point"]
        markers = [marker(id=0, action=marker_type.DELETEALL)]
        markers.append(
            marker(id=1, points=[point(x=float(x), y=float(y), z=0.0) for x, y in viewpoints_xy_m])
        )
        if goal is not None:
            markers.append(
                marker(
                    id=2,
                    type=marker_type.ARROW,
                    pose=self.pose(*goal),
                    scale=t["geometry_msgs/msg/Vector3"](x=0.5, y=0.08, z=0.08),
                    color=t["std_msgs/msg/ColorRGBA"](r=1.0, g=0.0, b=0.0, a=1.0),
                )  # fmt: skip
            )
        return t[MARKER_ARRAY](markers=markers)


# --- reading what came in --------------------------------------------------------------------
def stamp_s(header) -> float:
    return header.stamp.sec + header.stamp.nanosec * 1e-9


def yaw_rad(q) -> float:
    """The heading of a quaternion (its rotation about z, for a robot on a floor)."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


@dataclass(frozen=True)
class MapInfo:
    """A validated map: its cells (our -1/0/100) and where they lie."""

    cells: np.ndarray
    cell_size_m: float
    origin_xy_m: tuple[float, float]
    stamp_s: float
    frame_id: str

    @property
    def bounds_m(self) -> tuple[float, float, float, float]:
        rows, cols = self.cells.shape
        x, y = self.origin_xy_m
        return x, y, x + cols * self.cell_size_m, y + rows * self.cell_size_m


def read_map(message) -> MapInfo:
    """A nav_msgs/OccupancyGrid as cells the explorer plans on: probabilities at or below 25 are
    free, at or above 65 occupied, the rest and -1 unknown. ValueError for a map it cannot use."""
    info = message.info
    # the resolution is a float32 on the wire: take the shortest decimal it holds (0.05, not
    # 0.0500000007), as the publisher meant it; window sizes in cells are floor(m / resolution)
    width, height = int(info.width), int(info.height)
    resolution = float(str(np.float32(info.resolution)))
    if not (math.isfinite(resolution) and 0.005 <= resolution <= 1.0):
        raise ValueError(f"map resolution must be 0.005..1 m per cell, got {resolution}")
    if width < 1 or height < 1 or width * height > MAX_MAP_CELLS:
        raise ValueError(f"map size {width} x {height} cells is out of range")
    data = np.asarray(message.data)
    if data.size != width * height:
        raise ValueError(f"map data has {data.size} cells for {width} x {height}")
    origin = info.origin
    x, y = float(origin.position.x), float(origin.position.y)
    if not (math.isfinite(x) and math.isfinite(y) and abs(x) < 1e6 and abs(y) < 1e6):
        raise ValueError(f"map origin ({x}, {y}) is not a finite position")
    if abs(yaw_rad(origin.orientation)) > 1e-6:
        raise ValueError("a rotated map origin is not supported (the map must be axis-aligned)")
    raw = data.astype(np.int16).reshape(height, width)
    cells = np.full(raw.shape, UNKNOWN, dtype=np.int8)
    cells[(raw >= 0) & (raw <= FREE_THRESHOLD)] = FREE
    cells[(raw >= OCCUPIED_THRESHOLD) & (raw <= 100)] = OCCUPIED
    return MapInfo(cells, resolution, (x, y), stamp_s(message.header), message.header.frame_id)


def read_pose(x_m: float, y_m: float, q) -> tuple[float, float, float]:
    """A pose in the map frame; ValueError if it is not finite."""
    pose = (float(x_m), float(y_m), yaw_rad(q))
    if not all(math.isfinite(v) for v in pose):
        raise ValueError(f"pose {pose} is not finite")
    return pose
