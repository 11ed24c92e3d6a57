"""The exploration state as Foxglove's own message types (protobuf, from foxglove-schemas-protobuf).

Foxglove and Lichtblick draw these in the 3D panel without any setup: the occupancy map
(`foxglove.Grid`, frame `map`), the robot (`foxglove.FrameTransform` map -> base_link, so a
panel can follow it, and `foxglove.PoseInFrame`), and the candidate viewpoints with the chosen
goal and the path driven so far (`foxglove.SceneUpdate`). Protobuf rather than JSON: the bytes
of the map need no base64, files are smaller and writing is faster (bench/mcap_encoding.py).

Every stamp is the log's own clock (`McapLog.now_ns`), the same one the message is logged at:
one monotone clock per file, so the frame transform lookups of a viewer line up.
"""

from __future__ import annotations

import math

import numpy as np
from foxglove_schemas_protobuf.Color_pb2 import Color
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.Grid_pb2 import Grid
from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
from foxglove_schemas_protobuf.Point3_pb2 import Point3
from foxglove_schemas_protobuf.Pose_pb2 import Pose
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from foxglove_schemas_protobuf.Quaternion_pb2 import Quaternion
from foxglove_schemas_protobuf.SceneEntity_pb2 import SceneEntity
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from foxglove_schemas_protobuf.SpherePrimitive_pb2 import SpherePrimitive
from foxglove_schemas_protobuf.Vector2_pb2 import Vector2
from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
from google.protobuf.duration_pb2 import Duration
from google.protobuf.timestamp_pb2 import Timestamp

MAP_FRAME, ROBOT_FRAME = "map", "base_link"
VIEWPOINT_DIAMETER_M, GOAL_DIAMETER_M = 0.2, 0.35
VIEWPOINT_RGBA = (0.1, 0.35, 1.0, 0.9)
GOAL_RGBA = (0.1, 0.85, 0.2, 1.0)
PATH_RGBA = (1.0, 0.5, 0.0, 1.0)
PATH_THICKNESS_M = 0.04


def timestamp(time_ns: int) -> Timestamp:
    return Timestamp(seconds=time_ns // 1_000_000_000, nanos=time_ns % 1_000_000_000)


def planar_pose(x_m: float, y_m: float, heading_rad: float = 0.0) -> Pose:
    half = heading_rad / 2
    return Pose(position=Vector3(x=x_m, y=y_m, z=0.0),
                orientation=Quaternion(x=0.0, y=0.0, z=math.sin(half), w=math.cos(half)))  # fmt: skip


def grid_msg(occupancy: np.ndarray, origin_xy_m, cell_size_m: float, time_ns: int) -> Grid:
    """The occupancy grid (int8: -1 unknown, 0 free, 100 occupied), row 0 at the map's lower
    edge (y = origin), as Foxglove's Grid lays rows out."""
    rows, cols = occupancy.shape
    return Grid(
        timestamp=timestamp(time_ns), frame_id=MAP_FRAME, pose=planar_pose(*origin_xy_m),
        column_count=cols, cell_size=Vector2(x=cell_size_m, y=cell_size_m),
        row_stride=cols, cell_stride=1,
        fields=[PackedElementField(name="occupancy", offset=0, type=PackedElementField.INT8)],
        data=np.ascontiguousarray(occupancy, dtype=np.int8).tobytes(),
    )  # fmt: skip


def robot_transform_msg(x_m: float, y_m: float, heading_rad: float, time_ns: int) -> FrameTransform:
    pose = planar_pose(x_m, y_m, heading_rad)
    return FrameTransform(timestamp=timestamp(time_ns), parent_frame_id=MAP_FRAME, child_frame_id=ROBOT_FRAME,
                          translation=pose.position, rotation=pose.orientation)  # fmt: skip


def robot_pose_msg(x_m: float, y_m: float, heading_rad: float, time_ns: int) -> PoseInFrame:
    return PoseInFrame(
        timestamp=timestamp(time_ns), frame_id=MAP_FRAME, pose=planar_pose(x_m, y_m, heading_rad)
    )


def _color(rgba) -> Color:
    return Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])


def _sphere(xy_m, diameter_m: float, rgba) -> SpherePrimitive:
    return SpherePrimitive(pose=planar_pose(xy_m[0], xy_m[1]),
                           size=Vector3(x=diameter_m, y=diameter_m, z=diameter_m), color=_color(rgba))  # fmt: skip


def _entity(entity_id: str, time_ns: int, **primitives) -> SceneEntity:
    # lifetime 0: an entity stays until the next update of its id replaces it
    return SceneEntity(timestamp=timestamp(time_ns), frame_id=MAP_FRAME, id=entity_id, lifetime=Duration(),
                       frame_locked=False, **primitives)  # fmt: skip


def scene_msg(viewpoints_xy_m, goal_xy_m, path_xy_m, time_ns: int) -> SceneUpdate:
    """The candidate viewpoints (blue), the goal the robot drives to (green, larger) and the path
    driven this episode (orange line), as three entities that each update replaces."""
    spheres = [_sphere(xy, VIEWPOINT_DIAMETER_M, VIEWPOINT_RGBA) for xy in viewpoints_xy_m]
    goal = [_sphere(goal_xy_m, GOAL_DIAMETER_M, GOAL_RGBA)] if goal_xy_m is not None else []
    points = [Point3(x=float(x), y=float(y), z=0.0) for x, y in path_xy_m]
    line = LinePrimitive(type=LinePrimitive.LINE_STRIP, pose=planar_pose(0.0, 0.0), thickness=PATH_THICKNESS_M,
                         scale_invariant=False, points=points, color=_color(PATH_RGBA))  # fmt: skip
    return SceneUpdate(entities=[
        _entity("viewpoints", time_ns, spheres=spheres),
        _entity("goal", time_ns, spheres=goal),
        _entity("path", time_ns, lines=[line] if len(points) >= 2 else []),
    ])  # fmt: skip
