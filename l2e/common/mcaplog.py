"""MCAP logs: Foxglove's protobuf types for what a viewer draws, JSON for l2e's own records.

The map, the robot and the viewpoints are written as `foxglove.*` protobuf messages
(l2e/common/scene_msgs.py): Foxglove and Lichtblick draw them in the 3D panel. l2e's own records
(steps, episodes, metrics) are JSON with a JSON schema whose properties list every field, so the
Plot panel offers them; a key "losses/qf_loss" is written nested ({"losses": {"qf_loss": ...}})
so that `/learner/metrics.losses.qf_loss` is a valid message path, and `read_messages` gives it
back flat. Log time, publish time and every header stamp come from one monotone clock per file.

A kill -9 loses at most the last flush period: each flush closes a chunk, and `read_messages`
recovers every complete chunk of a truncated file.
"""

from __future__ import annotations

import dataclasses
import io
import json
import mmap
import os
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.exceptions import EndOfFile
from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer
from mcap_protobuf.decoder import DecoderFactory
from mcap_protobuf.schema import register_schema

NEST = "/"
"""a record key "a/b" is logged as {"a": {"b": ...}}: a message path cannot hold a "/" in a field"""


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
    log.write_proto("/map", scene_msgs.grid_msg(..., log.now_ns()))
    log.close()   # finalizes the summary; without it the file still reads up to the last flush
    """

    def __init__(self, path: str | Path, flush_period_s: float = 1.0) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        # 0600: a run's logs are its owner's (docs/distributed.md, "Security model")
        self._stream = os.fdopen(
            os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600), "wb"
        )
        self._writer = Writer(self._stream, chunk_size=256 * 1024, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library="l2e")
        self._channels: dict[str, int] = {}
        self._flush_period_s = flush_period_s
        self._last_flush = time.monotonic()
        # wall-clock start, monotone afterwards: a clock step (NTP) cannot send a stamp back
        self._start_wall_ns, self._start_mono_ns = time.time_ns(), time.monotonic_ns()
        self._last_ns = 0
        self.count = 0
        self.closed = False

    def now_ns(self) -> int:
        """This file's clock: Unix time at the start plus monotone time since, strictly increasing."""
        now = self._start_wall_ns + time.monotonic_ns() - self._start_mono_ns
        self._last_ns = max(now, self._last_ns + 1)
        return self._last_ns

    def write(
        self,
        topic: str,
        record: dict,
        schema_name: str = "l2e.Record",
        schema_template: dict | None = None,
    ) -> None:
        """A JSON record. The channel's schema lists the fields of `schema_template` (a record with
        every field a channel's records can have), or of the first record without one."""
        nested = nest(record)
        if topic not in self._channels:
            schema = json.dumps(
                json_schema_of(nest(schema_template or record), schema_name)
            ).encode()
            schema_id = self._writer.register_schema(schema_name, "jsonschema", schema)
            self._channels[topic] = self._writer.register_channel(topic, "json", schema_id)
        self._add(
            self._channels[topic], json.dumps(nested, default=_plain, allow_nan=False).encode()
        )

    def write_proto(self, topic: str, message, time_ns: int | None = None) -> None:
        """A protobuf message (a foxglove_schemas_protobuf type) on its own typed channel, logged at
        `time_ns` (the stamp it carries, from `now_ns`) or now."""
        if topic not in self._channels:
            schema_id = register_schema(self._writer, type(message))
            self._channels[topic] = self._writer.register_channel(topic, "protobuf", schema_id)
        self._add(self._channels[topic], message.SerializeToString(), time_ns)

    def _add(self, channel: int, data: bytes, time_ns: int | None = None) -> None:
        now = self.now_ns() if time_ns is None else time_ns
        self._writer.add_message(channel, now, data, now)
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


def nest(record: dict) -> dict:
    """{"losses/qf_loss": 1.0} -> {"losses": {"qf_loss": 1.0}}; other keys as they are."""
    out: dict = {}
    for key, value in record.items():
        *parents, leaf = key.split(NEST) if isinstance(key, str) else [key]
        node = out
        for parent in parents:
            node = node.setdefault(parent, {})
        node[leaf] = value
    return _finite(out)


def _finite(value):
    """NaN, infinities and None leave a record (a missing field is a gap in a plot): JSON has no
    literal for the first two, and a field's schema type cannot be "null" for a viewer."""
    if isinstance(value, float | np.floating) and not np.isfinite(value):
        return None
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    if isinstance(value, dict):
        return {k: c for k, v in value.items() if (c := _finite(v)) is not None}
    return value


