from dataclasses import replace

import msgpack
import numpy as np
import pytest

from l2e.actors.actor import ExpertActor
from l2e.actors.rollout import EnvRunner
from l2e.common.messages import (
    MessageError,
    Weights,
    decode_rollout,
    decode_weights,
    encode_rollout,
    encode_weights,
    rollout_to_batch,
)
from l2e.explore.state import StateConfig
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


def _mutations(payload: bytes, rng):
    message = msgpack.unpackb(payload)
    yield b""
    yield b"\x00" * 10
    yield payload[: len(payload) // 2]
    yield msgpack.packb({**message, "schema": 99})
    yield msgpack.packb({**message, "kind": "weights"})
    yield msgpack.packb([1, 2, 3])
    for key in ("actor_id", "action", "reward", "done", "obs_index", "states"):
        yield msgpack.packb({**message, key: "x"})
    bad = dict(message)
    bad["action"] = {
        **message["action"],
        "data": np.full(len(message["reward"]["data"]) // 4, 31, np.int64).tobytes(),
    }
    yield msgpack.packb(bad)  # masked actions
    for _ in range(1000):
        data = bytearray(payload)
        for _ in range(rng.integers(1, 20)):
            data[rng.integers(len(data))] = rng.integers(256)
        yield bytes(data[: rng.integers(1, len(data) + 1)])


def test_garbage_truncated_and_wrong_version_messages_are_rejected():
    rollout, _ = _rollout(steps=10)
    payload = encode_rollout(rollout)
    rng = np.random.default_rng(0)
    accepted = 0
    for bad in _mutations(payload, rng):
        try:
            decode_rollout(bad, 32, 32)
            accepted += 1  # a flipped byte in float data can still be a valid message
        except MessageError:
            pass
    assert accepted < 200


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
