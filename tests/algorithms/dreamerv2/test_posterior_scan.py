"""The posterior scan's hand-written backward against autograd through L calls of ``obs_step``."""

from __future__ import annotations

import gc

import pytest
import torch

from auv_ray.algorithms.dreamerv2.networks.rssm import RSSM

B, L, EMBED, ACTIONS = 3, 7, 10, 2


def _rssm(classes: int) -> RSSM:
    torch.manual_seed(0)
    return RSSM(EMBED, ACTIONS, deter=12, hidden=9, stoch=3, classes=classes)


def _inputs(rssm: RSSM, seed: int = 1) -> dict[str, torch.Tensor]:
    gen = torch.Generator().manual_seed(seed)
    is_first = torch.zeros(B, L)
    is_first[0, 0] = 1.0  # rows 1 and 2 carry the given state on
    is_first[1, 3] = 1.0  # rows that start again inside the window
    is_first[2, 5] = 1.0
    return {
        "embed": torch.randn(B, L, EMBED, generator=gen).requires_grad_(),
        "actions": torch.randn(B, L, ACTIONS, generator=gen).requires_grad_(),
        "is_first": is_first,
        "h0": torch.randn(B, rssm.deter, generator=gen).requires_grad_(),
        "z0": torch.rand(B, rssm.stoch_dim, generator=gen).requires_grad_(),
        # Weights of a loss that reads every output.
        "w_h": torch.randn(B, L, rssm.deter, generator=gen),
        "w_z": torch.randn(B, L, rssm.stoch_dim, generator=gen),
        "w_post": torch.randn(B, L, rssm.stoch_dim, generator=gen),
        "w_prior": torch.randn(B, L, rssm.stoch_dim, generator=gen),
    }


def _loss(x, h, z, post_logits, prior_logits) -> torch.Tensor:
    return (
        (h * x["w_h"]).sum()
        + (z * x["w_z"]).sum()
        + (post_logits * x["w_post"]).sum()
        + (prior_logits * x["w_prior"]).sum()
    )


def _scan(rssm: RSSM, x, sample: bool):
    out = rssm.observe(
        x["embed"],
        x["actions"],
        x["is_first"],
        {"h": x["h0"], "z": x["z0"]},
        sample,
        torch.Generator().manual_seed(7),
    )
    return out, _loss(x, out["h"], out["z"], out["post_logits"], out["prior_logits"])


def _step_by_step(rssm: RSSM, x, sample: bool):
    """The same outputs from L calls of ``obs_step`` (autograd through every operation)."""
    gen = torch.Generator().manual_seed(7)
    state = {"h": x["h0"], "z": x["z0"]}
    hs, zs, post_logits = [], [], []
    for t in range(L):
        post, _ = rssm.obs_step(
            state, x["actions"][:, t], x["embed"][:, t], x["is_first"][:, t], sample, None
        )
        # obs_step also draws a prior sample; the scan draws the posterior's only.
        z = rssm.sample_latent(post["logits"], sample, gen)
        hs.append(post["h"])
        zs.append(z)
        post_logits.append(post["logits"])
        state = {"h": post["h"], "z": z}
    h = torch.stack(hs, 1)
    out = {"h": h, "z": torch.stack(zs, 1), "post_logits": torch.stack(post_logits, 1)}
    return out, _loss(x, out["h"], out["z"], out["post_logits"], rssm.prior_logits(h))


# 16 classes take the softmax branch of the probabilities, 4 the exp(log_softmax) one.
@pytest.mark.parametrize("classes", [4, 16])
@pytest.mark.parametrize("sample", [True, False], ids=["sample", "mode"])
def test_outputs_and_gradients_equal_autograd_through_obs_step(classes, sample):
    rssm = _rssm(classes)
    x = _inputs(rssm)
    wrt = [x["embed"], x["actions"], x["h0"], x["z0"], *rssm.parameters()]
    got, loss = _scan(rssm, x, sample)
    want, loss_want = _step_by_step(rssm, x, sample)
    assert torch.equal(got["z"], want["z"])  # the same draws
    torch.testing.assert_close(got["h"], want["h"], rtol=1e-6, atol=1e-6)
    torch.testing.assert_close(got["post_logits"], want["post_logits"], rtol=1e-6, atol=1e-6)
    torch.testing.assert_close(loss, loss_want, rtol=1e-6, atol=1e-5)
    names = ["embed", "actions", "h0", "z0", *(name for name, _ in rssm.named_parameters())]
    grads = torch.autograd.grad(loss, wrt, allow_unused=True)
    grads_want = torch.autograd.grad(loss_want, wrt, allow_unused=True)
    for name, g, w in zip(names, grads, grads_want, strict=True):
        if w is None:  # img_dist: the prior head, which the posterior scan does not use
            assert g is None, name
            continue
        assert w.abs().max() > 0, name  # the loss reaches every input the check covers
        torch.testing.assert_close(g, w, rtol=1e-5, atol=1e-6, msg=lambda m, name=name: name + m)


def test_the_gradient_stops_at_a_reset():
    rssm = _rssm(16)
    x = _inputs(rssm)
    out, _ = _scan(rssm, x, True)
    # Row 1 starts again at step 3: its outputs from step 3 on do not depend on the state before.
    (grad_h0,) = torch.autograd.grad(out["h"][1, 3:].sum(), x["h0"], retain_graph=True)
    assert torch.count_nonzero(grad_h0[1]) == 0
    (grad_h0,) = torch.autograd.grad(out["h"][1, 2].sum(), x["h0"])
    assert torch.count_nonzero(grad_h0[1]) > 0


def test_without_gradients_the_same_values():
    rssm = _rssm(16)
    x = _inputs(rssm)
    with_grad, _ = _scan(rssm, x, True)
    with torch.no_grad():
        without, _ = _scan(rssm, x, True)
    for key in ("h", "z", "post_logits", "prior_logits"):
        assert torch.equal(with_grad[key], without[key]), key
        assert without[key].grad_fn is None


def test_a_second_backward_pass_over_a_retained_graph_gives_the_same_gradients():
    rssm = _rssm(16)
    x = _inputs(rssm)
    _, loss = _scan(rssm, x, True)
    params = list(rssm.parameters())
    first = torch.autograd.grad(loss, params, retain_graph=True, allow_unused=True)
    second = torch.autograd.grad(loss, params, allow_unused=True)
    for a, b in zip(first, second, strict=True):
        assert (a is None and b is None) or torch.equal(a, b)


def test_a_finished_backward_pass_leaves_nothing_alive():
    # The scan keeps its per-step tensors on the autograd context; they must go with the graph.
    rssm = _rssm(16)
    x = _inputs(rssm)

    def live_tensors() -> int:
        gc.collect()
        return sum(isinstance(o, torch.Tensor) for o in gc.get_objects())

    counts = []
    for _ in range(4):
        _, loss = _scan(rssm, x, True)
        loss.backward()
        counts.append(live_tensors())
    assert counts[1:] == counts[:1] * 3, counts
