"""The Learner: SAC on a problem with a known answer, checkpoints."""

from dataclasses import replace

import numpy as np
import pytest
import torch

from l2e.learner.learner import Learner, LearnerConfig, to_tensors
from l2e.learner.sac import SACConfig
from tests.conftest import TINY, _bandit_batch


@pytest.mark.parametrize("scoring", ["mlp", "attention", "relative"])
def test_sac_learns_a_decision_with_a_known_best_viewpoint(scoring):
    k = 4
    model = replace(
        TINY, hidden_dim=64, scoring="mlp" if scoring == "mlp" else "attention", token_dim=16,
        attention_heads=2, attention_relative=scoring == "relative",
    )  # fmt: skip
    config = LearnerConfig(model=model, pretrain=False, replay_capacity=4000, threads=1,
                           sac=SACConfig(batch_size=64, reward_scale=1.0, critic_lr=1e-3, actor_lr=1e-3))  # fmt: skip
    torch.manual_seed(0)  # the initial weights: the same run every time
    learner = Learner(config, 32, k)
    rng = np.random.default_rng(0)
    learner.add(_bandit_batch(4000, k, rng)[0])
    # 400 updates: over three seeds of each head, the best viewpoint got 0.84-0.92 already at 300
    for _ in range(400):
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


def _learner(**changes):
    config = LearnerConfig(model=TINY, pretrain=False, replay_capacity=500, threads=1,
                           sac=SACConfig(batch_size=32), **changes)  # fmt: skip
    learner = Learner(config, 32, 4)
    learner.add(_bandit_batch(200, 4, np.random.default_rng(1))[0])
    return learner


def test_a_compiled_encoder_gives_the_same_updates_and_checkpoint_names():
    eager, compiled = _learner(), _learner(compile=True)
    for _ in range(3):
        a, b = eager.sac_step(), compiled.sac_step()
        for key in ("losses/qf_loss", "losses/actor_loss", "losses/entropy"):
            assert np.isclose(a[key], b[key], rtol=1e-4, atol=1e-6), key
    assert list(eager.model.state_dict()) == list(compiled.model.state_dict())
    for name, value in eager.model.state_dict().items():
        torch.testing.assert_close(compiled.model.state_dict()[name], value, rtol=1e-3, atol=1e-5)


def test_a_device_that_is_not_there_is_named():
    import pytest

    with pytest.raises(ValueError, match="learner.device must be cpu, cuda or cuda:N, got 'gpu'"):
        LearnerConfig(device="gpu")
    if not torch.cuda.is_available():
        with pytest.raises(ValueError, match="torch finds no CUDA device"):
            Learner(LearnerConfig(model=TINY, device="cuda"), 32, 4)


def test_the_cuda_learner_trains_like_the_cpu_one():
    import pytest

    if not torch.cuda.is_available():
        pytest.skip("no CUDA device here (the device check runs it on a GPU machine)")
    cpu, gpu = _learner(), _learner(device="cuda")
    for _ in range(3):
        a, b = cpu.sac_step(), gpu.sac_step()
        assert np.isclose(a["losses/qf_loss"], b["losses/qf_loss"], rtol=1e-3, atol=1e-5)
    assert all(isinstance(v, np.ndarray) for v in gpu.weights().state.values())  # host arrays
