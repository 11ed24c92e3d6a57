"""The learned policy as a planner: the shipped checkpoint, sampling, temperature, ensembles."""

import json
from dataclasses import replace
from importlib import resources

import numpy as np
import pytest
import torch

from l2e.common.model import obs_to_torch
from l2e.common.policy import DEFAULT_CHECKPOINT
from l2e.learner.learner import Learner, LearnerConfig
from l2e.sim.env import SimConfig
from tests.conftest import SIM, TINY


def test_the_shipped_policy_explores_out_of_the_box(capsys):
    from l2e.cli import main

    assert (
        main(["explore", "--planner", "l2e", "--home", "empty_home_1", "--budget", "20", "--json"])
        == 0
    )
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["explored_m2"] > 10 and result["collisions"] == 0


def test_sampled_policy_repeats_per_seed_and_greedy_is_the_argmax():
    from l2e.evaluation.episode import evaluation_env, run_episode
    from l2e.evaluation.planners import make_planner

    sampled, greedy = make_planner("l2e"), make_planner("l2e-greedy")
    assert sampled.sampled and not greedy.sampled
    env = evaluation_env("empty_home_1", SimConfig(time_budget_s=15), sampled)
    first, again = (run_episode(env, sampled, seed=4).area_curve for _ in range(2))
    assert first == again  # seeded per episode: a run repeats
    observation, _ = env.reset(seed=4)
    probabilities = greedy.actor.probabilities(observation)
    assert greedy.select(env.decision.viewpoints, observation) == int(np.argmax(probabilities))


def test_a_lower_temperature_sharpens_the_policy_and_keeps_its_ranking():
    from l2e.evaluation.episode import evaluation_env
    from l2e.evaluation.planners import make_planner

    planner = make_planner("l2e@0.25")
    assert planner.sampled and planner.temperature == 0.25
    # what model selection recorded in the shipped checkpoint
    assert make_planner("l2e").temperature == 0.5
    assert make_planner("l2e@1").temperature == 1.0  # the policy as trained
    env = evaluation_env("furnished_home_1", SimConfig(time_budget_s=15), planner)
    observation, _ = env.reset(seed=2)
    valid = observation["action_mask"] > 0
    assert valid.sum() >= 2
    plain = planner.actor.probabilities(observation)
    sharp = planner.actor.probabilities(observation, temperature=0.25)
    assert np.argmax(sharp) == np.argmax(plain) and sharp.max() > plain.max()
    assert np.allclose(sharp.sum(), 1) and np.all(sharp[~valid] == 0)
    order = np.argsort(-plain[valid], kind="stable")
    assert np.all(np.diff(sharp[valid][order]) <= 1e-9)  # the same order, only sharper
    # T 0, the limit of sharpening, is argmax: a candidate of the temperature stage like any other
    argmax = make_planner("l2e@0")
    argmax.reset(seed=5)
    assert argmax.select(env.decision.viewpoints, observation) == int(np.argmax(plain))
    for spec, message in [("l2e@-1", "temperature must be a number >= 0, got '-1'"),
                          ("l2e@warm", "got 'warm'"), ("l2e-greedy@0.5", "only the sampled")]:  # fmt: skip
        with pytest.raises(ValueError, match=message):
            make_planner(spec)


def test_the_holding_policy_keeps_its_goal_until_it_is_reached_or_gone():
    from l2e.common.policy import held_goal
    from l2e.evaluation.episode import evaluation_env, run_episode
    from l2e.evaluation.planners import make_planner

    holding, sampled = make_planner("l2e-hold@1"), make_planner("l2e@1")
    assert holding.keep_goal == "reached" and holding.sampled and holding.temperature == 1.0
    assert sampled.keep_goal == "never"
    env = evaluation_env("furnished_home_1", SimConfig(time_budget_s=60), holding)
    held = run_episode(env, holding, seed=3)
    free = run_episode(env, sampled, seed=3)
    # a switch is a decision that leaves a goal still on offer: holding never makes one
    assert held.goal_switches == 0 < free.goal_switches
    assert held.explored_m2 > 10 and held.collisions == 0
    observation, _ = env.reset(seed=3)
    holding.reset(seed=3)
    assert held_goal(observation) == -1  # no goal before the first decision
    observation, *_ = env.step(holding.select(env.decision.viewpoints, observation))
    kept = held_goal(observation)
    assert kept >= 0 and holding.select(env.decision.viewpoints, observation) == kept


