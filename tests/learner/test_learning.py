import json
from dataclasses import replace

import numpy as np
import pytest
import torch

from l2e.actors.actor import ExpertActor
from l2e.actors.rollout import EnvRunner
from l2e.common.config import apply_overrides
from l2e.common.messages import rollout_to_batch
from l2e.common.model import obs_to_torch
from l2e.common.spec import Batch
from l2e.explore.state import VIEWPOINT_FEATURES, StateConfig
from l2e.learner.bc import BCConfig
from l2e.learner.learner import Learner, LearnerConfig, to_tensors
from l2e.learner.sac import SACConfig
from l2e.runs.run_config import RunConfig
from l2e.runs.serial import run_serial
from l2e.sim.env import SimConfig
from tests.learner.test_model import TINY

SIM = replace(SimConfig(home="empty_home_1"), state=StateConfig(image_size_px=32))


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


def _bandit_batch(n, k, rng):
    """One-step problems: the viewpoint whose feature 4 is largest pays 1, the others 0."""
    viewpoints = rng.normal(size=(n, k, VIEWPOINT_FEATURES)).astype(np.float32)
    action = rng.integers(0, k, size=n)
    best = viewpoints[:, :, 4].argmax(axis=1)
    obs = {
        "image": np.zeros((n, 32, 32), np.uint8),
        "robot": np.zeros((n, 8), np.float32),
        "viewpoints": viewpoints,
        "action_mask": np.ones((n, k), np.int8),
    }
    return Batch(
        obs, action, (action == best).astype(np.float32), obs, np.ones(n, np.float32)
    ), best


def test_sac_learns_a_decision_with_a_known_best_viewpoint():
    k = 4
    config = LearnerConfig(model=replace(TINY, hidden_dim=64), pretrain=False, replay_capacity=4000, threads=1,
                           sac=SACConfig(batch_size=64, reward_scale=1.0, critic_lr=1e-3, actor_lr=1e-3))  # fmt: skip
    learner = Learner(config, 32, k)
    rng = np.random.default_rng(0)
    learner.add(_bandit_batch(4000, k, rng)[0])
    for _ in range(600):
        metrics = learner.sac_step()
    test, best = _bandit_batch(256, k, rng)
    obs = to_tensors(test)["obs"]
    with torch.no_grad():
        probs = torch.softmax(
            learner.model.policy_logits(learner.model.world(obs), obs), dim=1
        ).numpy()
    chosen = probs[np.arange(256), best]
    assert chosen.mean() > 0.6  # far above 1/k = 0.25
    assert (probs.argmax(axis=1) == best).mean() > 0.8
    assert np.isfinite(metrics["losses/qf_loss"]) and metrics["losses/alpha"] > 0


def test_checkpoint_round_trip_gives_identical_outputs(tmp_path):
    config = LearnerConfig(
        model=TINY, pretrain=False, replay_capacity=500, sac=SACConfig(batch_size=16), threads=1
    )
    learner = Learner(config, 32, 4)
    batch, _ = _bandit_batch(200, 4, np.random.default_rng(1))
    learner.add(batch)
    for _ in range(3):
        learner.sac_step()
    path = learner.save(tmp_path / "ckpt.pt")
    restored = Learner(config, 32, 4)
    restored.load(path)
    obs = to_tensors(batch)["obs"]
    with torch.no_grad():
        for a, b in [(learner.model, restored.model), (learner.target, restored.target)]:
            wa, wb = a.world(obs), b.world(obs)
            torch.testing.assert_close(
                a.policy_logits(wa, obs), b.policy_logits(wb, obs), rtol=0, atol=0
            )
            torch.testing.assert_close(
                a.q_values(wa, obs)[0], b.q_values(wb, obs)[0], rtol=0, atol=0
            )
    assert restored.sac_updates == 3
    assert not list(tmp_path.glob("*.tmp"))  # the temp file was renamed


def test_serial_smoke_run_does_bc_and_sac_updates_and_resumes(tmp_path):
    config = apply_overrides(RunConfig(sim=SIM), {
        "learner": {"model": {"cnn_channels": [8, 8, 8, 8], "image_feature_dim": 16, "robot_feature_dim": 8,
                              "hidden_dim": 16},
                    "bc": {"demo_episodes": 1, "updates": 5, "batch_size": 16},
                    "sac": {"batch_size": 16}, "replay_capacity": 1000, "threads": 1},
        "schedule": {"sac_env_steps": 200, "epoch_env_steps": 100, "min_replay": 32, "weights_every_updates": 20,
                     "train_homes": ["empty_home_1"], "eval_homes": ["empty_home_1"], "eval_seeds": [7]},
    })  # fmt: skip
    summary = run_serial(config, tmp_path / "run", progress=False)
    assert summary["sac_updates"] >= 1 and summary["counters"]["sac_env_steps"] >= 200
    assert "holdout_agreement" in summary["bc"] and len(summary["epochs"]) == 2
    state = torch.load(tmp_path / "run" / "checkpoint.pt", weights_only=True)
    assert state["bc_updates"] == 5 and state["version"] >= 2
    assert (
        json.loads((tmp_path / "run" / "config.json").read_text())["schedule"]["sac_env_steps"]
        == 200
    )
    # an acting copy per epoch, and pick-epoch keeps the best of them
    from l2e.cli import main

    epochs = sorted((tmp_path / "run" / "epochs").glob("epoch-*.pt"))
    assert [p.name for p in epochs] == ["epoch-001.pt", "epoch-002.pt"]
    assert (
        main(
            [
                "pick-epoch",
                str(tmp_path / "run"),
                "--home",
                "empty_home_1",
                "--seeds",
                "1",
                "--temperatures",
                "1,0.5,0",
                "--temperature-seeds",
                "1",
                "--quiet",
            ]
        )
        == 0
    )
    picked = json.loads((tmp_path / "run" / "pick_epoch.json").read_text())
    assert set(picked["means"]) == {"epoch-001", "epoch-002"}
    best = torch.load(tmp_path / "run" / "epochs" / f"{picked['best']}.pt", weights_only=True)
    kept = torch.load(tmp_path / "run" / "best.pt", weights_only=True)
    assert all(torch.equal(kept["model"][k], v) for k, v in best["model"].items())
    assert picked["scores"][picked["best"]] == max(picked["scores"].values())
    assert picked["smooth"] == 1 and len(picked["scores"]) == 2
    # the second stage: each temperature on a fresh seed, the best recorded for --planner l2e
    from l2e.evaluation.policy_planner import PolicyPlanner

    means = picked["temperature_means"]
    assert set(means) == {"1", "0.5", "0"} and picked["temperature_seeds"] == [1001]
    assert means[f"{picked['temperature']:g}"] == max(means.values())
    planner = PolicyPlanner.from_checkpoint(str(tmp_path / "run" / "best.pt"), sampled=True)
    assert planner.temperature == picked["temperature"]
    # resume with a longer schedule: SAC continues from the saved counters, no new BC
    longer = apply_overrides(config, {"schedule": {"sac_env_steps": 240}})
    again = run_serial(longer, tmp_path / "run", resume=True, progress=False)
    assert "bc" not in again and again["counters"]["sac_env_steps"] >= 240
    assert again["sac_updates"] > summary["sac_updates"]


