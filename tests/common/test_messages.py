import functools
import re
import zlib
from dataclasses import replace

import msgpack
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from l2e.actors.actor import ExpertActor
from l2e.actors.rollout import EnvRunner
from l2e.common.messages import (
    STEP_DTYPES,
    MessageError,
    Weights,
    WeightsAnnouncement,
    check_finished,
    decode_announcement,
    decode_credits,
    decode_error,
    decode_rollout,
    decode_weights,
    encode_announcement,
    encode_body,
    encode_rollout,
    encode_weights,
    pack_array,
    rollout_to_batch,
    unpack_array,
)
from l2e.explore.state import ObservationSpec, StateConfig
from l2e.sim.env import SimConfig


def _rollout(image_size_px=32, steps=70, home="empty_home_1"):
    sim = replace(SimConfig(home=home), state=StateConfig(image_size_px=image_size_px))
    runner = EnvRunner(sim, (home,), seed=0, actor_id=3)
    expert, seen = ExpertActor(), []

    def act(observation, env):
        seen.append(observation)  # the states the runner stepped from, to compare with
        return expert.act(observation, env)

    rollout = runner.collect(steps, act, policy_version=2, demo=True)
    return rollout, {"obs": seen}


def test_rollout_round_trip_and_state_sharing():
    rollout, rows = _rollout()
    # 70 steps of a 60 s episode: one reset inside, so 70 + 1 + 1 states
    assert len(rollout.states["image"]) == 72
    decoded = decode_rollout(encode_rollout(rollout), 32, 32)
    batch = rollout_to_batch(decoded)
    for t in range(70):
        for key in ("image", "viewpoints", "action_mask"):
            assert np.array_equal(batch.obs[key][t], rows["obs"][t][key])
            if (
                t < 69 and not batch.done[t]
            ):  # the next state is the one the runner stepped from next
                assert np.array_equal(batch.next_obs[key][t], rows["obs"][t + 1][key])
    assert decoded.actor_id == 3 and decoded.policy_version == 2 and decoded.demo
    assert decoded.finished and decoded.finished[0]["home"] == "empty_home_1"
    assert batch.done.sum() == 1


def test_bytes_per_transition_at_128_px():
    rollout, _ = _rollout(image_size_px=128, steps=40, home="furnished_home_2")
    assert len(encode_rollout(rollout)) / 40 <= 4096


def test_weights_round_trip_and_rejection():
    weights = Weights(5, {"encoder.w": np.arange(6, dtype=np.float32).reshape(2, 3)})
    decoded = decode_weights(encode_weights(weights))
    assert decoded.version == 5 and np.array_equal(
        decoded.state["encoder.w"], weights.state["encoder.w"]
    )
    with pytest.raises(MessageError):
        decode_weights(encode_weights(weights)[:-5])


def test_penalized_rewards_pass_and_absurd_ones_are_rejected():
    rollout, _ = _rollout(steps=10)
    penalized = replace(rollout, reward=rollout.reward - 0.5)  # a goal-switch penalty
    assert (decode_rollout(encode_rollout(penalized), 32, 32).reward < 0).any()
    for absurd in (np.inf, -5e3, 5e3):
        bad = replace(rollout, reward=np.full_like(rollout.reward, absurd))
        with pytest.raises(MessageError, match="reward"):
            decode_rollout(encode_rollout(bad), 32, 32)


def test_path_marks_pass_and_values_outside_the_palette_do_not():
    from l2e.explore.state import PATH_BIT

    sim = SimConfig(home="empty_home_1", state=StateConfig(image_size_px=32, path_in_image=True))
    runner = EnvRunner(sim, ("empty_home_1",), seed=0, actor_id=1)
    rollout = runner.collect(12, ExpertActor().act)
    assert (rollout.states["image"] & PATH_BIT).any()
    decoded = decode_rollout(encode_rollout(rollout), 32, 32)
    assert np.array_equal(decoded.states["image"], rollout.states["image"])
    for bad in (6, PATH_BIT | 6, 16):
        image = rollout.states["image"].copy()
        image[0, 0, 0] = bad
        broken = replace(rollout, states={**rollout.states, "image": image})
        with pytest.raises(MessageError, match="outside the palette"):
            decode_rollout(encode_rollout(broken), 32, 32)


# --- hostile input, one message at a time -----------------------------------------------------
@functools.cache
def _valid_message(steps: int = 6) -> dict:
    rollout, _ = _rollout(steps=steps)
    return msgpack.unpackb(encode_rollout(rollout))


