"""Weight averaging of epoch snapshots: the mean of the weights, integer buffers kept, and a clear
error for snapshots that are not of one model."""

import pytest
import torch

from l2e.learner.averaging import average_snapshots


def _state(weight: list[float], table: list[int], version: int, model_config: dict | None = None):
    config = {"learner": {"model": model_config or {"hidden_dim": 16}}}
    return {"version": version, "sac_updates": 10 * version, "phase": "sac",
            "model": {"w": torch.tensor(weight, dtype=torch.float32),
                      "palette": torch.tensor(table, dtype=torch.uint8)},
            "extra": {"config": config}}  # fmt: skip


def test_the_float_weights_are_averaged_and_the_lookup_tables_kept():
    states = [_state([1.0, 2.0], [0, 5], 1), _state([3.0, 6.0], [0, 5], 2),
              _state([2.0, 1.0], [0, 5], 3)]  # fmt: skip
    averaged = average_snapshots(states)
    torch.testing.assert_close(averaged["model"]["w"], torch.tensor([2.0, 3.0]))
    assert averaged["model"]["w"].dtype == torch.float32
    assert torch.equal(averaged["model"]["palette"], torch.tensor([0, 5], dtype=torch.uint8))
    # counters from the last snapshot, and the record of how many went in
    assert averaged["version"] == 3 and averaged["sac_updates"] == 30
    assert averaged["extra"]["averaged_from"] == 3
    assert averaged["extra"]["config"] == states[-1]["extra"]["config"]
    # the inputs are left as they were
    torch.testing.assert_close(states[0]["model"]["w"], torch.tensor([1.0, 2.0]))


def test_one_snapshot_averages_to_itself():
    state = _state([0.25, -4.0], [1, 2], 7)
    averaged = average_snapshots([state])
    assert torch.equal(averaged["model"]["w"], state["model"]["w"])


@pytest.mark.parametrize(
    ("other", "message"),
    [
        (_state([1.0, 2.0], [0, 6], 1), "palette: a non-float buffer that differs"),
        (_state([1.0, 2.0, 3.0], [0, 5], 1), "w: shapes differ"),
        (_state([1.0, 2.0], [0, 5], 1, {"hidden_dim": 32}), "snapshot 0 has another model config"),
    ],
)
def test_snapshots_of_different_models_are_refused(other, message):
    with pytest.raises(ValueError, match=message):
        average_snapshots([other, _state([3.0, 6.0], [0, 5], 2)])


def test_different_weight_names_are_refused():
    other = _state([1.0, 2.0], [0, 5], 1)
    other["model"]["extra_layer"] = torch.zeros(1)
    with pytest.raises(ValueError, match="snapshot 0 has other weights than the last"):
        average_snapshots([other, _state([3.0, 6.0], [0, 5], 2)])
    with pytest.raises(ValueError, match="no snapshots"):
        average_snapshots([])
