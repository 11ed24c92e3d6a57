"""What crosses a process boundary: Rollout (a batch of transitions) and Weights; msgpack codec.

Arrays travel as raw bytes with dtype and shape (never `tolist()`); every message carries
SCHEMA_VERSION; decoding validates everything and raises MessageError, never anything else.
"""

from __future__ import annotations

import hashlib
import math
import zlib
from dataclasses import dataclass

import msgpack
import numpy as np
import torch

from l2e.common.spec import Batch, ObservationSpec
from l2e.explore.state import PATH_BIT, VIEWPOINT_PX

SCHEMA_VERSION = 1
ALLOWED_DTYPES = {"uint8", "int8", "int64", "float32"}
MAX_ARRAY_DIMS = 4
MAX_ARRAY_BYTES = 256 << 20
"""no array of a message is larger (a 4,096-state rollout of 224 px images is 205 MB)"""
MAX_WEIGHT_TENSORS = 1024
MAX_ABS_REWARD = 1000.0
"""no decision explores or costs more m2 than this (rewards are m2, less any switch penalty)"""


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


def weights_digest(state: dict[str, np.ndarray]) -> str:
    """A short SHA-256 of a policy state (names, shapes and float32 bytes, in name order): the
    learner logs it for what it serves, the actor for what its model holds after loading."""
    digest = hashlib.sha256()
    for name in sorted(state):
        array = np.ascontiguousarray(state[name], dtype=np.float32)
        digest.update(f"{name}:{array.shape};".encode())
        digest.update(array.tobytes())
    return digest.hexdigest()[:16]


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


def unpack_array(packed, name: str = "array", max_bytes: int = MAX_ARRAY_BYTES) -> np.ndarray:
    """A packed array, checked before any allocation: dtype from the allow-list, shape of plain
    ints whose product (Python ints: no overflow) stays under `max_bytes`, and compressed data
    inflated no further than that size."""
    if not isinstance(packed, dict) or not {"dtype", "shape", "data"} <= packed.keys():
        raise MessageError(f"{name}: not a packed array")
    dtype, shape, data = packed["dtype"], packed["shape"], packed["data"]
    if not isinstance(dtype, str) or dtype not in ALLOWED_DTYPES:
        raise MessageError(f"{name}: dtype {dtype!r} not allowed")
    if (
        not isinstance(shape, list)
        or len(shape) > MAX_ARRAY_DIMS
        or not all(_is_int(s) and 0 <= s < 1 << 24 for s in shape)
    ):
        raise MessageError(f"{name}: bad shape {shape!r}")
    expected = math.prod(shape) * np.dtype(dtype).itemsize
    if expected > max_bytes:
        raise MessageError(
            f"{name}: {expected} bytes for shape {shape}, over the {max_bytes} allowed"
        )
    if not isinstance(data, bytes):
        raise MessageError(f"{name}: data is not bytes")
    compressed = packed.get("z", False)
    if not isinstance(compressed, bool):
        raise MessageError(f"{name}: z must be true or false, got {compressed!r}")
    if compressed:
        inflater = zlib.decompressobj()
        try:
            data = inflater.decompress(data, expected + 1)  # never more than the shape needs
        except zlib.error as error:
            raise MessageError(f"{name}: bad compressed data ({error})") from None
        if inflater.unconsumed_tail:
            raise MessageError(f"{name}: compressed data inflates beyond shape {shape}")
    if len(data) != expected:
        raise MessageError(f"{name}: {len(data)} bytes for shape {shape} of {dtype}")
    return np.frombuffer(data, dtype=dtype).reshape(shape)


def _is_int(value) -> bool:
    """An integer, not a bool (msgpack's true is not a count)."""
    return isinstance(value, int) and not isinstance(value, bool)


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
    if not _is_int(version) or version < 0 or not isinstance(state, dict):
        raise MessageError("weights: bad version or state")
    if len(state) > MAX_WEIGHT_TENSORS:
        raise MessageError(f"weights: {len(state)} tensors, at most {MAX_WEIGHT_TENSORS}")
    arrays = {str(k): unpack_array(v, str(k)).astype(np.float32) for k, v in state.items()}
    if not all(np.isfinite(a).all() for a in arrays.values()):
        raise MessageError("weights: non-finite values")
    return Weights(version, arrays)