@functools.cache
def crash_messages() -> dict[str, bytes]:
    """The single messages that each ended an earlier learner (issue 24), as bytes on the wire."""
    message = _valid_message()
    finished = [{**EPISODE, "explored_m2": 12.5}]
    return {
        "an action dtype that is a list": msgpack.packb(
            {**message, "action": {**message["action"], "dtype": ["int64"]}}
        ),
        "a shape whose product overflows to 0": msgpack.packb(
            {**message, "action": {"dtype": "int64", "shape": [2**23] * 3, "z": False, "data": b""}}
        ),
        "explored_m2 as text": msgpack.packb(
            {**message, "finished": [{**finished[0], "explored_m2": "lots"}]}
        ),
        "bytes in finished": msgpack.packb(
            {**message, "finished": [{**finished[0], "home": b"\xff"}]}
        ),
        "a forged episode map": msgpack.packb({**message, "finished": [{}] * 3}),
    }


EPISODE = {"actor_id": 3, "episode": 0, "home": "empty_home_1", "explored_m2": 1.0,
           "collisions": 0, "steps": 6, "policy_version": 2}  # fmt: skip


@pytest.mark.parametrize("name", list(crash_messages()))
def test_each_message_that_crashed_a_learner_is_rejected(name):
    with pytest.raises(MessageError):
        decode_rollout(crash_messages()[name], 32, 32)


def test_an_error_body_with_bytes_or_the_wrong_fields_is_rejected_and_a_good_one_kept():
    good = encode_body("error", {"actor_id": 2, "traceback": "Traceback ...\nValueError: x"})
    assert decode_error(good)["actor_id"] == 2
    for body in ({"actor_id": 2, "traceback": b"\xff"}, {"actor_id": "2", "traceback": "t"},
                 {"actor_id": 2, "traceback": "t", "extra": 1}, {"actor_id": True, "traceback": "t"}):  # fmt: skip
        with pytest.raises(MessageError):
            decode_error(encode_body("error", body))
    long = decode_error(encode_body("error", {"actor_id": 1, "traceback": "x" * 50_000}))
    assert len(long["traceback"]) == 20_000


def _field(message: dict, key: str, **changes) -> bytes:
    return msgpack.packb({**message, key: {**message[key], **changes}})


@functools.cache
def fixed_mutations() -> dict[str, tuple[bytes, str]]:
    """Invalid messages, each with the words its rejection must name."""
    message = _valid_message()
    n = len(message["reward"]["data"]) // 4
    states = message["states"]
    return {
        "empty": (b"", "not msgpack"),
        "zeros": (b"\x00" * 10, "not msgpack"),
        "truncated": (msgpack.packb(message)[:200], "not msgpack"),
        "another schema": (msgpack.packb({**message, "schema": 99}), "schema 99"),
        "schema true": (msgpack.packb({**message, "schema": True}), "schema True"),
        "another kind": (msgpack.packb({**message, "kind": "weights"}), "expected a rollout"),
        "a list": (msgpack.packb([1, 2, 3]), "expected a map"),
        "actor id as text": (msgpack.packb({**message, "actor_id": "x"}), "actor_id"),
        "actor id true": (msgpack.packb({**message, "actor_id": True}), "actor_id"),
        "negative episode": (msgpack.packb({**message, "episode": -1}), "episode"),
        "demo as a number": (msgpack.packb({**message, "demo": 1}), "demo must be true or false"),
        "action as text": (msgpack.packb({**message, "action": "x"}), "action: not a packed array"),
        "action as float32": (_field(message, "action", dtype="float32", data=b"\x00" * 4 * n), "action is float32"),
        "action as float64": (_field(message, "action", dtype="float64"), "dtype 'float64' not allowed"),
        "a masked action": (_field(message, "action", data=np.full(n, 31, np.int64).tobytes()), "masked viewpoint"),
        "an action outside the space": (_field(message, "action", data=np.full(n, 40, np.int64).tobytes()), "outside the action space"),
        "reward as int64": (_field(message, "reward", dtype="int64", data=b"\x00" * 8 * n), "reward is int64"),
        "done of 0.5": (_field(message, "done", data=np.full(n, 0.5, np.float32).tobytes()), "done must be 0 or 1"),
        "an index past the states": (_field(message, "next_index", data=np.full(n, 10**6, np.int64).tobytes()), "outside the"),
        "states missing a key": (msgpack.packb({**message, "states": {k: v for k, v in states.items() if k != "robot"}}), "states must hold"),
        "robot as int8": (msgpack.packb({**message, "states": {**states, "robot": {**states["robot"], "dtype": "int8"}}}), "bytes for shape [7, 8] of int8"),
        "a mask of 2": (msgpack.packb({**message, "states": {**states, "action_mask": {**states["action_mask"], "data": b"\x02" * len(states["action_mask"]["data"])}}}), "action_mask must be 0 or 1"),
        "a bomb": (_field(message, "reward", z=True, data=zlib.compress(b"\x00" * (1 << 24))), "inflates beyond"),
        "z as text": (_field(message, "reward", z="yes"), "z must be true or false"),
        "too many dimensions": (_field(message, "reward", shape=[1, 1, 1, 1, n]), "bad shape"),
        "more episodes than steps": (msgpack.packb({**message, "finished": [EPISODE] * 7}), "at most 6"),
        "a negative area": (msgpack.packb({**message, "finished": [{**EPISODE, "explored_m2": -1.0}]}), "explored_m2"),
        "a boolean count": (msgpack.packb({**message, "finished": [{**EPISODE, "steps": True}]}), "steps"),
        "a long home name": (msgpack.packb({**message, "finished": [{**EPISODE, "home": "h" * 300}]}), "home"),
    }  # fmt: skip


