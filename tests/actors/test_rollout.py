"""EnvRunner: rollouts of a real env, states stored once, episodes summarized, seeds per actor."""

from dataclasses import replace

import numpy as np

from l2e.actors.actor import ExpertActor
from l2e.actors.rollout import EnvRunner
from l2e.common.messages import decode_rollout, encode_rollout
from tests.conftest import SIM


def test_a_rollout_stores_each_state_once_and_summarizes_the_episodes_that_ended():
    runner = EnvRunner(SIM, ("empty_home_1",), seed=0, actor_id=2)
    rollout = runner.collect(30, ExpertActor().act, policy_version=5, demo=True)
    assert len(rollout) == 30 and rollout.actor_id == 2 and rollout.demo
    ended = int(rollout.done.sum())
    assert len(rollout.states["image"]) == 30 + 1 + ended  # one extra state per reset
    # next_obs of a step is the next step's obs unless the episode ended there
    for t in range(29):
        if not rollout.done[t]:
            assert rollout.next_index[t] == rollout.obs_index[t + 1]
    assert len(rollout.finished) == ended
    for summary in rollout.finished:
        assert summary["policy_version"] == 5 and summary["home"] == "empty_home_1"
    decode_rollout(encode_rollout(rollout), 32, SIM.viewpoints.max_viewpoints)  # valid on the wire


def test_actors_and_episodes_start_from_different_poses():
    starts = []
    for actor_id in (0, 1):
        runner = EnvRunner(
            replace(SIM, time_budget_s=2.0), ("empty_home_1",), seed=0, actor_id=actor_id
        )
        rollout = runner.collect(4, ExpertActor().act)
        starts.append(rollout.states["robot"][0, :2])
        assert rollout.done.sum() >= 1  # 2 s budgets: episodes end inside the rollout
    assert not np.allclose(starts[0], starts[1])
