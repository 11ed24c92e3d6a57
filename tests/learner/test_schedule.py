import pytest

from l2e.learner.schedule import UpdateSchedule


def test_updates_are_owed_per_env_step_once_the_replay_is_warm():
    schedule = UpdateSchedule(updates_per_step=0.5, min_replay=100)
    assert schedule.due(sac_env_steps=400, sac_updates=0, replay_size=99) == 0
    assert schedule.due(sac_env_steps=400, sac_updates=0, replay_size=100) == 200
    assert schedule.due(sac_env_steps=400, sac_updates=150, replay_size=500) == 50
    assert schedule.due(sac_env_steps=400, sac_updates=250, replay_size=500) == 0  # ahead: none
    assert UpdateSchedule(2.0, 1).due(sac_env_steps=3, sac_updates=1, replay_size=8) == 5


@pytest.mark.parametrize("ratio, warm", [(0.0, 1), (-1.0, 1), (float("nan"), 1), (1.0, 0)])
def test_a_schedule_that_cannot_train_is_refused(ratio, warm):
    with pytest.raises(ValueError):
        UpdateSchedule(ratio, warm)