def test_the_preferring_policy_leaves_its_goal_only_for_a_likelier_one():
    from l2e.common.policy import draw, held_goal
    from l2e.evaluation.episode import evaluation_env, run_episode
    from l2e.evaluation.planners import make_planner

    better, sampled = make_planner("l2e-better@1"), make_planner("l2e@1")
    assert better.keep_goal == "preferred" and better.sampled
    env = evaluation_env("furnished_home_1", SimConfig(time_budget_s=60), better)
    observation, _ = env.reset(seed=3)
    better.reset(seed=3)
    switched = kept_over_a_draw = 0
    done = False
    while not done:
        kept = held_goal(observation)
        probs = better.actor.probabilities(observation, better.temperature)
        replay = np.random.default_rng()
        replay.bit_generator.state = better.rng.bit_generator.state
        drawn = draw(probs, observation, replay)  # what the plain policy would have drawn
        choice = better.select(env.decision.viewpoints, observation)
        if kept >= 0 and choice != kept:
            assert choice == drawn and probs[choice] > probs[kept]  # left for a likelier goal
            switched += 1
        elif kept >= 0:
            kept_over_a_draw += int(drawn != kept)
        else:
            assert choice == drawn  # no goal yet: the policy's own draw
        observation, _, terminated, truncated, _ = env.step(choice)
        done = terminated or truncated
    assert switched > 0 and kept_over_a_draw > 0  # it does switch, and it does keep
    free = run_episode(env, sampled, seed=3)
    assert run_episode(env, better, seed=3).goal_switches < free.goal_switches


def test_goal_keeping_is_checked_and_ensembles_keep_it_too():
    from l2e.evaluation.planners import make_planner
    from l2e.evaluation.policy_planner import PolicyPlanner

    with pytest.raises(ValueError, match="unknown goal keeping 'always'"):
        PolicyPlanner.from_checkpoint(None, sampled=True, keep_goal="always")
    with pytest.raises(ValueError, match="only the sampled"):
        make_planner("l2e-greedy@0.5")
    shipped = resources.files("l2e") / "checkpoints" / DEFAULT_CHECKPOINT
    ensemble = make_planner(f"l2e-better:{shipped}+{shipped}")
    assert ensemble.keep_goal == "preferred" and ensemble.sampled
    assert make_planner(f"l2e-hold@0.5:{shipped}+{shipped}").keep_goal == "reached"


def test_a_checkpoint_from_another_feature_set_is_refused_with_a_clear_message(tmp_path):
    from l2e.evaluation.policy_planner import PolicyPlanner

    config = LearnerConfig(model=TINY, pretrain=False, replay_capacity=100, threads=1)
    learner = Learner(config, 32, 4)
    model_config = {"cnn_channels": [8, 8, 8, 8], "image_feature_dim": 16, "robot_feature_dim": 8,
        "hidden_dim": 16}  # fmt: skip
    path = learner.save(tmp_path / "full.pt", {"config": {"learner": {"model": model_config}}})
    state = torch.load(path, weights_only=True)
    first = state["model"]["policy.net.0.weight"]
    state["model"]["policy.net.0.weight"] = first[:, :-1]  # one viewpoint feature fewer
    torch.save(state, path)
    with pytest.raises(ValueError, match="trained with other state features"):
        PolicyPlanner.from_checkpoint(str(path))


def test_an_ensemble_averages_its_members_distributions(tmp_path):
    from l2e.evaluation.episode import evaluation_env, run_episode
    from l2e.evaluation.planners import make_planner

    config = LearnerConfig(model=TINY, pretrain=False, replay_capacity=100, threads=1)
    extra = {"config": {"learner": {"model": {"cnn_channels": [8, 8, 8, 8], "image_feature_dim": 16,
        "robot_feature_dim": 8, "hidden_dim": 16}}, "sim": {"state": {"image_size_px": 32}}}}  # fmt: skip
    paths = []
    for seed in (0, 1):  # two different random policies
        learner = Learner(replace(config, seed=seed), 32, SIM.viewpoints.max_viewpoints)
        paths.append(str(learner.save(tmp_path / f"m{seed}.pt", extra)))
    ensemble = make_planner(f"l2e@0.5:{paths[0]}+{paths[1]}")
    first, second = (make_planner(f"l2e@0.5:{path}") for path in paths)
    assert len(ensemble.members) == 2 and ensemble.image_size_px == 32
    env = evaluation_env("furnished_home_1", SimConfig(time_budget_s=10), ensemble)
    observation, _ = env.reset(seed=3)
    mean = (
        first.actor.probabilities(observation, 0.5) + second.actor.probabilities(observation, 0.5)
    ) / 2
    assert np.allclose(ensemble.probabilities(observation), mean)
    assert not np.allclose(mean, first.actor.probabilities(observation, 0.5))  # the members differ
    greedy = make_planner(f"l2e-greedy:{paths[0]}+{paths[1]}")
    assert greedy.select(env.decision.viewpoints, observation) == int(np.argmax(mean))
    once, again = (run_episode(env, ensemble, seed=4).area_curve for _ in range(2))
    assert once == again  # seeded per episode, like one policy
    with pytest.raises(ValueError, match="an empty checkpoint path"):
        make_planner(f"l2e:{paths[0]}+")
    with pytest.raises(ValueError, match="checkpoint not found: nowhere.pt"):
        make_planner(f"l2e:{paths[0]}+nowhere.pt")


