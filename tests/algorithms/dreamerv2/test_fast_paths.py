"""The faster formulations compute what the plain ones do: fused heads, straight-through one-hot,
the imagination's shared features."""

from __future__ import annotations

import torch
import torch.nn.functional as F

from auv_ray.algorithms.dreamerv2 import DreamerV2Config
from auv_ray.algorithms.dreamerv2.distributions import OneHotStraightThrough
from auv_ray.algorithms.dreamerv2.dreamer_model import DreamerV2Model
from auv_ray.algorithms.dreamerv2.networks.heads import ScalarHead, _row_matrix, scalar_heads

from ._model_inputs import BOX_ACTIONS, VECTOR_SPACE


def _heads(seed: int, count: int, layers: int = 2) -> list[ScalarHead]:
    torch.manual_seed(seed)
    return [ScalarHead(12, 8, layers) for _ in range(count)]


def test_fused_heads_match_separate_heads_in_values_and_gradients():
    heads = _heads(0, 3)
    features = torch.randn(5, 4, 12, requires_grad=True)
    weights = torch.randn(3, 5, 4)
    fused = scalar_heads(heads, features)
    fused_loss = sum((w * out).sum() for w, out in zip(weights, fused, strict=True))
    fused_grads = torch.autograd.grad(
        fused_loss, [features, *[p for h in heads for p in h.parameters()]]
    )
    separate = [head(features) for head in heads]
    separate_loss = sum((w * out).sum() for w, out in zip(weights, separate, strict=True))
    separate_grads = torch.autograd.grad(
        separate_loss, [features, *[p for h in heads for p in h.parameters()]]
    )
    for got, want in zip(fused, separate, strict=True):
        assert got.shape == (5, 4)
        torch.testing.assert_close(got, want, rtol=1e-5, atol=1e-6)
    for got, want in zip(fused_grads, separate_grads, strict=True):
        torch.testing.assert_close(got, want, rtol=1e-5, atol=1e-6)


def test_fused_heads_on_a_strided_view_and_with_frozen_heads():
    heads = _heads(1, 2)
    for p in heads[1].parameters():
        p.requires_grad_(False)
    base = torch.randn(6, 5, 12, requires_grad=True)
    view = base[:, 1:]  # not contiguous
    reward, frozen = scalar_heads(heads, view)
    torch.testing.assert_close(frozen, heads[1](view), rtol=1e-5, atol=1e-6)
    (reward.sum() + frozen.sum()).backward()
    assert all(p.grad is None for p in heads[1].parameters())
    assert all(p.grad is not None for p in heads[0].parameters())
    assert base.grad[:, 0].abs().sum() == 0 and base.grad[:, 1:].abs().sum() > 0


def test_heads_read_time_major_features_in_memory_order_without_a_copy():
    heads = _heads(2, 2)
    stored_T_N = torch.randn(4, 5, 12, requires_grad=True)
    features_N_T = stored_T_N.transpose(0, 1)  # as the imagined trajectory is stored
    block_N_T = features_N_T[:, :-1]  # its first T − 1 steps, as the critic reads them
    matrix, unflatten = _row_matrix(block_N_T)
    assert matrix.data_ptr() == stored_T_N.data_ptr()
    assert matrix.shape == (15, 12)
    torch.testing.assert_close(unflatten(matrix), block_N_T)
    contiguous_N_T = features_N_T.detach().contiguous().requires_grad_(True)
    for view, plain in ((features_N_T, contiguous_N_T), (block_N_T, contiguous_N_T[:, :-1])):
        got = [*scalar_heads(heads, view), heads[0](view)]
        want = [*scalar_heads(heads, plain), heads[0](plain)]
        for out, ref in zip(got, want, strict=True):
            assert out.shape == view.shape[:2]
            torch.testing.assert_close(out, ref, rtol=1e-5, atol=1e-6)
        grad_view = torch.autograd.grad(sum(out.sum() for out in got), stored_T_N)[0]
        grad_plain = torch.autograd.grad(sum(out.sum() for out in want), contiguous_N_T)[0]
        torch.testing.assert_close(grad_view.transpose(0, 1), grad_plain, rtol=1e-5, atol=1e-6)


def test_straight_through_one_hot_is_exact_and_passes_the_probability_gradient():
    logits = torch.randn(7, 4, 5, requires_grad=True)
    dist = OneHotStraightThrough(logits)
    sample = dist.sample(torch.Generator().manual_seed(3))
    assert torch.equal(sample.sum(-1), torch.ones(7, 4))
    assert set(sample.detach().unique().tolist()) == {0.0, 1.0}
    weights = torch.randn(7, 4, 5)
    (grad,) = torch.autograd.grad((weights * sample).sum(), logits)
    # Reference formula: one_hot + probs − sg(probs).
    probs = F.softmax(logits, -1)
    reference = sample.detach() + probs - probs.detach()
    (want,) = torch.autograd.grad((weights * reference).sum(), logits)
    torch.testing.assert_close(grad, want)
    mode = OneHotStraightThrough(logits).mode()
    assert torch.equal(mode.detach().argmax(-1), logits.argmax(-1))


def test_imagined_h_and_z_are_the_feature_halves_and_follow_img_step():
    model = DreamerV2Model(VECTOR_SPACE, BOX_ACTIONS, {"model_size": "nano", "seed": 0})
    wm = model.world_model
    start = wm.initial_state(3)
    start["h"] = torch.randn(3, wm.rssm.deter)
    actions = torch.rand(4, 3, 2) * 2 - 1
    calls = iter(range(4))

    def policy(features):
        return actions[next(calls)], torch.zeros(3, 4)

    traj = wm.imagine(start, policy, 4, torch.Generator().manual_seed(0))
    torch.testing.assert_close(traj["features"], torch.cat([traj["h"], traj["z"]], -1))
    gen = torch.Generator().manual_seed(0)
    state = start
    for t in range(4):
        state = wm.img_step(state, actions[t], generator=gen)
        torch.testing.assert_close(traj["h"][:, t + 1], state["h"])
        torch.testing.assert_close(traj["z"][:, t + 1], state["z"])


def test_learner_uses_the_requested_torch_threads():
    before = torch.get_num_threads()
    try:
        for threads in (2, 1):
            config = (
                DreamerV2Config()
                .environment(observation_space=VECTOR_SPACE, action_space=BOX_ACTIONS)
                .training(
                    model_size="nano",
                    batch_size_B=2,
                    batch_length_L=4,
                    prefill_steps=8,
                    torch_num_threads=threads,
                )
            )
            config.build_learner()
            assert torch.get_num_threads() == threads
    finally:
        torch.set_num_threads(before)
