"""The Foxglove messages of the exploration state, and what a viewer's decoder makes of them."""

import numpy as np
from mcap.writer import Writer

from l2e.common.mcaplog import McapLog
from l2e.common.scene_msgs import grid_msg, robot_transform_msg, scene_msg
from tests.conftest import viewer_decode


def test_grid_rows_start_at_the_origin_and_keep_the_occupancy_values():
    occupancy = np.full((3, 4), -1, dtype=np.int8)
    occupancy[0, 1], occupancy[2, 3] = 0, 100
    grid = grid_msg(occupancy, (-1.0, 2.0), 0.05, 7_000_000_123)
    cells = np.frombuffer(grid.data, dtype=np.int8).reshape(-1, grid.row_stride)
    assert cells.shape == (3, 4) and cells[0, 1] == 0 and cells[2, 3] == 100 and cells[1, 1] == -1
    assert (grid.pose.position.x, grid.pose.position.y) == (-1.0, 2.0)
    assert grid.timestamp.seconds == 7 and grid.timestamp.nanos == 123


def test_scene_has_viewpoints_goal_and_path_entities():
    scene = scene_msg(
        [(0.0, 0.0), (1.0, 1.0)], (1.0, 1.0), [(0.0, 0.0), (0.5, 0.0), (0.5, 0.5)], 10
    )
    entities = {e.id: e for e in scene.entities}
    assert len(entities["viewpoints"].spheres) == 2 and len(entities["goal"].spheres) == 1
    assert [(p.x, p.y) for p in entities["path"].lines[0].points] == [
        (0.0, 0.0),
        (0.5, 0.0),
        (0.5, 0.5),
    ]
    empty = {e.id: e for e in scene_msg([], None, [(0.0, 0.0)], 10).entities}
    assert not empty["goal"].spheres and not empty["path"].lines  # before the first decision


def test_robot_transform_turns_base_link_by_the_heading():
    tf = robot_transform_msg(1.0, 2.0, np.pi / 2, 10)
    assert (tf.parent_frame_id, tf.child_frame_id) == ("map", "base_link")
    assert np.isclose(tf.rotation.z, np.sqrt(0.5)) and np.isclose(tf.rotation.w, np.sqrt(0.5))


def test_the_viewer_check_fails_where_a_viewer_would_show_nothing(tmp_path):
    """The decoder of tests/viewer catches what made the map invisible before: a JSON schema
    without properties and a grid whose bytes are not rows x row_stride."""
    log = McapLog(tmp_path / "good.mcap")
    now = log.now_ns()
    log.write_proto("/map", grid_msg(np.zeros((5, 6), dtype=np.int8), (0.0, 0.0), 0.05, now), now)
    log.close()
    report = viewer_decode(tmp_path / "good.mcap")
    assert report["errors"] == [] and report["grid"]["rows"] == 5 and report["grid"]["cells"] == 30

    broken = grid_msg(np.zeros((5, 6), dtype=np.int8), (0.0, 0.0), 0.05, now)
    broken.data = broken.data[:-1]
    bad = McapLog(tmp_path / "bad.mcap")
    bad.write_proto("/map", broken, now)
    bad.close()
    schemas = {  # the old logs' JSON channels, and a field type a viewer's parser rejects
        "open": b'{"type": "object"}',
        "nullable": b'{"type": "object", "properties": {"step": {"type": ["number", "null"]}}}',
    }
    for name, schema in schemas.items():
        with (tmp_path / f"{name}.mcap").open("wb") as stream:
            writer = Writer(stream)
            writer.start()
            channel = writer.register_channel(
                "/actor/step", "json", writer.register_schema("l2e.Step", "jsonschema", schema)
            )
            writer.add_message(channel, 1, b'{"step": 1}', 1)
            writer.finish()
    assert any("rows x row_stride" in e for e in viewer_decode(tmp_path / "bad.mcap")["errors"])
    assert any("properties" in e for e in viewer_decode(tmp_path / "open.mcap")["errors"])
    assert any("unsupported type" in e for e in viewer_decode(tmp_path / "nullable.mcap")["errors"])
