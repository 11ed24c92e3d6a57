from dataclasses import replace

import numpy as np
import pytest
import torch

from l2e.common.model import L2EModel, ModelConfig, masked_policy
from l2e.explore.state import PATH_BIT, POSITION_COLUMNS
from tests.conftest import TINY, _obs

TINY_ATTENTION = replace(TINY, scoring="attention", token_dim=8, attention_heads=2)
TINY_RELATIVE = replace(TINY_ATTENTION, attention_relative=True)
BOTH = pytest.mark.parametrize(
    "config", [TINY, TINY_ATTENTION, TINY_RELATIVE], ids=["mlp", "attention", "relative"]
)


def _scores(model, obs):
    world = model.world(obs)
    return model.policy_logits(world, obs), *model.q_values(world, obs)


@BOTH
def test_permuting_viewpoints_permutes_scores(config):
    torch.manual_seed(0)
    model = L2EModel(config)
    obs = _obs(1, 6, [6])
    permutation = torch.tensor([3, 0, 5, 1, 4, 2])
    shuffled = dict(obs, viewpoints=obs["viewpoints"][:, permutation])
    for original, permuted in zip(_scores(model, obs), _scores(model, shuffled), strict=True):
        torch.testing.assert_close(original[:, permutation], permuted)


@BOTH
def test_padded_viewpoints_get_no_probability_and_no_nan(config):
    model = L2EModel(config)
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


@BOTH
def test_more_padding_slots_change_no_score(config):
    # the attention head cuts the slots that are padding in the whole batch: the scores of the
    # valid viewpoints must be those of the same states with fewer padding slots
    torch.manual_seed(0)
    model = L2EModel(config)
    obs = _obs(3, 5, [5, 2, 0])
    padded = {key: value.clone() for key, value in obs.items()}
    padded["viewpoints"] = torch.cat(
        [obs["viewpoints"], torch.randn(3, 27, obs["viewpoints"].shape[2])], 1
    )
    padded["action_mask"] = torch.cat(
        [obs["action_mask"], torch.zeros(3, 27, dtype=obs["action_mask"].dtype)], 1
    )
    for few, many in zip(_scores(model, obs), _scores(model, padded), strict=True):
        assert many.shape == (3, 32)
        torch.testing.assert_close(many[:, :5], few)
    # and the padded slots themselves score 0 (masked logits: MASKED_LOGIT)
    q_many = _scores(model, padded)[1]
    assert (q_many[:, 5:] == 0).all()