def test_the_value_planner_takes_the_critics_pessimistic_argmax(tmp_path):
    from l2e.evaluation.episode import evaluation_env
    from l2e.evaluation.planners import make_planner

    learner = Learner(LearnerConfig(model=TINY, pretrain=False, replay_capacity=100, threads=1),
                      32, SIM.viewpoints.max_viewpoints)  # fmt: skip
    extra = {"config": {"learner": {"model": {"cnn_channels": [8, 8, 8, 8], "image_feature_dim": 16,
        "robot_feature_dim": 8, "hidden_dim": 16}}, "sim": {"state": {"image_size_px": 32}}}}  # fmt: skip
    path = learner.save(tmp_path / "m.pt", extra)
    planner = make_planner(f"l2e-q:{path}")
    env = evaluation_env("furnished_home_1", SimConfig(time_budget_s=10), planner)
    observation, _ = env.reset(seed=3)
    obs = obs_to_torch(observation)
    with torch.no_grad():
        q1, q2 = learner.model.q_values(learner.model.world(obs), obs)
    valid = observation["action_mask"] > 0
    pessimistic = torch.minimum(q1, q2)[0].numpy()
    assert valid.sum() > 1 and not valid.all()  # a real choice, with masked slots
    expected = int(np.argmax(np.where(valid, pessimistic, -np.inf)))
    assert planner.select(env.decision.viewpoints, observation) == expected
    assert np.array_equal(planner.distribution(observation), np.eye(len(valid))[expected])
    assert np.isinf(planner.actor.values(observation)[~valid]).all()


def test_a_checkpoint_trained_on_path_images_is_evaluated_on_them(tmp_path):
    from l2e.evaluation.episode import evaluation_env
    from l2e.evaluation.policy_planner import PolicyPlanner
    from l2e.explore.state import PATH_BIT

    config = LearnerConfig(model=replace(TINY, path_channel=True), pretrain=False, threads=1)
    learner = Learner(config, 32, 4)
    model = {k: list(v) if isinstance(v, tuple) else v for k, v in vars(config.model).items()}
    sim = {"state": {"image_size_px": 32, "path_in_image": True}}
    learner.save(tmp_path / "path.pt", {"config": {"learner": {"model": model}, "sim": sim}})
    planner = PolicyPlanner.from_checkpoint(str(tmp_path / "path.pt"))
    assert planner.path_in_image and planner.image_size_px == 32
    env = evaluation_env("empty_home_1", SimConfig(time_budget_s=10), planner)
    observation, _ = env.reset(seed=0)
    for _ in range(3):
        observation, *_ = env.step(planner.select(env.decision.viewpoints, observation))
    assert (observation["image"] & PATH_BIT).any()


def test_a_checkpoint_reads_the_clock_with_the_horizon_it_was_trained_with(tmp_path):
    """A horizon recorded in the checkpoint's config reaches the evaluation env; a checkpoint from
    before the horizon (none recorded) gets the env's default."""
    from l2e.evaluation.episode import evaluation_env
    from l2e.evaluation.policy_planner import PolicyEnsemble, PolicyPlanner
    from l2e.explore.state import StateConfig

    config = LearnerConfig(model=TINY, pretrain=False, threads=1)
    learner = Learner(config, 32, 4)
    model = {k: list(v) if isinstance(v, tuple) else v for k, v in vars(config.model).items()}
    paths = {}
    for name, state in [
        ("h120", {"time_horizon_s": 120.0}),
        ("old", {}),
        ("h60", {"time_horizon_s": 60}),
    ]:
        state = {"image_size_px": 32, **state}
        paths[name] = tmp_path / f"{name}.pt"
        learner.save(
            paths[name], {"config": {"learner": {"model": model}, "sim": {"state": state}}}
        )
    planner = PolicyPlanner.from_checkpoint(str(paths["h120"]))
    assert planner.time_horizon_s == 120.0
    env = evaluation_env("empty_home_1", SimConfig(time_budget_s=10), planner)
    assert env.config.state.time_horizon_s == 120.0
    old = PolicyPlanner.from_checkpoint(str(paths["old"]))
    assert old.time_horizon_s is None
    default = StateConfig().time_horizon_s
    assert evaluation_env("empty_home_1", SimConfig(), old).config.state.time_horizon_s == default
    with pytest.raises(ValueError, match="clock horizons"):
        PolicyEnsemble([planner, PolicyPlanner.from_checkpoint(str(paths["h60"]))])


