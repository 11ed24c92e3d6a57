"""What crosses a process boundary: Rollout (a batch of transitions) and Weights; msgpack codec.

Arrays travel as raw bytes with dtype and shape (never `tolist()`); every message carries
SCHEMA_VERSION; decoding validates everything and raises MessageError, never anything else.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import msgpack
import numpy as np
import torch

SCHEMA_VERSION = 1
ALLOWED_DTYPES = {"uint8", "int8", "int64", "float32"}


class MessageError(ValueError):
    """A message that does not match the schema: rejected and counted, never a crash."""


@dataclass
class Weights:
    """The acting part of the model (encoder + policy head) as numpy arrays, with a version."""

    version: int
    state: dict[str, np.ndarray]


def policy_state(model) -> dict[str, np.ndarray]:
    """Encoder and policy-head parameters as float32 numpy arrays (the actor needs nothing else)."""
    return {
        k: v.detach().cpu().numpy().astype(np.float32, copy=True)
        for k, v in model.state_dict().items()
        if k.startswith(("encoder.", "policy."))
    }


def load_policy_state(model, state: dict[str, np.ndarray]) -> None:
    tensors = {k: torch.from_numpy(np.asarray(v)) for k, v in state.items()}
    missing, unexpected = model.load_state_dict(tensors, strict=False)
    missing = [k for k in missing if k.startswith(("encoder.", "policy."))]
    if missing or unexpected:
        raise MessageError(
            f"weights do not fit the model: missing {missing[:3]}, unexpected {unexpected[:3]}"
        )


def pack_array(array: np.ndarray, compress: bool = False) -> dict:
    array = np.ascontiguousarray(array)
    data = array.tobytes()
    if compress:
        data = zlib.compress(data, 1)
    return {"dtype": array.dtype.name, "shape": list(array.shape), "z": compress, "data": data}


def unpack_array(packed, name: str = "array") -> np.ndarray:
    if not isinstance(packed, dict) or not {"dtype", "shape", "data"} <= packed.keys():
        raise MessageError(f"{name}: not a packed array")
    dtype, shape, data = packed["dtype"], packed["shape"], packed["data"]
    if dtype not in ALLOWED_DTYPES:
        raise MessageError(f"{name}: dtype {dtype!r} not allowed")
    if not isinstance(shape, list) or not all(
        isinstance(s, int) and 0 <= s < 1 << 24 for s in shape
    ):
        raise MessageError(f"{name}: bad shape {shape!r}")
    if not isinstance(data, bytes):
        raise MessageError(f"{name}: data is not bytes")
    if packed.get("z"):
        try:
            data = zlib.decompressobj().decompress(data, 1 << 28)
        except zlib.error as error:
            raise MessageError(f"{name}: bad compressed data ({error})") from None
    expected = int(np.prod(shape, dtype=np.int64)) * np.dtype(dtype).itemsize
    if len(data) != expected:
        raise MessageError(f"{name}: {len(data)} bytes for shape {shape} of {dtype}")
    return np.frombuffer(data, dtype=dtype).reshape(shape)


def encode_weights(weights: Weights) -> bytes:
    return msgpack.packb(
        {
            "schema": SCHEMA_VERSION,
            "kind": "weights",
            "version": weights.version,
            "state": {k: pack_array(v) for k, v in weights.state.items()},
        },
        use_bin_type=True,
    )


def decode_weights(payload: bytes) -> Weights:
    message = _unpack(payload, "weights")
    version = message.get("version")
    state = message.get("state")
    if not isinstance(version, int) or version < 0 or not isinstance(state, dict):
        raise MessageError("weights: bad version or state")
    return Weights(
        version, {str(k): unpack_array(v, k).astype(np.float32) for k, v in state.items()}
    )


def _unpack(payload: bytes, kind: str) -> dict:
    try:
        message = msgpack.unpackb(payload, raw=False, strict_map_key=True, max_bin_len=1 << 28)
    except Exception as error:  # msgpack raises several types for garbage
        raise MessageError(f"{kind}: not msgpack ({type(error).__name__})") from None
    if not isinstance(message, dict):
        raise MessageError(f"{kind}: expected a map")
    if message.get("schema") != SCHEMA_VERSION:
        raise MessageError(f"{kind}: schema {message.get('schema')!r}, expected {SCHEMA_VERSION}")
    if message.get("kind") != kind:
        raise MessageError(f"expected a {kind} message, got {message.get('kind')!r}")
    return message
