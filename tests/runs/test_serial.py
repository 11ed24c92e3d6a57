"""`l2e train --serial`: demonstrations, BC and SAC in one process, and its resume."""

import json

import torch

from l2e.common.config import apply_overrides
from l2e.runs.run_config import RunConfig
from l2e.runs.serial import run_serial
from tests.conftest import SIM


def tiny_serial_run() -> RunConfig:
    """A serial run small enough for a test: a tiny network, one demonstration episode, a few BC
    updates, empty_home_1 for training and evaluation (each test sets its schedule's length)."""
    return apply_overrides(RunConfig(sim=SIM), {
        "learner": {"model": {"cnn_channels": [8, 8, 8, 8], "image_feature_dim": 16, "robot_feature_dim": 8,
                              "hidden_dim": 16},
                    "bc": {"demo_episodes": 1, "updates": 5, "batch_size": 16},
                    "sac": {"batch_size": 16}, "replay_capacity": 1000, "threads": 1},
        "schedule": {"weights_every_updates": 20, "train_homes": ["empty_home_1"],
                     "eval_homes": ["empty_home_1"], "eval_seeds": [7]},
    })  # fmt: skip


def test_serial_smoke_run_does_bc_and_sac_updates_and_resumes(tmp_path):
    config = apply_overrides(tiny_serial_run(), {
        "schedule": {"sac_env_steps": 200, "epoch_env_steps": 100, "min_replay": 32},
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
    # the same MCAP logs as a distributed run: inspect reads them
    from l2e.cli import main
    from l2e.common.mcaplog import read_messages

    metrics = [
        r
        for t, _, r in read_messages(tmp_path / "run" / "learner.mcap").messages
        if t == "/learner/metrics"
    ]
    assert [m["epoch"] for m in metrics] == [1, 2] and "losses/qf_loss" in metrics[-1]
    assert main(["inspect", str(tmp_path / "run")]) == 0
    # an acting copy per epoch, and pick-epoch keeps the best of them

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

    assert picked["temperature_home"] == "empty_home_1"  # --temperature-home defaults to --home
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


def test_the_tour_demonstrates_and_its_features_reach_the_trained_policy(tmp_path):
    # the tour planner's config in small: its demonstrations, BC on them, a little SAC; the
    # checkpoint reads the tour columns, and evaluating it fills them
    from l2e.evaluation.episode import evaluation_env
    from l2e.evaluation.policy_planner import PolicyPlanner

    config = apply_overrides(tiny_serial_run(), {
        "sim": {"state": {"tour_features": True}},
        "learner": {"model": {"tour_features": True}, "bc": {"expert": "tour"}},
        "schedule": {"sac_env_steps": 40, "epoch_env_steps": 40, "min_replay": 16},
    })  # fmt: skip
    summary = run_serial(config, tmp_path / "run", progress=False)
    assert summary["sac_updates"] >= 1 and "holdout_agreement" in summary["bc"]
    planner = PolicyPlanner.from_checkpoint(str(tmp_path / "run" / "checkpoint.pt"))
    assert planner.tour_in_state and planner.actor.model.config.tour_features
    assert evaluation_env("empty_home_1", planner=planner).config.state.tour_features


def test_goal_keeping_trains_into_the_checkpoint_and_plays_from_it(tmp_path):
    # actors.keep_goal reaches the actor, and the checkpoint's `l2e` plays the same rule
    from l2e.evaluation.planners import make_planner

    config = apply_overrides(tiny_serial_run(), {
        "learner": {"bc": {"updates": 2}},
        "schedule": {"sac_env_steps": 24, "epoch_env_steps": 24, "min_replay": 16},
        "actors": {"keep_goal": "preferred"},
    })  # fmt: skip
    summary = run_serial(config, tmp_path / "run", progress=False)
    assert summary["counters"]["sac_env_steps"] >= 24
    checkpoint = tmp_path / "run" / "checkpoint.pt"
    snapshot = tmp_path / "run" / "epochs" / "epoch-001.pt"
    for path in (checkpoint, snapshot):
        assert make_planner(f"l2e:{path}").keep_goal == "preferred"
    assert make_planner(f"l2e-hold:{checkpoint}").keep_goal == "reached"  # a named rule wins
    assert make_planner("l2e").keep_goal == "never"  # trained before the option: re-decides
