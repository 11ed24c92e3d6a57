"""The ROS 2 messages: CDR checked against Foxglove's independent implementation (both ways), the
map's conversion to the explorer's cells, and the checks on what comes from the network."""

import math

import numpy as np
import pytest

from l2e.explore.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from l2e.ros.messages import (
    MARKER_ARRAY,
    OCCUPANCY_GRID,
    POSE_STAMPED,
    TF_MESSAGE,
    Messages,
    read_map,
    read_pose,
    yaw_rad,
)
from tests.conftest import foxglove_cdr

messages = Messages("jazzy")


def _grid() -> OccupancyGrid:
    grid = OccupancyGrid((0.5, -1.0, 2.5, 0.0), cell_size_m=0.05)
    grid.data[:2] = FREE
    grid.data[3, 5] = OCCUPIED
    return grid


def test_foxglove_reads_our_map_goal_markers_and_tf_as_we_wrote_them():
    grid = _grid()
    payloads = [
        (OCCUPANCY_GRID, messages.occupancy_grid(grid, 12.25)),
        (POSE_STAMPED, messages.pose_stamped(1.5, -2.0, 0.7, 3.5, "map")),
        (MARKER_ARRAY, messages.viewpoint_markers([(1.0, 2.0), (3.0, 4.0)], (1.0, 2.0, 0.5), 3.0)),
        (
            TF_MESSAGE,
            messages.tf_message([messages.transform("odom", "base_link", 1.0, 2.0, 3.0, 4.0)]),
        ),
    ]
    request = {
        "decode": [
            {"type": t.replace("/msg/", "/"), "hex": messages.encode(m, t).hex()}
            for t, m in payloads
        ]
    }
    grid_msg, goal, markers, tf = foxglove_cdr(request)["decoded"]
    assert grid_msg["header"] == {"stamp": {"sec": 12, "nanosec": 250_000_000}, "frame_id": "map"}
    info = grid_msg["info"]
    assert (info["width"], info["height"]) == (40, 20)
    assert info["resolution"] == pytest.approx(0.05)
    assert info["origin"]["position"] == {"x": 0.5, "y": -1.0, "z": 0.0}
    assert np.array_equal(np.array(grid_msg["data"]).reshape(20, 40), grid.data)
    assert goal["pose"]["position"] == {"x": 1.5, "y": -2.0, "z": 0.0}
    q = goal["pose"]["orientation"]
    assert math.atan2(2 * q["w"] * q["z"], 1 - 2 * q["z"] ** 2) == pytest.approx(0.7)
    kinds = [(m["id"], m["type"], m["action"]) for m in markers["markers"]]
    assert kinds == [(0, 7, 3), (1, 7, 0), (2, 0, 0)]  # DELETEALL, the spheres, the goal arrow
    assert [p["x"] for p in markers["markers"][1]["points"]] == [1.0, 3.0]
    assert tf["transforms"][0]["child_frame_id"] == "base_link"
    assert tf["transforms"][0]["transform"]["translation"]["y"] == 2.0


def test_we_read_what_foxglove_writes():
    pose = {"header": {"stamp": {"sec": 3, "nanosec": 5}, "frame_id": "map"},
            "pose": {"position": {"x": 1.5, "y": 2.0, "z": 0.0},
                     "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(0.3), "w": math.cos(0.3)}}}  # fmt: skip
    grid = {"header": {"stamp": {"sec": 7, "nanosec": 0}, "frame_id": "map"},
            "info": {"map_load_time": {"sec": 0, "nanosec": 0}, "resolution": 0.1, "width": 3, "height": 2,
                     "origin": {"position": {"x": -1.0, "y": 2.0, "z": 0.0},
                                "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}},
            "data": [-1, 0, 100, 25, 65, 50]}  # fmt: skip
    request = {"encode": [{"type": "geometry_msgs/PoseStamped", "message": pose},
                          {"type": "nav_msgs/OccupancyGrid", "message": grid}]}  # fmt: skip
    pose_hex, grid_hex = foxglove_cdr(request)["encoded"]
    decoded = messages.decode(bytes.fromhex(pose_hex), POSE_STAMPED)
    assert (decoded.header.stamp.sec, decoded.header.stamp.nanosec, decoded.header.frame_id) == (
        3,
        5,
        "map",
    )
    assert yaw_rad(decoded.pose.orientation) == pytest.approx(0.6)
    info = read_map(messages.decode(bytes.fromhex(grid_hex), OCCUPANCY_GRID))
    assert info.cell_size_m == 0.1  # the float32 on the wire, read as the 0.1 it was meant as
    assert info.origin_xy_m == (-1.0, 2.0) and info.stamp_s == 7.0
    # -1 and the uncertain 50 unknown; at most 25 free; at least 65 occupied
    assert info.cells.tolist() == [[UNKNOWN, FREE, OCCUPIED], [FREE, OCCUPIED, UNKNOWN]]


def test_a_map_goes_through_cdr_and_back_to_the_same_cells():
    grid = _grid()
    info = read_map(
        messages.decode(
            messages.encode(messages.occupancy_grid(grid, 1.0), OCCUPANCY_GRID), OCCUPANCY_GRID
        )
    )
    assert np.array_equal(info.cells, grid.data)
    assert info.bounds_m == pytest.approx((0.5, -1.0, 2.5, 0.0))
    assert info.cell_size_m == 0.05


def _map(**info_fields):
    message = messages.occupancy_grid(_grid(), 0.0)
    for name, value in info_fields.items():
        setattr(message.info, name, value)
    return message


@pytest.mark.parametrize(
    "message, why",
    [
        (_map(width=41), "cells for"),
        (_map(resolution=0.0), "resolution"),
        (_map(resolution=float("nan")), "resolution"),
        (_map(width=0), "out of range"),
        (_map(width=10**5, height=10**4), "out of range"),
        (_map(origin=messages.pose(float("inf"), 0.0, 0.0)), "finite"),
        (_map(origin=messages.pose(0.0, 0.0, 0.3)), "rotated"),
    ],
)
def test_maps_the_explorer_cannot_use_are_refused_with_the_reason(message, why):
    with pytest.raises(ValueError, match=why):
        read_map(message)


@pytest.mark.parametrize(
    "data",
    [b"", b"\x00\x01", b"\x00\x01\x00\x00" + b"\xff" * 40, b"\x07\x07\x00\x00" + b"\x00" * 40],
)
def test_bytes_that_are_not_the_type_are_refused(data):
    with pytest.raises(ValueError):
        messages.decode(data, OCCUPANCY_GRID)


def test_truncated_messages_are_refused():
    data = messages.encode(messages.occupancy_grid(_grid(), 0.0), OCCUPANCY_GRID)
    for cut in (8, len(data) // 2, len(data) - 1):
        with pytest.raises(ValueError):
            read_map(messages.decode(data[:cut], OCCUPANCY_GRID))


def test_poses_that_are_not_finite_are_refused():
    with pytest.raises(ValueError):
        read_pose(float("nan"), 0.0, messages.pose(0, 0, 0).orientation)
    assert read_pose(1.0, 2.0, messages.pose(0, 0, -2.5).orientation) == pytest.approx(
        (1.0, 2.0, -2.5)
    )


def test_unknown_distributions_are_refused():
    with pytest.raises(ValueError, match="humble"):
        Messages("humble")
