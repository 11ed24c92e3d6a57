"""Behaviour cloning: agreement with the expert on held-out demonstrations."""

from dataclasses import replace

from l2e.actors.actor import ExpertActor
from l2e.actors.rollout import EnvRunner
from l2e.common.messages import rollout_to_batch
from l2e.learner.bc import BCConfig
from l2e.learner.learner import Learner, LearnerConfig
from tests.conftest import SIM, TINY


def test_bc_agrees_with_nf_on_held_out_demonstrations():
    config = LearnerConfig(model=replace(TINY, hidden_dim=64), bc=BCConfig(batch_size=64, lr=3e-3),
                           replay_capacity=2000, threads=1)  # fmt: skip
    learner = Learner(config, 32, SIM.viewpoints.max_viewpoints)
    runner = EnvRunner(SIM, ("empty_home_1",), seed=1)
    expert = ExpertActor()
    while runner.episode < 4:
        batch = rollout_to_batch(runner.collect(1, expert.act))
        learner.add_demonstrations(batch, holdout=runner.episode >= 3)
    for _ in range(300):
        learner.bc_step()
    assert learner.holdout_agreement() >= 0.9
