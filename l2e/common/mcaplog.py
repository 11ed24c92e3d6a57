"""MCAP logs: JSON messages with JSON schemas (Foxglove displays them), flushed every second.

Foxglove recognizes the schema names `foxglove.Grid`, `foxglove.PoseInFrame` and
`foxglove.SceneUpdate` with JSON encoding, so the occupancy map, the robot pose and the viewpoints
show in its 3D panel; the step and metric channels plot in its Plot panel.
A kill -9 loses at most the last flush period: each flush closes a chunk, and `read_messages`
recovers every complete chunk of a truncated file.
"""

from __future__ import annotations

import base64
import io
import json
import math
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from mcap.exceptions import EndOfFile
from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

OPEN_SCHEMA = {"type": "object"}


def next_log_path(folder: Path, stem: str) -> Path:
    """`stem.mcap`, or `stem.r<n>.mcap` when a process of that name logged here before (a crash
    or a resume): no start overwrites an earlier one's log."""
    path, restart = folder / f"{stem}.mcap", 0
    while path.exists():
        restart += 1
        path = folder / f"{stem}.r{restart}.mcap"
    return path


class McapLog:
    """One process's log file.

    log = McapLog(run_dir / "actor-0.mcap")
    log.write("/actor/step", {"step": 3, ...}, schema_name="l2e.Step")
    log.close()   # finalizes the summary; without it the file still reads up to the last flush
    """

    def __init__(self, path: str | Path, flush_period_s: float = 1.0) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._stream = self.path.open("wb")
        self._writer = Writer(self._stream, chunk_size=256 * 1024, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library="l2e")
        self._channels: dict[str, int] = {}
        self._flush_period_s = flush_period_s
        self._last_flush = time.monotonic()
        self.count = 0
        self.closed = False

    def _channel(self, topic: str, schema_name: str, schema: dict) -> int:
        if topic not in self._channels:
            schema_id = self._writer.register_schema(
                schema_name, "jsonschema", json.dumps(schema).encode()
            )
            self._channels[topic] = self._writer.register_channel(topic, "json", schema_id)
        return self._channels[topic]

    def write(self, topic: str, record: dict, schema_name: str = "l2e.Record", schema: dict | None = None,
              time_ns: int | None = None) -> None:  # fmt: skip
        channel = self._channel(topic, schema_name, schema or OPEN_SCHEMA)
        now = time_ns if time_ns is not None else time.time_ns()
        self._writer.add_message(channel, now, json.dumps(record, default=_plain).encode(), now)
        self.count += 1
        if time.monotonic() - self._last_flush >= self._flush_period_s:
            self.flush()

    def flush(self) -> None:
        self._writer.flush()
        self._last_flush = time.monotonic()

    def close(self) -> None:
        if not self.closed:
            self._writer.finish()
            self._stream.close()
            self.closed = True


def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot log {type(value).__name__}")


def stamp(time_s: float) -> dict:
    return {"sec": int(time_s), "nsec": int((time_s % 1) * 1e9)}


