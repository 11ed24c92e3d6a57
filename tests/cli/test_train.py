"""`l2e export`, `l2e pick-epoch` and their parts."""

import numpy as np
import pytest

from l2e.learner.learner import Learner, LearnerConfig, to_tensors
from tests.conftest import TINY, _bandit_batch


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
    # the small copy acts exactly as the full checkpoint does
    original = PolicyPlanner.from_checkpoint(str(full))
    np.testing.assert_array_equal(
        planner.distribution(observation), original.distribution(observation)
    )
    assert planner.select([], observation) == original.select([], observation)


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


def test_temperature_candidates_are_numbers_from_zero_up():
    from l2e.cli.train import parse_temperatures

    assert parse_temperatures("1, 0.5,0,1") == [1.0, 0.5, 0.0]  # 0 is argmax; each once
    for bad in ["1,-0.5", "warm", ""]:
        with pytest.raises(ValueError, match=f"numbers >= 0 separated by commas, got '{bad}'"):
            parse_temperatures(bad)


def test_average_epochs_writes_the_mean_of_the_last_snapshots_for_the_planner(tmp_path):
    import torch

    from l2e.cli import main
    from l2e.evaluation.policy_planner import PolicyPlanner
    from l2e.learner.learner import epoch_snapshot

    config = LearnerConfig(model=TINY, pretrain=False, replay_capacity=100, threads=1)
    learner = Learner(config, 32, 4)
    extra = {"config": {"learner": {"model": {"cnn_channels": [8, 8, 8, 8], "image_feature_dim": 16,
             "robot_feature_dim": 8, "hidden_dim": 16}}, "sim": {"state": {"image_size_px": 32}}}}  # fmt: skip
    for epoch in range(1, 4):
        with torch.no_grad():
            for parameter in learner.model.parameters():
                parameter.add_(0.01 * epoch)
        learner.save_policy(epoch_snapshot(tmp_path, epoch), extra)
    assert main(["average-epochs", str(tmp_path), "--last", "2", "--quiet"]) == 0
    averaged = torch.load(tmp_path / "averaged.pt", weights_only=True)
    last_two = [torch.load(epoch_snapshot(tmp_path, e), weights_only=True) for e in (2, 3)]
    name = next(k for k, v in averaged["model"].items() if v.is_floating_point())
    torch.testing.assert_close(
        averaged["model"][name], (last_two[0]["model"][name] + last_two[1]["model"][name]) / 2
    )
    assert (tmp_path / "averaged.json").exists()
    planner = PolicyPlanner.from_checkpoint(str(tmp_path / "averaged.pt"))
    obs = to_tensors(_bandit_batch(1, 4, np.random.default_rng(0))[0])["obs"]
    assert planner.distribution({k: v[0].numpy() for k, v in obs.items()}).shape[-1] >= 1


def test_average_epochs_names_a_bad_value(tmp_path, capsys):
    from l2e.cli import main

    assert main(["average-epochs", str(tmp_path)]) == 2
    assert "no epochs/epoch-*.pt snapshots to average" in capsys.readouterr().err


def test_average_epochs_names_a_snapshot_that_is_not_one(tmp_path, capsys):
    from l2e.cli import main

    (tmp_path / "epochs").mkdir()
    (tmp_path / "epochs" / "epoch-001.pt").write_bytes(b"not a checkpoint")
    assert main(["average-epochs", str(tmp_path)]) == 2
    assert "epoch-001.pt: not a readable checkpoint" in capsys.readouterr().err


def _tiny_checkpoint(path):
    config = LearnerConfig(model=TINY, pretrain=False, replay_capacity=100, threads=1)
    extra = {"config": {"learner": {"model": {"cnn_channels": [8, 8, 8, 8], "image_feature_dim": 16,
             "robot_feature_dim": 8, "hidden_dim": 16}}, "sim": {"state": {"image_size_px": 32}}}}  # fmt: skip
    return Learner(config, 32, 4).save(path, extra)


def test_pick_temperature_records_the_best_temperature_in_the_checkpoint(tmp_path):
    import json

    import torch

    from l2e.cli import main
    from l2e.common.policy import TEMPERATURE_KEY
    from l2e.evaluation.policy_planner import PolicyPlanner

    path = _tiny_checkpoint(tmp_path / "best.pt")
    argv = ["pick-temperature", str(path), "--home", "empty_home_1", "--seeds", "1",
            "--temperatures", "1,0", "--first-seed", "5", "--budget-scale", "0.5", "--score", "auc",
            "--quiet"]  # fmt: skip
    assert main(argv) == 0
    summary = json.loads((tmp_path / "best.temperature.json").read_text())
    assert summary["temperature_home"] == "empty_home_1" and summary["temperature_seeds"] == [5]
    assert summary["temperature_budget_scale"] == 0.5 and summary["temperature_score"] == "auc"
    means = {float(t): m for t, m in summary["temperature_means"].items()}
    assert all(0 < m < 1 for m in means.values())  # mean coverage over the budget, not m2
    assert set(means) == {1.0, 0.0} and summary["temperature"] == max(means, key=means.get)
    recorded = torch.load(path, weights_only=True)["extra"][TEMPERATURE_KEY]
    assert recorded == summary["temperature"]
    assert PolicyPlanner.from_checkpoint(str(path), sampled=True).temperature == recorded
    # its episodes went to a journal while they were played (a cut stage goes on from it), which
    # is gone once the temperature is recorded
    assert not (tmp_path / "pick_temperature.partial.jsonl").exists()


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--temperatures", "0.5"], "at least two to choose from, got '0.5'"),
        (["--seeds", "0"], "--seeds must be at least 1, got 0"),
        (["--home", "nowhere"], "unknown home 'nowhere'"),
        (["--budget-scale", "0"], "--budget-scale must be positive, got 0.0"),
    ],
)
def test_pick_temperature_names_a_bad_value(tmp_path, capsys, extra, message):
    from l2e.cli import main

    path = _tiny_checkpoint(tmp_path / "best.pt")
    assert main(["pick-temperature", str(path), "--quiet", *extra]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "best.temperature.json").exists()