@pytest.mark.parametrize("name", list(fixed_mutations()))
def test_each_fixed_mutation_is_rejected_with_its_reason(name):
    payload, reason = fixed_mutations()[name]
    with pytest.raises(MessageError, match=re.escape(reason)):
        decode_rollout(payload, 32, 32)


def test_a_rollout_longer_than_the_runs_actors_send_is_rejected():
    payload = encode_rollout(_rollout(steps=12)[0])
    assert len(decode_rollout(payload, 32, 32, max_steps=12)) == 12
    with pytest.raises(MessageError, match="12 transitions, expected 1 to 8"):
        decode_rollout(payload, 32, 32, max_steps=8)


def test_random_byte_flips_are_rejected_or_decode_to_a_valid_rollout():
    """A flipped byte inside float data can still make a valid message; nothing else may come
    out of the decoder than MessageError or a rollout that meets the spec."""
    payload = encode_rollout(_rollout(steps=10)[0])
    rng = np.random.default_rng(0)
    accepted = 0
    for _ in range(500):
        data = bytearray(payload)
        for _ in range(rng.integers(1, 20)):
            data[rng.integers(len(data))] = rng.integers(256)
        try:
            rollout = decode_rollout(bytes(data[: rng.integers(1, len(data) + 1)]), 32, 32)
        except MessageError:
            continue
        accepted += 1
        ObservationSpec(32, 32, path_in_image=True).check(
            rollout.states, len(rollout.states["image"])
        )
        assert rollout.states["action_mask"][rollout.obs_index, rollout.action].all()
    assert accepted < 50


# a msgpack value of any shape: what a hostile peer can send
VALUES = st.recursive(
    st.none() | st.booleans() | st.integers(-(2**63), 2**64 - 1) | st.floats() | st.text(max_size=20)
    | st.binary(max_size=64),
    lambda inner: st.lists(inner, max_size=5) | st.dictionaries(st.text(max_size=12), inner, max_size=5),
    max_leaves=30,
)  # fmt: skip
KEYS = ["schema", "kind", "actor_id", "episode", "policy_version", "demo", "finished", "states",
        "obs_index", "next_index", "action", "reward", "done", "version", "state", "body"]  # fmt: skip


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(key=st.sampled_from(KEYS), value=VALUES)
def test_any_field_set_to_anything_is_rejected_or_valid(key, value):
    message = {**_valid_message(4), key: value}
    payload = msgpack.packb(message, use_bin_type=True)
    for decode in (
        lambda p: decode_rollout(p, 32, 32),
        decode_weights,
        decode_announcement,
        decode_error,
        decode_credits,
    ):
        try:
            decode(payload)
        except MessageError:
            pass


@settings(max_examples=300, deadline=None)
@given(value=VALUES)
def test_any_message_at_all_is_rejected_or_valid(value):
    payload = msgpack.packb(value, use_bin_type=True)
    for decode in (lambda p: decode_rollout(p, 32, 32), decode_weights, decode_announcement,
                   decode_error, decode_credits):  # fmt: skip
        try:
            decode(payload)
        except MessageError:
            pass


# --- the limits of one packed array and of a weights message, at their edges ----------------
def _packed(array, **fields):
    from l2e.common.messages import pack_array

    return {**pack_array(array), **fields}


def test_a_packed_array_may_have_four_axes_not_five():
    from l2e.common.messages import unpack_array

    assert unpack_array(_packed(np.zeros((1, 2, 1, 2), np.float32))).shape == (1, 2, 1, 2)
    with pytest.raises(MessageError, match="bad shape"):
        unpack_array(_packed(np.zeros((1, 1, 1, 1, 2), np.float32)))