def pose_msg(x: float, y: float, heading: float) -> dict:
    return {"position": {"x": x, "y": y, "z": 0.0},
            "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(heading / 2), "w": math.cos(heading / 2)}}  # fmt: skip


def grid_msg(data: np.ndarray, origin_xy_m, cell_size_m: float, time_s: float) -> dict:
    """foxglove.Grid of an occupancy grid (int8 -1/0/100 as uint8 255/0/100)."""
    rows, cols = data.shape
    return {
        "timestamp": stamp(time_s), "frame_id": "map", "pose": pose_msg(origin_xy_m[0], origin_xy_m[1], 0.0),
        "column_count": cols, "cell_size": {"x": cell_size_m, "y": cell_size_m},
        "row_stride": cols, "cell_stride": 1, "fields": [{"name": "occupancy", "offset": 0, "type": 1}],
        "data": base64.b64encode(np.ascontiguousarray(data).view(np.uint8).tobytes()).decode(),
    }  # fmt: skip


def viewpoints_msg(viewpoints, time_s: float) -> dict:
    """foxglove.SceneUpdate: one blue sphere per candidate viewpoint."""
    spheres = [{"pose": pose_msg(v.xy_m[0], v.xy_m[1], 0.0), "size": {"x": 0.2, "y": 0.2, "z": 0.2},
                "color": {"r": 0.0, "g": 0.0, "b": 1.0, "a": 1.0}} for v in viewpoints]  # fmt: skip
    entity = {"timestamp": stamp(time_s), "frame_id": "map", "id": "viewpoints", "lifetime": stamp(0),
              "frame_locked": False, "spheres": spheres}  # fmt: skip
    return {"deletions": [], "entities": [entity]}


@dataclass
class ReadResult:
    messages: list[tuple[str, int, dict]]
    """(topic, log_time_ns, record)"""
    complete: bool
    """False when the file was truncated (a killed process): `messages` is what was recovered"""
    recovered_bytes: int
    total_bytes: int
    damaged_chunks: int = 0
    """chunks (or record headers) that could not be read and were skipped"""


MAGIC = b"\x89MCAP0\r\n"
FOOTER_OPCODE, CHUNK_OPCODE, LAST_OPCODE = 0x02, 0x06, 0x0F
RECORD_HEADER_BYTES = 9
"""an MCAP record: opcode (1 byte), content length (8 bytes, little-endian), content"""


def read_messages(path: str | Path, topics: set[str] | None = None) -> ReadResult:
    """Every message of every readable chunk, in file order. The records are walked one by one: a
    chunk that does not decompress or fails its CRC is skipped and counted (`damaged_chunks`); a
    damaged record header is skipped to the next chunk that checks out; a truncated tail ends the
    read with `complete` False."""
    data = Path(path).read_bytes()
    channels: dict[int, str] = {}
    messages: list[tuple[str, int, dict]] = []
    damaged, position = 0, len(MAGIC) if data.startswith(MAGIC) else 0
    recovered = position
    while position + RECORD_HEADER_BYTES <= len(data):
        opcode = data[position]
        length = int.from_bytes(data[position + 1 : position + RECORD_HEADER_BYTES], "little")
        end = position + RECORD_HEADER_BYTES + length
        if not 1 <= opcode <= LAST_OPCODE or end > len(data):
            resume = _next_chunk(data, position + 1, channels, topics)
            if resume is None:
                break  # a truncated tail (or damage up to the end)
            damaged, position = damaged + 1, resume
            continue
        if opcode == FOOTER_OPCODE:
            return ReadResult(messages, True, len(data), len(data), damaged)
        try:
            messages += _record_messages(data[position:end], channels, topics)
        except Exception:  # a chunk whose bytes were damaged: skip it, read on
            damaged += 1
        position = recovered = end
    return ReadResult(messages, False, recovered, len(data), damaged)


def _record_messages(record_bytes: bytes, channels: dict[int, str], topics) -> list:
    """The messages of one record (a chunk holds many), registering the channels it defines."""
    found, records = [], []
    try:
        for record in StreamReader(io.BytesIO(record_bytes), skip_magic=True).records:
            records.append(record)
    except EndOfFile:  # the reader expects a whole file; one record ends where its bytes do
        pass
    for record in records:
        for inner in _expand(record):
            if isinstance(inner, Channel):
                channels[inner.id] = inner.topic
            elif isinstance(inner, Message):
                topic = channels.get(inner.channel_id, "?")
                if topics is None or topic in topics:
                    found.append((topic, inner.log_time, json.loads(inner.data)))
    return found


def _next_chunk(data: bytes, after: int, channels: dict[int, str], topics) -> int | None:
    """The offset of the next chunk after `after` that parses and passes its CRC: where reading
    resumes past damage (a stray 0x06 byte inside other data does not pass)."""
    position = after
    while (position := data.find(bytes([CHUNK_OPCODE]), position)) != -1:
        header_end = position + RECORD_HEADER_BYTES
        length = int.from_bytes(data[position + 1 : header_end], "little")
        if header_end <= len(data) and 0 < length <= len(data) - header_end:
            try:
                _record_messages(data[position : header_end + length], dict(channels), topics)
                return position
            except Exception:
                pass
        position += 1
    return None


def _expand(record) -> Iterator:
    if isinstance(record, Chunk):
        from mcap.reader import breakup_chunk

        yield from breakup_chunk(record, validate_crc=True)
    elif isinstance(record, (Schema, Channel, Message)):
        yield record
