import numpy as np
import pytest
import torch

from l2e.common.model import L2EModel, ModelConfig, masked_policy
from l2e.explore.state import ROBOT_FEATURES, VIEWPOINT_FEATURES

TINY = ModelConfig(
    cnn_channels=(8, 8, 8, 8), image_feature_dim=16, robot_feature_dim=8, hidden_dim=16
)


def _obs(batch, k, valid, size=32, seed=0):
    g = torch.Generator().manual_seed(seed)
    mask = torch.zeros(batch, k, dtype=torch.int8)
    for b, n in enumerate(valid):
        mask[b, :n] = 1
    return {
        "image": torch.randint(0, 6, (batch, size, size), generator=g, dtype=torch.uint8),
        "robot": torch.randn(batch, ROBOT_FEATURES, generator=g),
        "viewpoints": torch.randn(batch, k, VIEWPOINT_FEATURES, generator=g) * mask.unsqueeze(2),
        "action_mask": mask,
    }


def _scores(model, obs):
    world = model.world(obs)
    return model.policy_logits(world, obs), *model.q_values(world, obs)


def test_permuting_viewpoints_permutes_scores():
    torch.manual_seed(0)
    model = L2EModel(TINY)
    obs = _obs(1, 6, [6])
    permutation = torch.tensor([3, 0, 5, 1, 4, 2])
    shuffled = dict(obs, viewpoints=obs["viewpoints"][:, permutation])
    for original, permuted in zip(_scores(model, obs), _scores(model, shuffled), strict=True):
        torch.testing.assert_close(original[:, permutation], permuted)


def test_padded_viewpoints_get_no_probability_and_no_nan():
    model = L2EModel(TINY)
    obs = _obs(3, 8, [3, 8, 0])  # the last state has no valid viewpoint at all
    logits, q1, q2 = _scores(model, obs)
    probs, log_probs = masked_policy(logits)
    assert torch.isfinite(logits).all() and torch.isfinite(log_probs).all()
    assert (probs[0, 3:] == 0).all() and probs[0, :3].sum().item() == pytest.approx(1.0)
    entropy = -(probs * log_probs).sum(dim=1)
    assert torch.isfinite(entropy).all()
    assert (q1[0, 3:] == 0).all() and (q2[0, 3:] == 0).all()
    # padding content must not matter
    noisy = dict(obs, viewpoints=obs["viewpoints"] + 5 * (1 - obs["action_mask"].unsqueeze(2)))
    torch.testing.assert_close(masked_policy(_scores(model, noisy)[0])[0], probs)


@pytest.mark.parametrize("k", [1, 2, 7, 32])
def test_any_number_of_viewpoints(k):
    model = L2EModel(TINY)
    obs = _obs(2, k, [k, max(1, k // 2)])
    logits, q1, _ = _scores(model, obs)
    assert logits.shape == q1.shape == (2, k)
    assert np.allclose(masked_policy(logits)[0].sum(dim=1).detach().numpy(), 1.0)


def test_reset_heads_keeps_the_encoder():
    model = L2EModel(TINY)
    encoder = {k: v.clone() for k, v in model.encoder.state_dict().items()}
    policy = {k: v.clone() for k, v in model.policy.state_dict().items()}
    model.reset_heads()
    for key, value in model.encoder.state_dict().items():
        assert torch.equal(value, encoder[key])
    assert any(not torch.equal(v, policy[k]) for k, v in model.policy.state_dict().items())


def test_a_network_reads_only_its_leading_viewpoint_columns():
    """Checkpoints trained on the 17 base features ignore the lookahead columns the env adds."""
    base = L2EModel(TINY)
    obs = _obs(2, 5, [5, 3])
    changed = obs["viewpoints"].clone()
    changed[:, :, base.config.viewpoint_features :] += 3.0
    for a, b in zip(_scores(base, obs), _scores(base, dict(obs, viewpoints=changed)), strict=True):
        torch.testing.assert_close(a, b)
    wide = L2EModel(ModelConfig(**{**TINY.__dict__, "viewpoint_features": VIEWPOINT_FEATURES}))
    assert not torch.allclose(
        _scores(wide, obs)[0], _scores(wide, dict(obs, viewpoints=changed))[0]
    )
    with pytest.raises(ValueError, match="viewpoint_features must be in 1..22, got 40"):
        ModelConfig(viewpoint_features=40)