@pytest.mark.parametrize("shape", [[-1], [True], [1 << 24], [2.0], "2"])
def test_a_shape_of_anything_but_small_counts_is_refused(shape):
    from l2e.common.messages import unpack_array

    with pytest.raises(MessageError, match="bad shape"):
        unpack_array(_packed(np.zeros(2, np.uint8), shape=shape))


def test_an_empty_axis_and_the_largest_axis_are_allowed():
    from l2e.common.messages import unpack_array

    assert unpack_array(_packed(np.zeros((0, 3), np.uint8))).shape == (0, 3)
    big = (1 << 24) - 1
    assert unpack_array(_packed(np.zeros(big, np.uint8))).shape == (big,)


def test_the_byte_budget_admits_exactly_its_size():
    from l2e.common.messages import unpack_array

    packed = _packed(np.zeros(10, np.float32))  # 40 bytes
    assert unpack_array(packed, max_bytes=40).size == 10
    with pytest.raises(MessageError, match="over the 39 allowed"):
        unpack_array(packed, max_bytes=39)


def test_compressed_data_must_inflate_to_the_shape_exactly():
    from l2e.common.messages import pack_array, unpack_array

    exact = pack_array(np.arange(10, dtype=np.uint8), compress=True)
    assert unpack_array(exact).tolist() == list(range(10))
    with pytest.raises(MessageError, match="inflates beyond"):  # inflation stops past the shape
        unpack_array({**exact, "data": zlib.compress(bytes(1000))})
    with pytest.raises(MessageError, match="11 bytes for shape"):
        unpack_array({**exact, "data": zlib.compress(bytes(11))})
    shorter = {**exact, "data": zlib.compress(bytes(9))}
    with pytest.raises(MessageError, match="9 bytes for shape"):
        unpack_array(shorter)
    for flag in (1, "yes"):
        with pytest.raises(MessageError, match="z must be true or false"):
            unpack_array({**exact, "z": flag})


def test_weights_versions_start_at_zero_and_a_message_holds_at_most_1024_tensors():
    from l2e.common.messages import MAX_WEIGHT_TENSORS

    assert MAX_WEIGHT_TENSORS == 1024
    tensor = np.zeros(1, np.float32)
    assert decode_weights(encode_weights(Weights(0, {"w": tensor}))).version == 0
    with pytest.raises(MessageError, match="bad version"):
        decode_weights(encode_weights(Weights(-1, {"w": tensor})))
    many = {f"w{k}": tensor for k in range(1024)}
    assert len(decode_weights(encode_weights(Weights(1, many))).state) == 1024
    with pytest.raises(MessageError, match="1025 tensors"):
        decode_weights(encode_weights(Weights(1, {**many, "extra": tensor})))
    with pytest.raises(MessageError, match="non-finite"):
        decode_weights(encode_weights(Weights(1, {"w": np.array([np.inf], np.float32)})))


@pytest.mark.parametrize("schema, kind, why", [(True, "weights", "schema"), (2, "weights", "schema"),
                                                (1, "rollout", "expected a weights message")])  # fmt: skip
def test_a_message_names_its_schema_and_kind_or_is_refused(schema, kind, why):
    payload = msgpack.packb({"schema": schema, "kind": kind, "version": 1, "state": {}})
    with pytest.raises(MessageError, match=why):
        decode_weights(payload)


# --- limits at their edges (mutants that survived make mutation) ------------------------------


def test_the_default_byte_budget_is_256_mib_exactly():
    def packed(shape):
        return {"dtype": "uint8", "shape": shape, "data": b""}

    with pytest.raises(MessageError, match="0 bytes for shape"):  # within budget: checked further
        unpack_array(packed([1 << 14, 1 << 14]))
    with pytest.raises(MessageError, match="over the 268435456 allowed"):
        unpack_array(packed([1 << 14, (1 << 14) + 1]))


def test_a_message_with_a_key_that_is_not_text_is_not_msgpack_we_read():
    rollout, _ = _rollout(steps=3)
    message = msgpack.unpackb(encode_rollout(rollout), raw=False)
    message[7] = "an integer key"
    with pytest.raises(MessageError, match="not msgpack"):
        decode_rollout(msgpack.packb(message, use_bin_type=True), 32, 32)


def test_a_one_step_rollout_is_accepted_and_an_empty_one_refused():
    rollout, _ = _rollout(steps=1)
    assert len(decode_rollout(encode_rollout(rollout), 32, 32)) == 1
    message = msgpack.unpackb(encode_rollout(rollout), raw=False)
    for key in ("obs_index", "next_index", "action", "reward", "done"):
        message[key] = pack_array(np.zeros(0, STEP_DTYPES[key]))
    message["finished"] = []
    with pytest.raises(MessageError, match="0 transitions"):
        decode_rollout(msgpack.packb(message, use_bin_type=True), 32, 32)


