"""MCAP encodings of what a viewer draws: write time and file size per logged decision.

    python bench/mcap_encoding.py [--decisions 200] [--repeats 3]
One real NF episode in furnished_home_2 is recorded (map, robot, viewpoints, goal, path), then the
same messages are written three ways, each `--repeats` times (the best time counts):
- protobuf: Foxglove's protobuf types (foxglove-schemas-protobuf) on the mcap writer, as l2e logs;
- json: Foxglove's official JSON schemas (npm @foxglove/schemas, read from tests/viewer when
  `npm ci` ran there) with the map bytes in base64, on the same writer;
- foxglove-sdk: the SDK's own typed channels and Rust MCAP writer.
Write time covers building each message and writing it (ZSTD chunks of 256 KiB, as McapLog).
"""

from __future__ import annotations

import argparse
import base64
import json
import math
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from common import add_out, report  # noqa: E402

from l2e.common import scene_msgs  # noqa: E402
from l2e.common.mcaplog import McapLog  # noqa: E402
from l2e.evaluation.planners import make_planner  # noqa: E402
from l2e.explore.observation import PATH_SAMPLE_S  # noqa: E402
from l2e.sim.env import ExplorationEnv, SimConfig  # noqa: E402

VIEWER = Path(__file__).parents[1] / "tests/viewer"


def official_json_schemas() -> dict[str, bytes]:
    """Foxglove's JSON schemas from the npm package (empty when tests/viewer has no node_modules)."""
    import subprocess

    script = "const s = require('@foxglove/schemas/jsonschema'); console.log(JSON.stringify(s))"
    try:
        out = subprocess.run(
            ["node", "-e", script], cwd=VIEWER, capture_output=True, check=True, timeout=60
        )
    except (OSError, subprocess.SubprocessError):
        return {}
    return {name: json.dumps(schema).encode() for name, schema in json.loads(out.stdout).items()}


def record_episode(decisions: int) -> list[dict]:
    """The state a viewer draws at each decision of one NF episode."""
    env = ExplorationEnv(SimConfig(home="furnished_home_2"))
    planner = make_planner("nf")
    obs, info = env.reset(seed=0)
    planner.reset(0)
    frames = []
    for _ in range(decisions):
        obs, _, terminated, truncated, info = env.step(planner.select(env.decision.viewpoints, obs))
        stride = max(1, round(PATH_SAMPLE_S / env.config.control_period_s))
        frames.append({
            "grid": env.grid.data.copy(), "origin": env.grid.origin_xy_m, "cell": env.grid.cell_size_m,
            "pose": env.world.robot.pose, "viewpoints": [v.xy_m for v in env.decision.viewpoints],
            "goal": env.explorer.goal_xy_m, "path": [p[:2] for p in env.trajectory[::stride]],
        })  # fmt: skip
        if terminated or truncated:
            obs, info = env.reset(seed=len(frames))
    return frames


def write_protobuf(frames, path: Path) -> None:
    log = McapLog(path)
    for f in frames:
        now = log.now_ns()
        log.write_proto("/map", scene_msgs.grid_msg(f["grid"], f["origin"], f["cell"], now))
        log.write_proto("/tf", scene_msgs.robot_transform_msg(*f["pose"], now))
        log.write_proto("/robot/pose", scene_msgs.robot_pose_msg(*f["pose"], now))
        log.write_proto("/scene", scene_msgs.scene_msg(f["viewpoints"], f["goal"], f["path"], now))
    log.close()