def test_the_learned_planner_keeps_goals_as_the_checkpoint_trained(tmp_path):
    from l2e.evaluation.planners import make_planner

    config = LearnerConfig(model=TINY, pretrain=False, replay_capacity=100, threads=1)
    model = {
        "cnn_channels": [8, 8, 8, 8],
        "image_feature_dim": 16,
        "robot_feature_dim": 8,
        "hidden_dim": 16,
    }
    learner = Learner(config, 32, SIM.viewpoints.max_viewpoints)
    paths = {}
    for rule in ("never", "preferred", "reached"):
        extra = {"config": {"learner": {"model": dict(model)}, "actors": {"keep_goal": rule}}}
        paths[rule] = str(learner.save(tmp_path / f"{rule}.pt", extra))
    assert {rule: make_planner(f"l2e:{p}").keep_goal for rule, p in paths.items()} == {
        "never": "never", "preferred": "preferred", "reached": "reached"}  # fmt: skip
    assert make_planner(f"l2e:{paths['preferred']}+{paths['preferred']}").keep_goal == "preferred"
    with pytest.raises(ValueError, match=r"different goal keeping \(never, preferred\)"):
        make_planner(f"l2e:{paths['never']}+{paths['preferred']}")
    mixed = make_planner(f"l2e-hold:{paths['never']}+{paths['preferred']}")  # a named rule: one
    assert mixed.keep_goal == "reached"
    # trained with a recheck (actors.recheck_decisions): `l2e` plays it so, `l2e-hold` holds
    recheck = {"config": {"learner": {"model": dict(model)},
                          "actors": {"keep_goal": "reached", "recheck_decisions": 4}}}  # fmt: skip
    paths["recheck"] = str(learner.save(tmp_path / "recheck.pt", recheck))
    assert make_planner(f"l2e:{paths['recheck']}").keeper.recheck_decisions == 4
    assert make_planner(f"l2e-hold:{paths['recheck']}").keeper.recheck_decisions is None
    assert make_planner(f"l2e:{paths['reached']}").keeper.recheck_decisions is None
    both = make_planner(f"l2e:{paths['recheck']}+{paths['recheck']}")
    assert both.keep_goal == "reached" and both.keeper.recheck_decisions == 4
    with pytest.raises(ValueError, match=r"different goal keeping \(reached, reached/4\)"):
        make_planner(f"l2e:{paths['reached']}+{paths['recheck']}")
    bad = {"config": {"learner": {"model": dict(model)},
                      "actors": {"keep_goal": "reached", "recheck_decisions": "often"}}}  # fmt: skip
    learner.save(tmp_path / "bad.pt", bad)
    with pytest.raises(ValueError, match="recheck_decisions is not a whole number >= 1: 'often'"):
        make_planner(f"l2e:{tmp_path / 'bad.pt'}")
    broken = {"config": {"learner": {"model": dict(model)}, "actors": {"keep_goal": "maybe"}}}
    learner.save(tmp_path / "broken.pt", broken)
    with pytest.raises(ValueError, match="unknown goal keeping 'maybe'"):
        make_planner(f"l2e:{tmp_path / 'broken.pt'}")


def test_holding_with_a_recheck_sits_between_holding_and_re_deciding():
    """`l2e-hold/N`: N = 1 draws at every decision, as the re-deciding policy does (the same
    episode); a larger N switches goals less often than re-deciding, and more than holding."""
    from l2e.evaluation.episode import evaluation_env, run_episode
    from l2e.evaluation.planners import make_planner

    every, free = make_planner("l2e-hold/1@1"), make_planner("l2e@1")
    assert (
        every.keeper.recheck_decisions == 1
        and make_planner("l2e-hold@1").keeper.recheck_decisions is None
    )
    env = evaluation_env("furnished_home_1", SimConfig(time_budget_s=60), every)
    a, b = run_episode(env, every, seed=3), run_episode(env, free, seed=3)
    assert a.area_curve == b.area_curve and a.goal_switches == b.goal_switches > 0
    rechecked = run_episode(env, make_planner("l2e-hold/5@1"), seed=3)
    assert 0 < rechecked.goal_switches < b.goal_switches
    assert rechecked.collisions == 0


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("l2e/5", "only l2e-hold takes /N"),
        ("l2e-hold/0", "whole number >= 1, got '0'"),
        ("l2e-hold/two@1", "whole number >= 1, got 'two'"),
    ],
)
def test_a_bad_recheck_is_one_line_naming_it(spec, message):
    from l2e.evaluation.planners import make_planner

    with pytest.raises(ValueError, match=message):
        make_planner(spec)