def flatten(record: dict, prefix: str = "") -> dict:
    """The inverse of `nest` for the records l2e writes: nested objects back to "a/b" keys."""
    out: dict = {}
    for key, value in record.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict) and value and not prefix and _was_nested(value):
            out.update(flatten(value, f"{name}{NEST}"))
        else:
            out[name] = value
    return out


def _was_nested(value: dict) -> bool:
    # a nested group holds named fields; a mapping keyed by numbers (actor id -> version) is a value
    return not all(str(k).isdigit() for k in value)


def json_schema_of(record: dict, title: str) -> dict:
    """A JSON schema whose properties are the record's fields and their types, each one of the
    types a viewer's JSON schema parser supports (boolean, integer, number, string, object, and
    arrays of one of them): message path completion reads them, and a parser that meets any
    other type (a "null", a list of types) rejects the whole channel."""

    def of(value) -> dict:
        if isinstance(value, np.generic):
            value = value.item()
        if isinstance(value, dict):
            return {"type": "object", "properties": {str(k): of(v) for k, v in value.items()}}
        if isinstance(value, list | tuple):
            first = next((v for v in value if v is not None), 0.0)
            return {"type": "array", "items": of(first)}
        if isinstance(value, bool):
            return {"type": "boolean"}
        if isinstance(value, str):
            return {"type": "string"}
        # integers too: a field that is 0 in the first record may be 0.5 in the next
        return {"type": "number"}

    return {"title": title, **of(record)}


@dataclass
class ReadResult:
    messages: list[tuple[str, int, object]]
    """(topic, log_time_ns, record): a dict for a JSON channel, a protobuf message otherwise"""
    complete: bool
    """False when the file was truncated (a killed process): `messages` is what was recovered"""
    recovered_bytes: int
    total_bytes: int
    damaged_chunks: int = 0
    """chunks (or record headers) that could not be read and were skipped"""
    counts: dict[str, int] = field(default_factory=dict)
    """messages per topic, of every topic (those not decoded included)"""
    time_span_ns: tuple[int, int] | None = None
    """the first and last log time of any message"""


MAGIC = b"\x89MCAP0\r\n"
FOOTER_OPCODE, CHUNK_OPCODE, LAST_OPCODE = 0x02, 0x06, 0x0F
RECORD_HEADER_BYTES = 9
"""an MCAP record: opcode (1 byte), content length (8 bytes, little-endian), content"""


def read_messages(path: str | Path, topics: set[str] | None = None) -> ReadResult:
    """Every message of every readable chunk, in file order: JSON records as dicts (flat keys),
    protobuf messages as protobuf objects. Only the messages of `topics` (all when None) are
    decoded and kept. `LogReader` gives the same messages one at a time, keeping none.

    The records are walked one by one: a chunk that does not decompress or fails its CRC is
    skipped and counted (`damaged_chunks`); a damaged record header is skipped to the next chunk
    that checks out; a truncated tail ends the read with `complete` False."""
    reader = LogReader(path, topics)
    messages = list(reader)
    return dataclasses.replace(reader.result, messages=messages)


class LogReader:
    """The messages of one log, decoded as they are read: memory stays bounded by what the caller
    keeps. The file is mapped, and the pages read are handed back as the walk passes them.

    reader = LogReader(path, topics={"/actor/step"})
    for topic, log_time_ns, record in reader: ...
    reader.result    # ReadResult of the walk (messages empty): complete, counts, damage, span
    """

    def __init__(self, path: str | Path, topics: set[str] | None = None) -> None:
        self.path, self.topics = Path(path), topics
        self.result = ReadResult([], False, 0, 0)

    def __iter__(self) -> Iterator[tuple[str, int, object]]:
        with self.path.open("rb") as handle:
            if handle.seek(0, io.SEEK_END) == 0:
                return
            with mmap.mmap(handle.fileno(), 0, access=mmap.ACCESS_READ) as data:
                decoders = _Decoders(self.topics)
                for found in _walk(data, decoders):
                    yield from found
                self.result = decoders.final


RELEASE_BYTES = 8 << 20
"""pages of the mapped file behind the walk are released every this many bytes"""