@BOTH
@pytest.mark.parametrize("k", [1, 2, 7, 32])
def test_any_number_of_viewpoints(k, config):
    model = L2EModel(config)
    obs = _obs(2, k, [k, max(1, k // 2)])
    logits, q1, _ = _scores(model, obs)
    assert logits.shape == q1.shape == (2, k)
    assert np.allclose(masked_policy(logits)[0].sum(dim=1).detach().numpy(), 1.0)


@pytest.mark.parametrize(
    "config, sees_others", [(TINY, False), (TINY_ATTENTION, True), (TINY_RELATIVE, True)]
)
def test_only_the_attention_head_scores_a_viewpoint_by_the_others(config, sees_others):
    torch.manual_seed(0)
    model = L2EModel(config)
    obs = _obs(1, 4, [4])
    moved = obs["viewpoints"].clone()
    moved[0, 2] += 1.0  # another viewpoint changes; viewpoint 0 stays as it is
    before = model.q_values(model.world(obs), obs)[0][0, 0]
    after = model.q_values(model.world(obs), dict(obs, viewpoints=moved))[0][0, 0]
    assert bool((before - after).abs() > 1e-6) == sees_others


def _scores_through_torch_transformer(head, world, viewpoints, mask):
    """The attention head's scores through torch's own nn.TransformerEncoder forward on all K
    slots, padded tokens included: what the head's packed computation must equal"""
    tokens = head.embed(head.inputs(viewpoints, world.local))
    tokens = tokens + head.world(world.vector).unsqueeze(1)
    ignored = ~mask
    ignored[:, 0] &= mask.any(dim=1)
    if head.pair_bias is None:
        tokens = head.attention(tokens, src_key_padding_mask=ignored)
    else:
        tokens = head.attention(tokens, mask=head._pair_mask(viewpoints, ignored).flatten(0, 1))
    return head.score(tokens).squeeze(2).masked_fill(~mask, 0.0)


@pytest.mark.parametrize("config", [TINY_ATTENTION, TINY_RELATIVE], ids=["attention", "relative"])
def test_packed_attention_equals_torch_transformer_in_scores_and_gradients(config):
    torch.manual_seed(0)
    model = L2EModel(config)
    obs = _obs(4, 7, [7, 3, 0, 5])
    world = model.world(obs)
    mask = obs["action_mask"].bool()
    packed = model.qf1(world, obs["viewpoints"], mask)
    reference = _scores_through_torch_transformer(model.qf1, world, obs["viewpoints"], mask)
    torch.testing.assert_close(packed, reference)
    grads = torch.autograd.grad(
        packed.square().sum(), list(model.qf1.parameters()), allow_unused=True
    )
    expected = torch.autograd.grad(
        reference.square().sum(), list(model.qf1.parameters()), allow_unused=True
    )
    for got, want in zip(grads, expected, strict=True):
        if want is None:
            assert got is None or not got.any()
        else:
            torch.testing.assert_close(got, want)


def test_the_relative_bias_reads_pair_offsets_not_where_the_robot_is():
    torch.manual_seed(0)
    head = L2EModel(TINY_RELATIVE).policy
    obs = _obs(2, 5, [5, 3])
    ignored = ~obs["action_mask"].bool()
    mask = head._pair_mask(obs["viewpoints"], ignored)
    assert mask.shape == (2, TINY_RELATIVE.attention_heads, 5, 5)
    # padded keys are never attended to; every other entry is a finite bias
    per_state = mask
    assert torch.isneginf(per_state[1, :, :, 3:]).all()
    assert torch.isfinite(per_state[0]).all() and torch.isfinite(per_state[1, :, :, :3]).all()
    # the robot moving by the same offset from every viewpoint leaves the pairs as they are
    shifted = obs["viewpoints"].clone()
    shifted[..., 0] += 0.4
    shifted[..., 1] -= 0.2
    torch.testing.assert_close(head._pair_mask(shifted, ignored), mask)
    # and one viewpoint moving changes its pairs' bias
    moved = obs["viewpoints"].clone()
    moved[0, 2, 0] += 0.5
    assert not torch.allclose(head._pair_mask(moved, ignored)[0], mask[0])


def test_attention_settings_are_checked():
    with pytest.raises(ValueError, match="unknown scoring 'transformer'"):
        ModelConfig(scoring="transformer")
    with pytest.raises(ValueError, match="multiple of attention_heads"):
        ModelConfig(scoring="attention", token_dim=10, attention_heads=4)
    with pytest.raises(ValueError, match="at least 1"):
        ModelConfig(scoring="attention", attention_layers=0)
    with pytest.raises(ValueError, match="attention_relative needs scoring 'attention'"):
        ModelConfig(attention_relative=True)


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
    all_features = POSITION_COLUMNS.start  # the position columns are no features
    wide = L2EModel(ModelConfig(**{**TINY.__dict__, "viewpoint_features": all_features}))
    assert not torch.allclose(
        _scores(wide, obs)[0], _scores(wide, dict(obs, viewpoints=changed))[0]
    )
    with pytest.raises(ValueError, match="viewpoint_features must be in 1..22, got 40"):
        ModelConfig(viewpoint_features=40)


def test_local_features_are_the_encoder_maps_at_each_viewpoint():
    config = ModelConfig(**{**TINY.__dict__, "local_features": True})
    model = L2EModel(config)
    obs = _obs(2, 4, [4, 2], size=32)
    # stage 0 is 8 x 8 at 32 px: put each viewpoint at the centre of one of its cells
    cells = torch.tensor([[[1, 2], [7, 0], [3, 3], [5, 6]], [[0, 0], [6, 7], [0, 0], [0, 0]]])
    obs["viewpoints"][..., POSITION_COLUMNS] = (cells.float() + 0.5) / 8
    world = model.world(obs)
    assert world.local.shape == (2, 4, config.local_dim)
    rgb = model.encoder.palette[obs["image"][:, 0].long()].permute(0, 3, 1, 2)
    stage0 = torch.relu(model.encoder.image.stages[0](rgb))
    for b, k in [(0, 0), (0, 1), (0, 3), (1, 1)]:
        r, c = cells[b, k]
        torch.testing.assert_close(world.local[b, k, :8], stage0[b, :, r, c])
    # a viewpoint's score moves with its own position only, and scores still permute
    moved = obs["viewpoints"].clone()
    moved[0, 2, POSITION_COLUMNS] = torch.tensor([0.9, 0.1])
    before, after = _scores(model, obs)[0], _scores(model, dict(obs, viewpoints=moved))[0]
    assert before[0, 2] != after[0, 2]
    torch.testing.assert_close(before[:, [0, 1, 3]], after[:, [0, 1, 3]])
    permutation = torch.tensor([2, 0, 3, 1])
    one = {key: value[:1] for key, value in obs.items()}
    shuffled = dict(one, viewpoints=one["viewpoints"][:, permutation])
    torch.testing.assert_close(_scores(model, one)[0][:, permutation], _scores(model, shuffled)[0])
    with pytest.raises(
        ValueError, match="local_features and path_channel need encoder 'small_cnn'"
    ):
        ModelConfig(encoder="efficientnet_b0", local_features=True)


def test_the_path_channel_reads_the_path_bit_and_other_networks_ignore_it():
    from l2e.explore.state import PATH_BIT

    obs = _obs(2, 4, [4, 3])
    obs["image"] = obs["image"] % 6  # plain palette indices
    marked = dict(
        obs,
        image=obs["image"]
        | torch.tensor(PATH_BIT, dtype=torch.uint8)
        * (torch.rand(obs["image"].shape, generator=torch.Generator().manual_seed(1)) < 0.2).to(
            torch.uint8
        ),
    )
    plain = L2EModel(TINY)
    for a, b in zip(_scores(plain, obs), _scores(plain, marked), strict=True):
        torch.testing.assert_close(a, b)
    reading = L2EModel(ModelConfig(**{**TINY.__dict__, "path_channel": True}))
    assert not torch.allclose(_scores(reading, obs)[0], _scores(reading, marked)[0])


def test_the_efficientnet_encoder_scores_viewpoints():
    """The paper's backbone behind the same interface (skipped without the `effnet` extra)."""
    pytest.importorskip("efficientnet_pytorch")
    model = L2EModel(ModelConfig(encoder="efficientnet_b0"))
    obs = _obs(2, 4, [4, 3], size=64)
    logits = _scores(model, obs)[0]
    assert logits.shape == (2, 4) and torch.isfinite(logits[0]).all()


def test_the_tour_columns_reach_only_a_network_that_reads_them():
    from l2e.explore.state import TOUR_COLUMNS

    obs = _obs(2, 4, [4, 3])
    obs["viewpoints"][..., TOUR_COLUMNS] = 0.0
    moved = dict(obs, viewpoints=obs["viewpoints"].clone())
    moved["viewpoints"][0, 1, TOUR_COLUMNS] = torch.tensor([0.3, 0.8])
    plain = L2EModel(TINY)
    for a, b in zip(_scores(plain, obs), _scores(plain, moved), strict=True):
        torch.testing.assert_close(a, b)
    reading = L2EModel(ModelConfig(**{**TINY.__dict__, "tour_features": True}))
    before, after = _scores(reading, obs)[0], _scores(reading, moved)[0]
    assert not torch.allclose(before[0, 1], after[0, 1])
    torch.testing.assert_close(before[1], after[1])  # the other state is untouched


def test_the_split_first_layer_scores_as_the_plain_one_on_whole_rows():
    # the world's part of the first layer is applied once per state; on [world, viewpoint] rows
    # through the unsplit layers the scores are the same
    model = L2EModel(ModelConfig(**{**TINY.__dict__, "tour_features": True}))
    obs = _obs(3, 5, [5, 2, 4])
    world = model.world(obs)
    mask = obs["action_mask"].bool()
    b, s = mask.nonzero(as_tuple=True)
    from l2e.explore.state import TOUR_COLUMNS

    head = model.qf1
    rows = torch.cat([world.vector[b], obs["viewpoints"][b, s, : head.inputs.viewpoint_features],
                      obs["viewpoints"][b, s, TOUR_COLUMNS]], dim=1)  # fmt: skip
    plain = head.net(rows).squeeze(1)
    torch.testing.assert_close(head(world, obs["viewpoints"], mask)[b, s], plain)


def test_the_palette_lookup_gives_the_colours_of_the_palette():
    from l2e.explore.state import PALETTE_MASK, PALETTE_RGB, PATH_BIT

    encoder = L2EModel(TINY).encoder
    pixels = torch.randint(0, len(PALETTE_RGB), (2, 1, 16, 16), dtype=torch.uint8)
    pixels[0, 0, :4] |= PATH_BIT  # the path bit does not change the colour
    seen = {}

    def record(rgb, positions):
        seen["rgb"] = rgb
        return torch.zeros(2, TINY.image_feature_dim), None

    encoder.image.forward = record
    encoder(pixels, torch.zeros(2, 8))
    expected = (
        torch.tensor(PALETTE_RGB, dtype=torch.float32)[pixels.long().squeeze(1) & PALETTE_MASK]
        / 255
    )
    torch.testing.assert_close(seen["rgb"], expected.permute(0, 3, 1, 2), rtol=0, atol=0)


@pytest.mark.parametrize("path_channel", [False, True])
def test_colours_computed_once_serve_another_network_of_the_same_config(path_channel):
    """sac_losses gives the target network the online one's colours of s': the same features."""
    config = replace(TINY, path_channel=path_channel)
    online, target = L2EModel(config), L2EModel(config)
    obs = _obs(3, 5, [5, 2, 1])
    obs["image"][0, 0, :3] |= PATH_BIT  # a path to read where there is a path channel
    colours = online.encoder.colours(obs["image"])
    assert colours.shape[1] == 3 + path_channel
    for model in (online, target):
        own, shared = model.world(obs), model.world(obs, colours)
        assert torch.equal(own.vector, shared.vector)


def test_the_spatial_max_is_amax_in_values_and_gradients_ties_included():
    from l2e.common.model import spatial_max

    # a channels-last map as the convolutions give it, quantized so that many cells tie for the
    # max (a uniform stretch of the map does): amax shares the gradient among them equally
    x = (torch.rand(4, 16, 6, 6) * 4).round().to(memory_format=torch.channels_last)
    x[0, 0] = 0.0  # a dead channel: every cell ties
    x.requires_grad_()
    grad = torch.randn(4, 16)
    expected = torch.autograd.grad(x.amax(dim=(2, 3)), x, grad)[0]
    got = torch.autograd.grad(spatial_max(x), x, grad)[0]
    assert torch.equal(spatial_max(x), x.amax(dim=(2, 3)))
    assert torch.equal(got, expected)
    assert got.is_contiguous(memory_format=torch.channels_last)


def test_slot_rows_are_the_indexed_slots_in_values_and_gradients():
    from l2e.common.model import slot_rows

    x = torch.randn(3, 5, 4, requires_grad=True)
    b, s = torch.tensor([0, 0, 1, 2, 2]), torch.tensor([1, 4, 0, 2, 3])
    rows = slot_rows(x, b * 5 + s)
    assert torch.equal(rows, x[b, s])
    grad = torch.randn(5, 4)
    assert torch.equal(
        torch.autograd.grad(rows, x, grad)[0], torch.autograd.grad(x[b, s], x, grad)[0]
    )
