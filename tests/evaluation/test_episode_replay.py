"""Fixed episodes replayed: the explored m2 must equal the recorded value.

Any change to the simulator, the explorer, the planners or the shipped policy that changes
behaviour fails here; update the values only knowingly, naming the change in the commit.
`l2e explore --planner l2e --home furnished_home_3 --seed 0` is a Table I episode (101.1 m2;
57.6 before a goal returned to kept its stuck clock, `--set sim.keep_returned_goal_clocks=false`,
where the policy alternated between two goals; 67.1 before the diagonal fallback too, `--set
sim.viewpoints.diagonal_fallback=false`).
"""

import pytest
import torch

from l2e.evaluation.episode import evaluation_env, run_episode
from l2e.evaluation.planners import make_planner

RECORDED = [
    ("l2e", "furnished_home_3", 0, 101.07750000000001, 200),
    ("l2e", "empty_home_1", 1, 34.995000000000005, 59),
    ("nfig", "furnished_home_1", 0, 106.65500000000002, 300),
    ("nfig", "empty_home_2", 3, 214.03750000000005, 300),
    ("nf", "furnished_home_2", 2, 71.50500000000001, 250),
    ("tour", "furnished_home_2", 1, 80.97250000000001, 250),
]


@pytest.mark.parametrize("planner, home, seed, explored_m2, decisions", RECORDED)
def test_recorded_episodes_replay_exactly(planner, home, seed, explored_m2, decisions):
    torch.set_num_threads(1)
    policy = make_planner(planner)
    result = run_episode(evaluation_env(home, planner=policy), policy, seed)
    assert (result.explored_m2, result.decisions, result.collisions) == pytest.approx(
        (explored_m2, decisions, 0), abs=1e-9
    )
