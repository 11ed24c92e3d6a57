"""The attachment's bytes: zenoh-ext's int64, int64, then a 16-byte array with its LEB128 length,
as rmw_zenoh's attachment_helpers.cpp writes them with zenoh-cpp's serializer."""

import struct

import pytest

from l2e.ros.attachment import Attachment

GID = bytes(range(16))


def test_the_layout_is_seq_stamp_length_and_gid_little_endian():
    data = Attachment(7, 1_700_000_000_123_456_789, GID).encode()
    assert data == struct.pack("<qq", 7, 1_700_000_000_123_456_789) + b"\x10" + GID
    assert len(data) == 33


def test_decode_reads_what_encode_wrote():
    attachment = Attachment(2**40, -5, bytes(reversed(GID)))
    assert Attachment.decode(attachment.encode()) == attachment


@pytest.mark.parametrize(
    "data",
    [
        b"",
        struct.pack("<qq", 1, 2) + b"\x10" + GID[:15],  # short
        struct.pack("<qq", 1, 2) + b"\x10" + GID + b"\x00",  # long
        struct.pack("<qq", 1, 2) + b"\x0f" + GID,  # says 15 bytes
        struct.pack("<qq", 1, 2) + b"\x90" + GID,  # a length that does not end
        b"\xff" * 33,
    ],
)
def test_anything_else_is_refused(data):
    with pytest.raises(ValueError):
        Attachment.decode(data)


def test_a_gid_must_have_16_bytes():
    with pytest.raises(ValueError):
        Attachment(1, 2, b"short").encode()