def test_export_writes_a_small_checkpoint_the_planner_loads(tmp_path):
    from l2e.cli import main
    from l2e.evaluation.policy_planner import PolicyPlanner

    config = LearnerConfig(model=TINY, pretrain=False, replay_capacity=100, threads=1)
    learner = Learner(config, 32, 4)
    full = learner.save(tmp_path / "full.pt", {"config": {"learner": {"model": {"cnn_channels": [8, 8, 8, 8],
        "image_feature_dim": 16, "robot_feature_dim": 8, "hidden_dim": 16}}, "sim": {"state": {"image_size_px": 32}}}})  # fmt: skip
    assert main(["export", str(full), str(tmp_path / "small.pt")]) == 0
    assert (tmp_path / "small.pt").stat().st_size < full.stat().st_size
    planner = PolicyPlanner.from_checkpoint(str(tmp_path / "small.pt"))
    assert planner.image_size_px == 32
    obs = to_tensors(_bandit_batch(1, 4, np.random.default_rng(0))[0])["obs"]
    observation = {k: v[0].numpy() for k, v in obs.items()}
    assert planner.select([], observation) in range(4)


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


def test_export_keeps_the_recorded_temperature(tmp_path):
    from l2e.common.policy import TEMPERATURE_KEY
    from l2e.learner.learner import acting_copy

    state = {"model": {}, "version": 3, "critic": {}, "extra": {"config": {}, TEMPERATURE_KEY: 0.5}}
    assert acting_copy(state) == {"model": {}, "version": 3,
                                  "extra": {"config": {}, TEMPERATURE_KEY: 0.5}}  # fmt: skip


def test_pick_epoch_ranks_a_plateau_over_a_lucky_snapshot():
    from l2e.cli.train import smoothed

    means = [80.0, 95.0, 78.0, 90.0, 91.0, 89.0]
    assert smoothed(means, 0) == means
    scores = smoothed(means, 1)
    assert scores[0] == (80 + 95) / 2 and scores[-1] == (91 + 89) / 2  # edges: the neighbours there
    assert max(range(6), key=scores.__getitem__) == 4  # the plateau, not the 95 between 80 and 78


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


def test_n_step_replay_holds_discounted_returns_of_a_real_episode_stream():
    config = LearnerConfig(model=TINY, pretrain=False, replay_capacity=500, threads=1,
                           sac=SACConfig(batch_size=16, n_step=3, gamma=0.9))  # fmt: skip
    learner = Learner(config, 32, SIM.viewpoints.max_viewpoints)
    runner = EnvRunner(replace(SIM, time_budget_s=20.0), ("empty_home_1",), seed=2)
    expert, rewards, dones = ExpertActor(), [], []
    for _ in range(5):  # several messages per episode, and an episode end
        batch = rollout_to_batch(runner.collect(6, expert.act))
        learner.add(batch, source=7)
        rewards += batch.reward.tolist()
        dones += batch.done.tolist()
    replay, n = learner.replay, len(learner.replay)
    assert n == len(rewards) - 2 * (not dones[-1])  # the last two wait for more steps
    end = dones.index(1.0)
    for t in range(end + 1):
        horizon = min(3, end + 1 - t)
        assert replay.horizon[t] == horizon and replay.done[t] == (t + horizon > end)
        expected = sum(0.9**k * rewards[t + k] for k in range(horizon))
        assert replay.reward[t] == pytest.approx(expected, rel=1e-5)
    assert np.isfinite(learner.sac_step()["losses/qf_loss"])


def test_temperature_candidates_are_numbers_from_zero_up():
    from l2e.cli.train import parse_temperatures

    assert parse_temperatures("1, 0.5,0,1") == [1.0, 0.5, 0.0]  # 0 is argmax; each once
    for bad in ["1,-0.5", "warm", ""]:
        with pytest.raises(ValueError, match=f"numbers >= 0 separated by commas, got '{bad}'"):
            parse_temperatures(bad)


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