def _unpack(payload: bytes, kind: str) -> dict:
    try:
        message = msgpack.unpackb(payload, raw=False, strict_map_key=True, max_bin_len=1 << 28)
    except Exception as error:  # msgpack raises several types for garbage
        raise MessageError(f"{kind}: not msgpack ({type(error).__name__})") from None
    if not isinstance(message, dict):
        raise MessageError(f"{kind}: expected a map")
    if not _is_int(message.get("schema")) or message["schema"] != SCHEMA_VERSION:
        raise MessageError(f"{kind}: schema {message.get('schema')!r}, expected {SCHEMA_VERSION}")
    if not isinstance(message.get("kind"), str) or message["kind"] != kind:
        raise MessageError(f"expected a {kind} message, got {message.get('kind')!r:.40}")
    return message


@dataclass
class Rollout:
    """A batch of transitions from one actor, tagged for policy-lag measurement.

    States are stored once: transition t goes from states[obs_index[t]] to states[next_index[t]],
    so a batch of n steps carries about n + 1 states, not 2n.
    """

    actor_id: int
    episode: int
    policy_version: int
    states: dict[str, np.ndarray]
    obs_index: np.ndarray
    next_index: np.ndarray
    action: np.ndarray
    reward: np.ndarray
    done: np.ndarray
    demo: bool = False
    """True when the rule-based expert acted (behaviour-cloning data)"""
    finished: list[dict] | None = None
    """summaries of episodes that ended in this batch: episode, home, explored_m2, collisions, steps"""

    def __len__(self) -> int:
        return len(self.action)


ROLLOUT_DTYPES = {
    key: np.dtype(dtype).name for key, (_, dtype) in ObservationSpec(1, 1).shapes.items()
}
STEP_DTYPES = {
    "obs_index": "int64", "next_index": "int64", "action": "int64", "reward": "float32",
    "done": "float32",
}  # fmt: skip
"""a rollout's per-step arrays"""
MAX_ROLLOUT_STEPS = 4096


def rollout_from_rows(obs_rows: list[dict], next_rows: list[dict], **fields) -> Rollout:
    """Deduplicate states by identity (next_obs[t] is obs[t + 1] unless an episode ended)."""
    index: dict[int, int] = {}
    states: list[dict] = []

    def slot(observation: dict) -> int:
        key = id(observation)
        if key not in index:
            index[key] = len(states)
            states.append(observation)
        return index[key]

    obs_index = np.array([slot(o) for o in obs_rows], dtype=np.int64)
    next_index = np.array([slot(o) for o in next_rows], dtype=np.int64)
    stacked = {k: np.stack([s[k] for s in states]).astype(d) for k, d in ROLLOUT_DTYPES.items()}
    for key in ("action", "reward", "done"):
        fields[key] = np.asarray(fields[key], dtype=STEP_DTYPES[key])
    return Rollout(states=stacked, obs_index=obs_index, next_index=next_index, **fields)


def encode_rollout(rollout: Rollout) -> bytes:
    return msgpack.packb(
        {
            "schema": SCHEMA_VERSION,
            "kind": "rollout",
            "actor_id": rollout.actor_id,
            "episode": rollout.episode,
            "policy_version": rollout.policy_version,
            "demo": rollout.demo,
            "finished": rollout.finished or [],
            # palette images and zero-padded viewpoints compress well; the rest is small
            "states": {
                k: pack_array(v, compress=k in ("image", "viewpoints"))
                for k, v in rollout.states.items()
            },
            "obs_index": pack_array(rollout.obs_index),
            "next_index": pack_array(rollout.next_index),
            "action": pack_array(rollout.action.astype(np.int64)),
            "reward": pack_array(rollout.reward.astype(np.float32)),
            "done": pack_array(rollout.done.astype(np.float32)),
        },
        use_bin_type=True,
    )


