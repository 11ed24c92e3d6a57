"""Batch: the transitions every side shares, checked against the observation spec."""

import numpy as np

from l2e.common.spec import OBS_KEYS, Batch, ObservationSpec


def test_a_batch_of_spec_shaped_states_has_its_length_and_keys():
    spec = ObservationSpec(8, 4)
    states = spec.zeros(5)
    batch = Batch(
        states, np.zeros(5, np.int64), np.zeros(5, np.float32), states, np.ones(5, np.float32)
    )
    assert len(batch) == 5 and set(batch.obs) == set(OBS_KEYS) and batch.horizon is None
    spec.check(batch.next_obs, leading=len(batch))