def test_pick_temperature_names_an_unknown_score(tmp_path, capsys):
    from l2e.cli import main

    path = _tiny_checkpoint(tmp_path / "best.pt")
    with pytest.raises(SystemExit) as stop:
        main(["pick-temperature", str(path), "--score", "final", "--quiet"])
    assert stop.value.code == 2
    assert "invalid choice: 'final'" in capsys.readouterr().err


def test_pick_epoch_refuses_a_bad_temperature_home_before_any_episode(tmp_path, capsys):
    from l2e.cli import main
    from l2e.learner.learner import epoch_snapshot

    config = LearnerConfig(model=TINY, pretrain=False, replay_capacity=100, threads=1)
    Learner(config, 32, 4).save_policy(epoch_snapshot(tmp_path, 1), {})
    argv = ["pick-epoch", str(tmp_path), "--temperatures", "1,0.5", "--temperature-home", "nowhere"]
    assert main(argv) == 2
    assert "unknown home 'nowhere'" in capsys.readouterr().err
    assert not (tmp_path / "best.pt").exists()


def test_the_auc_score_is_the_mean_coverage_of_the_episodes_curve():
    from l2e.cli.train import mean_scores
    from l2e.evaluation.episode import evaluation_env, run_episode
    from l2e.evaluation.planners import make_planner
    from l2e.sim.env import SimConfig

    auc = mean_scores("empty_home_1", ["nf"], [0], True, 0.5, "auc")["nf"]
    nf = make_planner("nf")
    env = evaluation_env("empty_home_1", SimConfig(time_budget_scale=0.5), nf)
    assert auc == pytest.approx(run_episode(env, nf, 0).auc) and 0 < auc < 1


def test_selection_episodes_play_the_scaled_budget():
    from l2e.cli.train import mean_scores

    short, full = (mean_scores("empty_home_1", ["nf"], [0], True, s)["nf"] for s in (0.2, 1.0))
    assert 0 < short < full


def _two_snapshots(run_dir):
    """Two epoch snapshots of a tiny untrained policy, as a run's learner writes them."""
    from l2e.learner.learner import epoch_snapshot

    config = LearnerConfig(model=TINY, pretrain=False, replay_capacity=100, threads=1)
    learner = Learner(config, 32, 4)
    extra = {"config": {"learner": {"model": {"cnn_channels": [8, 8, 8, 8], "image_feature_dim": 16,
             "robot_feature_dim": 8, "hidden_dim": 16}}, "sim": {"state": {"image_size_px": 32}}}}  # fmt: skip
    for epoch in (1, 2):
        learner.save_policy(epoch_snapshot(run_dir, epoch), extra)


def test_pick_epoch_can_rank_by_the_coverage_curve_at_a_scaled_budget(tmp_path, capsys):
    import json

    from l2e.cli import main

    _two_snapshots(tmp_path)
    argv = ["pick-epoch", str(tmp_path), "--home", "empty_home_1", "--seeds", "1", "--smooth", "0",
            "--score", "auc", "--budget-scale", "0.2", "--quiet"]  # fmt: skip
    assert main(argv) == 0
    picked = json.loads((tmp_path / "pick_epoch.json").read_text())
    assert picked["score"] == "auc" and picked["budget_scale"] == 0.2
    assert all(0 < v < 1 for v in picked["means"].values())  # AUCs, not square metres
    assert picked["means"][picked["best"]] == max(picked["means"].values())
    assert "AUC 0." in capsys.readouterr().out and (tmp_path / "best.pt").is_file()


def test_pick_epoch_refuses_a_bad_budget_or_home_before_any_episode(tmp_path, capsys):
    from l2e.cli import main

    _two_snapshots(tmp_path)
    assert main(["pick-epoch", str(tmp_path), "--budget-scale", "0"]) == 2
    assert main(["pick-epoch", str(tmp_path), "--home", "nowhere"]) == 2
    errors = capsys.readouterr().err.strip().splitlines()
    assert len(errors) == 2 and "--budget-scale must be positive, got 0" in errors[0]
    assert "nowhere" in errors[1] and not (tmp_path / "best.pt").exists()


def test_pick_epoch_plays_its_episodes_with_the_sim_settings_given(tmp_path, capsys):
    import json

    from l2e.cli import main

    _two_snapshots(tmp_path)
    argv = ["pick-epoch", str(tmp_path), "--home", "empty_home_1", "--seeds", "1", "--smooth", "0",
            "--quiet"]  # fmt: skip
    assert main(argv) == 0
    full = json.loads((tmp_path / "pick_epoch.json").read_text())
    sets = ["--set", "sim.time_budget_s=3", "--set", "sim.progress_along_path=true"]
    assert main([*argv, *sets]) == 0
    short = json.loads((tmp_path / "pick_epoch.json").read_text())
    assert short["sets"] == ["sim.time_budget_s=3", "sim.progress_along_path=true"]
    assert all(short["means"][k] < full["means"][k] for k in full["means"])  # 3 s, not 60
    assert main([*argv, "--set", "sim.no_such_field=1"]) == 2
    assert "no_such_field" in capsys.readouterr().err.strip().splitlines()[-1]