def decode_rollout(
    payload: bytes, image_size_px: int, max_viewpoints: int, max_steps: int = MAX_ROLLOUT_STEPS
) -> Rollout:
    """Decode and validate; any problem raises MessageError naming it. `max_steps` is what the
    run's actors send (actors.steps_per_rollout): a longer rollout is not one of theirs."""
    m = _unpack(payload, "rollout")
    for key in ("actor_id", "episode", "policy_version"):
        if not _is_int(m.get(key)) or not 0 <= m[key] < 1 << 62:
            raise MessageError(
                f"rollout: {key} must be a non-negative integer, got {m.get(key)!r:.40}"
            )
    states = _decode_states(m.get("states"), ObservationSpec(image_size_px, max_viewpoints))
    steps = _decode_steps(m, states["action_mask"], min(max_steps, MAX_ROLLOUT_STEPS))
    finished = check_finished(m.get("finished", []), len(steps["action"]))
    demo = m.get("demo", False)
    if not isinstance(demo, bool):
        raise MessageError(f"rollout: demo must be true or false, got {demo!r:.40}")
    return Rollout(
        actor_id=m["actor_id"], episode=m["episode"], policy_version=m["policy_version"],
        states=states, demo=demo, finished=finished, **steps,
    )  # fmt: skip


def _decode_states(states_in, spec: ObservationSpec) -> dict[str, np.ndarray]:
    """A rollout's states: the spec's shapes and dtypes, palette images, finite features, 0/1 masks."""
    if not isinstance(states_in, dict) or set(states_in) != set(ROLLOUT_DTYPES):
        raise MessageError("rollout: states must hold image, robot, viewpoints, action_mask")
    states = {k: unpack_array(states_in[k], k) for k in ROLLOUT_DTYPES}
    count = states["image"].shape[0] if states["image"].ndim == 4 else -1
    try:
        spec.check(states, leading=count)
    except ValueError as error:
        raise MessageError(f"rollout: {error}") from None
    # a palette index, plus the path bit where the image shows the robot's path
    if count < 1 or (states["image"] & ~np.uint8(PATH_BIT)).max() > VIEWPOINT_PX:
        raise MessageError("rollout: empty states or image values outside the palette")
    if not (np.isfinite(states["robot"]).all() and np.isfinite(states["viewpoints"]).all()):
        raise MessageError("rollout: non-finite features")
    if not np.isin(states["action_mask"], (0, 1)).all():
        raise MessageError("rollout: action_mask must be 0 or 1")
    return states


def _decode_steps(m: dict, action_mask: np.ndarray, max_steps: int) -> dict[str, np.ndarray]:
    """A rollout's steps (STEP_DTYPES): indices into its states, actions valid in the state they
    were taken in, bounded finite rewards, 0/1 ends."""
    steps = {k: unpack_array(m.get(k), k) for k in STEP_DTYPES}
    n = steps["action"].shape[0] if steps["action"].ndim == 1 else -1
    if not 1 <= n <= max_steps:
        raise MessageError(f"rollout: {n} transitions, expected 1 to {max_steps}")
    for key, dtype in STEP_DTYPES.items():
        if steps[key].dtype.name != dtype or steps[key].shape != (n,):
            raise MessageError(
                f"rollout: {key} is {steps[key].dtype}{steps[key].shape}, expected {dtype}({n},)"
            )
    count, max_viewpoints = action_mask.shape
    for key in ("obs_index", "next_index"):
        if steps[key].min() < 0 or steps[key].max() >= count:
            raise MessageError(f"rollout: {key} outside the {count} states")
    action = steps["action"]
    if action.min() < 0 or action.max() >= max_viewpoints:
        raise MessageError("rollout: action outside the action space")
    if not action_mask[steps["obs_index"], action].all():
        raise MessageError("rollout: an action picks a masked viewpoint")
    reward = steps["reward"]
    # explored m2 less any goal-switch penalty (SimConfig.switch_penalty_m2)
    if not np.isfinite(reward).all() or np.abs(reward).max() > MAX_ABS_REWARD:
        raise MessageError(f"rollout: reward outside [-{MAX_ABS_REWARD:g}, {MAX_ABS_REWARD:g}]")
    if not np.isin(steps["done"], (0.0, 1.0)).all():
        raise MessageError("rollout: done must be 0 or 1")
    return steps


EPISODE_FIELDS = {
    "actor_id": int, "episode": int, "home": str, "explored_m2": float, "collisions": int,
    "steps": int, "policy_version": int,
}  # fmt: skip
"""a finished episode's summary (actors.rollout.EpisodeSummary), exactly these fields"""
MAX_TEXT_CHARS = 256
MAX_EXPLORED_M2 = 1e5


