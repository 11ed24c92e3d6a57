"""The attachment rmw_zenoh puts on every sample: sequence number, source timestamp, source GID.

`attachment_helpers.cpp` writes them with zenoh's own serializer (zenoh-ext): an int64, an
int64 and a 16-byte array, which zenoh-ext writes as a LEB128 length (16) and the bytes; 33 bytes
in all. zenoh's Python serializer writes the same bytes.
"""

from __future__ import annotations

from dataclasses import dataclass

from zenoh import ZBytes
from zenoh.ext import Int64, UInt8, ZDeserializeError, z_deserialize, z_serialize

GID_BYTES = 16


@dataclass(frozen=True)
class Attachment:
    sequence_number: int
    """per publisher, from 1"""
    source_timestamp_ns: int
    """the publisher's system clock at publication"""
    source_gid: bytes

    def encode(self) -> bytes:
        if len(self.source_gid) != GID_BYTES:
            raise ValueError(f"a GID has {GID_BYTES} bytes, got {len(self.source_gid)}")
        payload = (
            Int64(self.sequence_number),
            Int64(self.source_timestamp_ns),
            [UInt8(b) for b in self.source_gid],
        )
        return z_serialize(payload).to_bytes()

    @classmethod
    def decode(cls, data: bytes) -> Attachment:
        """ValueError for anything that is not exactly such an attachment (the network's bytes
        are untrusted)."""
        if len(data) != 8 + 8 + 1 + GID_BYTES:
            raise ValueError(f"an rmw_zenoh attachment has 33 bytes, got {len(data)}")
        try:
            sequence, stamp, source = z_deserialize(tuple[Int64, Int64, list[UInt8]], ZBytes(data))
        except (ZDeserializeError, TypeError) as error:
            raise ValueError(f"not an rmw_zenoh attachment: {error}") from None
        if len(source) != GID_BYTES:
            raise ValueError(f"an rmw_zenoh attachment's GID has 16 bytes, got {len(source)}")
        return cls(int(sequence), int(stamp), bytes(int(b) for b in source))