def write_json(frames, path: Path, schemas: dict[str, bytes]) -> None:
    """The same messages as JSON: protobuf's JSON mapping with bytes in base64 (what Foxglove's
    JSON schemas with contentEncoding base64 expect), timestamps as {sec, nsec}."""
    from google.protobuf.json_format import MessageToDict
    from mcap.writer import CompressionType, Writer

    with path.open("wb") as stream:
        writer = Writer(stream, chunk_size=256 * 1024, compression=CompressionType.ZSTD)
        writer.start(profile="", library="bench")
        channels = {}
        for name, topic in (("Grid", "/map"), ("FrameTransform", "/tf"), ("PoseInFrame", "/robot/pose"),
                            ("SceneUpdate", "/scene")):  # fmt: skip
            schema = schemas.get(name, b'{"type": "object"}')
            channels[topic] = writer.register_channel(
                topic, "json", writer.register_schema(f"foxglove.{name}", "jsonschema", schema)
            )
        for f in frames:
            now = time.time_ns()
            stamp = {"sec": now // 10**9, "nsec": now % 10**9}
            messages = {
                "/map": scene_msgs.grid_msg(f["grid"], f["origin"], f["cell"], now),
                "/tf": scene_msgs.robot_transform_msg(*f["pose"], now),
                "/robot/pose": scene_msgs.robot_pose_msg(*f["pose"], now),
                "/scene": scene_msgs.scene_msg(f["viewpoints"], f["goal"], f["path"], now),
            }
            for topic, message in messages.items():
                record = MessageToDict(
                    message,
                    preserving_proto_field_name=True,
                    always_print_fields_with_no_presence=True,
                )
                _fix_json(record, stamp)
                if topic == "/map":
                    record["data"] = base64.b64encode(message.data).decode()
                writer.add_message(channels[topic], now, json.dumps(record).encode(), now)
        writer.finish()


def _fix_json(record, stamp) -> None:
    for key, value in list(record.items()):
        if key in ("timestamp",):
            record[key] = stamp
        elif key == "lifetime":
            record[key] = {"sec": 0, "nsec": 0}
        elif isinstance(value, dict):
            _fix_json(value, stamp)
        elif isinstance(value, list):
            for item in value:
                if isinstance(item, dict):
                    _fix_json(item, stamp)


def write_sdk(frames, path: Path) -> None:
    import foxglove
    from foxglove import messages as m
    from foxglove.channels import (
        FrameTransformChannel,
        GridChannel,
        PoseInFrameChannel,
        SceneUpdateChannel,
    )

    context = foxglove.Context()
    writer = foxglove.open_mcap(path, allow_overwrite=True, context=context,
                                writer_options=foxglove.mcap.MCAPWriteOptions(chunk_size=256 * 1024))  # fmt: skip
    grid_ch = GridChannel("/map", context=context)
    tf_ch = FrameTransformChannel("/tf", context=context)
    pose_ch = PoseInFrameChannel("/robot/pose", context=context)
    scene_ch = SceneUpdateChannel("/scene", context=context)

    def pose(x, y, heading=0.0):
        return m.Pose(position=m.Vector3(x=x, y=y, z=0.0),
                      orientation=m.Quaternion(x=0.0, y=0.0, z=math.sin(heading / 2), w=math.cos(heading / 2)))  # fmt: skip

    def sphere(xy, d, rgba):
        return m.SpherePrimitive(pose=pose(*xy), size=m.Vector3(x=d, y=d, z=d), color=m.Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3]))  # fmt: skip

    for f in frames:
        now = time.time_ns()
        ts = m.Timestamp(sec=now // 10**9, nsec=now % 10**9)
        rows, cols = f["grid"].shape
        grid_ch.log(m.Grid(timestamp=ts, frame_id="map", pose=pose(*f["origin"]), column_count=cols,
                           cell_size=m.Vector2(x=f["cell"], y=f["cell"]), row_stride=cols, cell_stride=1,
                           fields=[m.PackedElementField(name="occupancy", offset=0, type=m.PackedElementFieldNumericType.Int8)],
                           data=f["grid"].tobytes()), log_time=now)  # fmt: skip
        x, y, heading = f["pose"]
        rotation = m.Quaternion(x=0.0, y=0.0, z=math.sin(heading / 2), w=math.cos(heading / 2))
        tf_ch.log(m.FrameTransform(timestamp=ts, parent_frame_id="map", child_frame_id="base_link",
                                   translation=m.Vector3(x=x, y=y, z=0.0), rotation=rotation), log_time=now)  # fmt: skip
        pose_ch.log(
            m.PoseInFrame(timestamp=ts, frame_id="map", pose=pose(x, y, heading)), log_time=now
        )
        spheres = [sphere(xy, 0.2, scene_msgs.VIEWPOINT_RGBA) for xy in f["viewpoints"]]
        line = m.LinePrimitive(type=m.LinePrimitiveLineType.LineStrip, pose=pose(0, 0), thickness=0.04,
                               points=[m.Point3(x=x, y=y, z=0.0) for x, y in f["path"]],
                               color=m.Color(r=1.0, g=0.5, b=0.0, a=1.0))  # fmt: skip
        entities = [m.SceneEntity(timestamp=ts, frame_id="map", id="viewpoints", spheres=spheres),
                    m.SceneEntity(timestamp=ts, frame_id="map", id="goal",
                                  spheres=[sphere(f["goal"], 0.35, scene_msgs.GOAL_RGBA)] if f["goal"] else []),
                    m.SceneEntity(timestamp=ts, frame_id="map", id="path", lines=[line])]  # fmt: skip
        scene_ch.log(m.SceneUpdate(entities=entities), log_time=now)
    writer.close()


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--decisions", type=int, default=200, help="decisions recorded (default 200)"
    )
    parser.add_argument("--repeats", type=int, default=3, help="writes per encoding (default 3)")
    args = add_out(parser).parse_args()
    frames = record_episode(args.decisions)
    schemas = official_json_schemas()
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for name, write in (
            ("protobuf", write_protobuf),
            ("json", lambda f, p: write_json(f, p, schemas)),
            ("foxglove-sdk", write_sdk),
        ):
            times = []
            for repeat in range(args.repeats):
                path = Path(folder) / f"{name}-{repeat}.mcap"
                start = time.perf_counter()
                write(frames, path)
                times.append(time.perf_counter() - start)
            size = path.stat().st_size
            rows.append(
                [name, 1e3 * min(times) / len(frames), size / len(frames) / 1024, size / 2**20]
            )
    report("mcap_encoding", ["encoding", "ms per decision", "KiB per decision", "file MiB"], rows,
           {"decisions": len(frames), "json_schemas": "official" if schemas else "open (run npm ci in tests/viewer)"},
           out_dir=args.out)  # fmt: skip


if __name__ == "__main__":
    main()