def check_finished(finished, steps: int) -> list[dict]:
    """The summaries of the episodes that ended in a rollout of `steps` steps (at most one per
    step), each with exactly EPISODE_FIELDS: typed, non-negative, finite, short."""
    if not isinstance(finished, list) or len(finished) > steps:
        raise MessageError(f"rollout: finished must be a list of at most {steps} summaries")
    for summary in finished:
        if not isinstance(summary, dict) or set(summary) != set(EPISODE_FIELDS):
            raise MessageError(f"rollout: a finished summary must hold {sorted(EPISODE_FIELDS)}")
        for key, kind in EPISODE_FIELDS.items():
            value = summary[key]
            if kind is int and not (_is_int(value) and 0 <= value < 1 << 62):
                raise MessageError(f"rollout: finished {key} must be a non-negative integer")
            if kind is float and not (
                isinstance(value, int | float)
                and not isinstance(value, bool)
                and 0 <= value <= MAX_EXPLORED_M2
            ):
                raise MessageError(
                    f"rollout: finished {key} must be a number in [0, {MAX_EXPLORED_M2:g}]"
                )
            if kind is str and not (isinstance(value, str) and len(value) <= MAX_TEXT_CHARS):
                raise MessageError(
                    f"rollout: finished {key} must be text of at most {MAX_TEXT_CHARS} characters"
                )
    return finished


MAX_TRACEBACK_CHARS = 20_000


def decode_error(payload: bytes) -> dict:
    """An actor's last words: its id and a traceback (text, cut to MAX_TRACEBACK_CHARS)."""
    body = decode_body(payload, "error")
    actor_id, text = body.get("actor_id"), body.get("traceback")
    if (
        not _is_int(actor_id)
        or actor_id < 0
        or not isinstance(text, str)
        or set(body) != {"actor_id", "traceback"}
    ):
        raise MessageError("error: expected actor_id (an integer) and traceback (text)")
    return {"actor_id": actor_id, "traceback": text[-MAX_TRACEBACK_CHARS:]}


def decode_credits(payload: bytes) -> tuple[int, dict[str, int]]:
    """A learner's credits: its epoch and the rollouts it took per actor id."""
    body = decode_body(payload, "credits")
    epoch, consumed = body.get("epoch"), body.get("consumed")
    if not _is_int(epoch) or not isinstance(consumed, dict):
        raise MessageError("credits: expected an integer epoch and a consumed map")
    if not all(isinstance(k, str) and _is_int(v) and v >= 0 for k, v in consumed.items()):
        raise MessageError("credits: consumed maps actor ids to counts")
    return epoch, consumed


def rollout_to_batch(rollout: Rollout):
    """The replay buffer's Batch view of a rollout (states expanded by index)."""
    return Batch(
        obs={k: v[rollout.obs_index] for k, v in rollout.states.items()},
        action=rollout.action,
        reward=rollout.reward,
        next_obs={k: v[rollout.next_index] for k, v in rollout.states.items()},
        done=rollout.done,
    )


@dataclass
class WeightsAnnouncement:
    """Small message: a new weights version is available from the learner's queryable."""

    version: int


def encode_announcement(a: WeightsAnnouncement) -> bytes:
    return msgpack.packb({"schema": SCHEMA_VERSION, "kind": "announce", "version": a.version})


def decode_announcement(payload: bytes) -> WeightsAnnouncement:
    m = _unpack(payload, "announce")
    version = m.get("version")
    if not isinstance(version, int) or isinstance(version, bool) or version < 0:
        raise MessageError(f"announce: version must be a non-negative integer, got {version!r}")
    return WeightsAnnouncement(version)


def encode_body(kind: str, body: dict) -> bytes:
    """Small status and error messages (still msgpack, still versioned)."""
    return msgpack.packb({"schema": SCHEMA_VERSION, "kind": kind, "body": body})


def decode_body(payload: bytes, kind: str) -> dict:
    body = _unpack(payload, kind).get("body")
    if not isinstance(body, dict):
        raise MessageError(f"{kind}: body must be a map")
    return body
