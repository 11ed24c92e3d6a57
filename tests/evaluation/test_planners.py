"""Planners by name, as the command line gives them."""

import pytest

from l2e.evaluation.planners import make_planner
from l2e.evaluation.policy_planner import PolicyPlanner
from l2e.explore.planners import NearestFrontierInformationGain, RandomSample


def test_names_make_the_planners():
    assert make_planner("nf").name == "nf" and isinstance(make_planner("rs"), RandomSample)
    nfig = make_planner("nfig:2.5")
    assert isinstance(nfig, NearestFrontierInformationGain) and nfig.lambda_m == 2.5
    shipped = make_planner("l2e@0.5")
    assert isinstance(shipped, PolicyPlanner) and shipped.sampled and shipped.temperature == 0.5
    assert not make_planner("l2e-greedy").sampled and make_planner("l2e-q").by_value


@pytest.mark.parametrize(
    "spec, message",
    [
        ("nff", "unknown planner 'nff'; did you mean 'nf'"),
        ("nfig:abc", "planner 'nfig:abc': lambda must be a number >= 0, got 'abc'"),
        ("nfig:-5", "planner 'nfig:-5': lambda must be a number >= 0, got '-5'"),
        ("nfig:nan", "planner 'nfig:nan': lambda must be a number >= 0, got 'nan'"),
        ("nf@2", "only the sampled policy has a temperature"),
        ("l2e@-1", "temperature must be a number >= 0, got '-1'"),
        ("l2e:a+", "an empty checkpoint path"),
        ("l2e:missing.pt", "checkpoint not found: missing.pt"),
    ],
)
def test_bad_planner_specs_are_named(spec, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        make_planner(spec)