def _summary(**change):
    return {"actor_id": 1, "episode": 2, "home": "h", "explored_m2": 3.0, "collisions": 0,
            "steps": 4, "policy_version": 5, **change}  # fmt: skip


def test_episode_summaries_at_the_ends_of_their_ranges():
    largest = (1 << 62) - 1
    assert check_finished([_summary(episode=largest, explored_m2=1e5)], 1)
    assert check_finished([_summary(explored_m2=100000)], 1)  # an integer area is a number too
    for bad in (_summary(episode=1 << 62), _summary(explored_m2=1e5 + 0.5),
                _summary(explored_m2=-0.5), _summary(explored_m2=True)):  # fmt: skip
        with pytest.raises(MessageError):
            check_finished([bad], 1)


def test_credits_map_text_ids_to_non_negative_counts():
    assert decode_credits(encode_body("credits", {"epoch": 3, "consumed": {"1": 4, "2": 0}})) == (
        3, {"1": 4, "2": 0},
    )  # fmt: skip
    for consumed in ({"1": -1}, {"1": "4"}, {"1": True}, {"1": 2.0}):
        with pytest.raises(MessageError, match="consumed maps"):
            decode_credits(encode_body("credits", {"epoch": 3, "consumed": consumed}))


@pytest.mark.parametrize("version", [0, 5, (1 << 40)])
def test_an_announcement_round_trips(version):
    decoded = decode_announcement(encode_announcement(WeightsAnnouncement(version)))
    assert decoded == WeightsAnnouncement(version)


@pytest.mark.parametrize("version", [-1, True, False, "3", 2.0, None])
def test_an_announcement_of_anything_but_a_version_is_refused(version):
    payload = msgpack.packb({"schema": 1, "kind": "announce", "version": version})
    with pytest.raises(MessageError, match="non-negative integer"):
        decode_announcement(payload)


def _message(rollout):
    return msgpack.unpackb(encode_rollout(rollout), raw=False)


def _decode(message):
    return decode_rollout(msgpack.packb(message, use_bin_type=True), 32, 32)


def test_rollout_ids_below_two_to_the_62_pass_and_that_one_does_not():
    rollout, _ = _rollout(steps=2)
    for key in ("actor_id", "episode", "policy_version"):
        message = _message(rollout)
        message[key] = (1 << 62) - 1
        assert getattr(_decode(message), key) == (1 << 62) - 1
        message[key] = 1 << 62
        with pytest.raises(MessageError, match=key):
            _decode(message)


def test_a_rollout_of_one_state_passes_and_one_without_states_does_not():
    rollout, _ = _rollout(steps=2)
    message = _message(rollout)
    one = {k: pack_array(v[:1]) for k, v in rollout.states.items()}
    message["states"] = one
    for key, value in (("obs_index", [0]), ("next_index", [0]), ("action", [0]),
                       ("reward", [1.0]), ("done", [1.0])):  # fmt: skip
        message[key] = pack_array(np.array(value, STEP_DTYPES[key]))
    message["finished"] = []
    assert len(_decode(message).states["image"]) == 1
    message["states"] = {k: pack_array(v[:0]) for k, v in rollout.states.items()}
    with pytest.raises(MessageError):
        _decode(message)


def test_steps_of_unequal_lengths_or_negative_indices_are_refused():
    rollout, _ = _rollout(steps=4)
    message = _message(rollout)
    message["reward"] = pack_array(rollout.reward[:3])
    with pytest.raises(MessageError, match="reward is float32"):
        _decode(message)
    for key in ("obs_index", "next_index"):
        message = _message(rollout)
        index = getattr(rollout, key).copy()
        index[0] = -1
        message[key] = pack_array(index)
        with pytest.raises(MessageError, match=f"{key} outside"):
            _decode(message)


def test_an_episode_summary_with_a_negative_count_is_refused():
    for key in ("actor_id", "episode", "collisions", "steps", "policy_version"):
        with pytest.raises(MessageError, match=key):
            check_finished([_summary(**{key: -1})], 1)
        assert check_finished([_summary(**{key: 0})], 1)


def test_a_home_name_of_256_characters_passes_and_257_do_not():
    assert check_finished([_summary(home="h" * 256)], 1)
    with pytest.raises(MessageError, match="home must be text"):
        check_finished([_summary(home="h" * 257)], 1)