class _Decoders:
    """The schemas and channels seen so far, and a decoder per channel of a wanted topic."""

    def __init__(self, topics: set[str] | None) -> None:
        self.topics = topics
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.counts: dict[str, int] = {}
        self.first_ns: int | None = None
        self.last_ns: int | None = None
        self._decoders: dict[int, object] = {}
        self._protobuf = DecoderFactory()

    def copy(self) -> _Decoders:
        other = _Decoders(self.topics)
        other.schemas, other.channels = dict(self.schemas), dict(self.channels)
        return other

    def seen(self, message: Message) -> None:
        channel = self.channels.get(message.channel_id)
        topic = channel.topic if channel is not None else "?"
        self.counts[topic] = self.counts.get(topic, 0) + 1
        self.first_ns = (
            message.log_time if self.first_ns is None else min(self.first_ns, message.log_time)
        )
        self.last_ns = (
            message.log_time if self.last_ns is None else max(self.last_ns, message.log_time)
        )

    def finish(self, complete: bool, recovered: int, total: int, damaged: int) -> None:
        span = None if self.first_ns is None else (self.first_ns, self.last_ns)
        self.final = ReadResult([], complete, recovered, total, damaged, self.counts, span)

    def wanted(self, channel_id: int) -> bool:
        channel = self.channels.get(channel_id)
        return channel is not None and (self.topics is None or channel.topic in self.topics)

    def decode(self, message: Message):
        decoder = self._decoders.get(message.channel_id)
        if decoder is None:
            channel = self.channels[message.channel_id]
            if channel.message_encoding == "json":
                decoder = _decode_json
            else:
                decoder = self._protobuf.decoder_for(
                    channel.message_encoding, self.schemas.get(channel.schema_id)
                )
                if decoder is None:
                    raise ValueError(f"{channel.topic}: cannot decode {channel.message_encoding}")
            self._decoders[message.channel_id] = decoder
        return decoder(message.data)


def _decode_json(data: bytes) -> dict:
    return flatten(json.loads(data))


def _walk(data, decoders: _Decoders) -> Iterator[list]:
    """The messages of each record in turn; `decoders.finish` records how the walk ended."""
    damaged, position = 0, len(MAGIC) if data[: len(MAGIC)] == MAGIC else 0
    recovered = released = position
    while position + RECORD_HEADER_BYTES <= len(data):
        opcode = data[position]
        length = int.from_bytes(data[position + 1 : position + RECORD_HEADER_BYTES], "little")
        end = position + RECORD_HEADER_BYTES + length
        if not 1 <= opcode <= LAST_OPCODE or end > len(data):
            resume = _next_chunk(data, position + 1, decoders)
            if resume is None:
                break  # a truncated tail (or damage up to the end)
            damaged, position = damaged + 1, resume
            continue
        if opcode == FOOTER_OPCODE:
            decoders.finish(True, len(data), len(data), damaged)
            return
        try:
            found = _record_messages(data[position:end], decoders)
        except Exception:  # a chunk whose bytes were damaged: skip it, read on
            damaged, found = damaged + 1, []
        yield found
        position = recovered = end
        if position - released >= RELEASE_BYTES:
            released = _release(data, released, position)
    decoders.finish(False, recovered, len(data), damaged)


def _release(data, start: int, end: int) -> int:
    """Hand the mapped pages in [start, end) back (they are read again from the file if needed)."""
    first, last = start - start % mmap.PAGESIZE, end - end % mmap.PAGESIZE
    if last > first and hasattr(data, "madvise"):
        data.madvise(mmap.MADV_DONTNEED, first, last - first)
    return last


def _record_messages(record_bytes: bytes, decoders: _Decoders) -> list:
    """The messages of one record (a chunk holds many), registering the schemas and channels it
    defines."""
    found, records = [], []
    try:
        for record in StreamReader(io.BytesIO(record_bytes), skip_magic=True).records:
            records.append(record)
    except EndOfFile:  # the reader expects a whole file; one record ends where its bytes do
        pass
    for record in records:
        for inner in _expand(record):
            if isinstance(inner, Schema):
                decoders.schemas[inner.id] = inner
            elif isinstance(inner, Channel):
                decoders.channels[inner.id] = inner
            elif isinstance(inner, Message):
                decoders.seen(inner)
                if decoders.wanted(inner.channel_id):
                    topic = decoders.channels[inner.channel_id].topic
                    found.append((topic, inner.log_time, decoders.decode(inner)))
    return found


def _next_chunk(data, after: int, decoders: _Decoders) -> int | None:
    """The offset of the next chunk after `after` that parses and passes its CRC: where reading
    resumes past damage (a stray 0x06 byte inside other data does not pass)."""
    position = after
    while (position := data.find(bytes([CHUNK_OPCODE]), position)) != -1:
        header_end = position + RECORD_HEADER_BYTES
        length = int.from_bytes(data[position + 1 : header_end], "little")
        if header_end <= len(data) and 0 < length <= len(data) - header_end:
            try:
                _record_messages(data[position : header_end + length], decoders.copy())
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
