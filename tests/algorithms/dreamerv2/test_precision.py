"""``precision="bfloat16"``: matrix products in bfloat16, the rest of the update in float32, and
the same losses and gradient directions as float32 to bfloat16 rounding."""

from __future__ import annotations

from contextlib import nullcontext

import pytest
import torch
from ray.rllib.core import DEFAULT_MODULE_ID

from auv_ray.algorithms.dreamerv2 import world_model as world_model_module
from auv_ray.algorithms.dreamerv2.autocast import frozen_weights_cast
from auv_ray.algorithms.dreamerv2.dreamer_model import DreamerV2Model
from auv_ray.algorithms.dreamerv2.networks import rssm as rssm_module
from auv_ray.algorithms.dreamerv2.world_model import frozen

from ._model_inputs import (
    BOX_ACTIONS,
    DISCRETE_ACTIONS,
    IMAGE_DENSE_SPACE,
    VECTOR_SPACE,
    random_batch,
)
from .test_learner import make_batch, make_learner, model_of, update

PARTS = ("world_model", "actor", "critic")


def _losses_and_grads(obs_space, action_space, precision: str, seed: int = 0):
    model = DreamerV2Model(obs_space, action_space, {"model_size": "nano", "seed": 0})
    batch = random_batch(obs_space, action_space, 3, 6, seed=seed)
    if action_space is DISCRETE_ACTIONS:
        batch["prev_actions"] = batch["prev_actions"].argmax(-1)
    losses, metrics = model.compute_losses(batch, {"horizon": 4, "precision": precision})
    grads = {}
    for index, name in enumerate(PARTS):
        params = list(getattr(model, name).parameters())
        got = torch.autograd.grad(losses[name], params, retain_graph=index < 2, allow_unused=True)
        grads[name] = torch.cat(
            [
                (g if g is not None else torch.zeros_like(p)).flatten()
                for g, p in zip(got, params, strict=True)
            ]
        )
    return losses, metrics, grads


@pytest.mark.parametrize(
    ("obs_space", "action_space"),
    [
        (VECTOR_SPACE, BOX_ACTIONS),
        (VECTOR_SPACE, DISCRETE_ACTIONS),
        (IMAGE_DENSE_SPACE, BOX_ACTIONS),
    ],
    ids=["vector-box", "vector-discrete", "image-box"],
)
def test_bfloat16_losses_and_gradients_follow_float32(obs_space, action_space):
    losses32, metrics32, grads32 = _losses_and_grads(obs_space, action_space, "float32")
    losses16, metrics16, grads16 = _losses_and_grads(obs_space, action_space, "bfloat16")
    for name in PARTS:
        assert losses16[name].dtype == torch.float32
        assert grads16[name].dtype == torch.float32
        # bfloat16 keeps 8 significand bits: products are exact to ~0.4 %, sums in float32.
        torch.testing.assert_close(losses16[name], losses32[name], rtol=2e-2, atol=2e-3)
        cosine = torch.nn.functional.cosine_similarity(grads16[name], grads32[name], dim=0)
        assert cosine > 0.99, (name, float(cosine))
    assert all(value.dtype == torch.float32 for value in metrics16.values())
    torch.testing.assert_close(metrics16["wm/kl"], metrics32["wm/kl"], rtol=2e-2, atol=1e-3)


def test_bfloat16_runs_the_products_in_bfloat16_and_keeps_the_state_in_float32(monkeypatch):
    model = DreamerV2Model(VECTOR_SPACE, BOX_ACTIONS, {"model_size": "nano", "seed": 0})
    rssm = model.world_model.rssm
    # img_in: imagination's input layer; gru: its output h (the state).
    layers = {"img_in": rssm.img_in, "gru": rssm.gru, "actor": model.actor.net.net[0]}
    seen: dict[str, set] = {name: set() for name in layers}
    for name, layer in layers.items():
        layer.register_forward_hook(lambda m, i, out, name=name: seen[name].add(out.dtype))
    # The GRU's input x in imagination's steps (H = 3).
    gru_inputs: list[torch.dtype] = []
    rssm.gru.register_forward_pre_hook(lambda m, args: gru_inputs.append(args[0].dtype))
    # The posterior scan: the dtypes of everything it reads and returns, and whether autocast is
    # on while it runs.
    scans: list[tuple[set, bool]] = []
    real_scan = rssm_module.posterior_scan

    def recording_scan(weights, shape, *args):
        outputs = real_scan(weights, shape, *args)
        tensors = [*weights, *(a for a in args if isinstance(a, torch.Tensor))]
        scans.append(({t.dtype for t in (*tensors, *outputs)}, torch.is_autocast_enabled("cpu")))
        return outputs

    monkeypatch.setattr(rssm_module, "posterior_scan", recording_scan)
    batch = random_batch(VECTOR_SPACE, BOX_ACTIONS, 2, 5)
    model.compute_losses(batch, {"horizon": 3, "precision": "bfloat16"})
    assert seen == {
        "img_in": {torch.bfloat16},
        "gru": {torch.float32},
        "actor": {torch.bfloat16},
    }
    assert gru_inputs == [torch.bfloat16] * 3
    # The B-row products of the posterior scan stay in float32 (casts would cost more).
    assert scans == [({torch.float32}, False)]
    for values in seen.values():
        values.clear()
    gru_inputs.clear()
    scans.clear()
    model.compute_losses(batch, {"horizon": 3})
    assert seen == {name: {torch.float32} for name in layers}
    assert gru_inputs == [torch.float32] * 3
    assert scans == [({torch.float32}, False)]
    assert not torch.is_autocast_enabled("cpu")  # the context ends with the update


def test_imagined_features_are_cast_once_and_shared_by_actor_and_critic():
    model = DreamerV2Model(VECTOR_SPACE, BOX_ACTIONS, {"model_size": "nano", "seed": 0})
    inputs: dict[str, list] = {"actor": [], "critic": []}
    model.actor.net.net[0].register_forward_pre_hook(
        lambda m, args: inputs["actor"].append(args[0])
    )
    model.critic.net.net[0].register_forward_pre_hook(
        lambda m, args: inputs["critic"].append(args[0])
    )
    batch = random_batch(VECTOR_SPACE, BOX_ACTIONS, 2, 5)
    model.compute_losses(batch, {"horizon": 3, "precision": "bfloat16"})
    # Every imagined step hands the actor features already in bfloat16 (not a float32 tensor
    # that its first layer would cast again), and the critic reads the same dtype.
    assert len(inputs["actor"]) == 3
    assert {x.dtype for x in inputs["actor"] + inputs["critic"]} == {torch.bfloat16}
    inputs["actor"].clear()
    inputs["critic"].clear()
    model.compute_losses(batch, {"horizon": 3})
    assert {x.dtype for x in inputs["actor"] + inputs["critic"]} == {torch.float32}


def test_img_step_casts_h_once_and_samples_z_in_bfloat16_under_autocast():
    model = DreamerV2Model(VECTOR_SPACE, BOX_ACTIONS, {"model_size": "nano", "seed": 0})
    rssm = model.world_model.rssm
    gen = torch.Generator().manual_seed(0)
    state = {"h": torch.randn(5, rssm.deter, generator=gen), "z": torch.zeros(5, rssm.stoch_dim)}
    action = torch.rand(5, 2, generator=gen) * 2 - 1
    with torch.autocast("cpu", torch.bfloat16):
        out = rssm.img_step(state, action, generator=torch.Generator().manual_seed(1))
        assert out["h"].dtype == torch.float32
        assert out["h_input"].dtype == torch.bfloat16
        assert torch.equal(out["h_input"], out["h"].to(torch.bfloat16))
        assert out["z"].dtype == torch.bfloat16
        z = out["z"].unflatten(-1, (rssm.stoch, rssm.classes)).float()
        assert torch.equal(z.sum(-1), torch.ones(5, rssm.stoch))
        # The next step reads the shared cast: the same values as casting h there again.
        shared = rssm.img_step(out, action, generator=torch.Generator().manual_seed(2))
        again = {"h": out["h"], "z": out["z"]}
        recast = rssm.img_step(again, action, generator=torch.Generator().manual_seed(2))
    for key in ("h", "h_input", "z", "logits"):
        assert torch.equal(shared[key], recast[key]), key
    plain = rssm.img_step(state, action, generator=torch.Generator().manual_seed(1))
    assert plain["h_input"] is plain["h"] and plain["z"].dtype == torch.float32


def test_frozen_weights_are_cast_once_for_the_block_and_restored():
    model = DreamerV2Model(VECTOR_SPACE, BOX_ACTIONS, {"model_size": "nano", "seed": 0})
    rssm = model.world_model.rssm
    weight, norm_weight = rssm.img_in.weight, rssm.gru.norm.weight
    with torch.autocast("cpu", torch.bfloat16):
        with frozen_weights_cast(rssm):  # trainable: autocast's own cache serves them
            assert rssm.img_in.weight is weight
        with frozen(rssm), frozen_weights_cast(rssm):
            assert rssm.img_in.weight.dtype == torch.bfloat16
            assert rssm.gru.linear.bias.dtype == torch.bfloat16
            assert torch.equal(rssm.img_in.weight, weight.to(torch.bfloat16))
            assert rssm.gru.norm.weight is norm_weight  # not a product: stays float32
    with frozen(rssm), frozen_weights_cast(rssm):  # no autocast: nothing to cast
        assert rssm.img_in.weight is weight
    assert rssm.img_in.weight is weight and isinstance(weight, torch.nn.Parameter)
    assert weight.requires_grad and weight.dtype == torch.float32


def test_casting_the_frozen_weights_once_changes_no_loss_or_gradient(monkeypatch):
    want, _, grads_want = _losses_and_grads(VECTOR_SPACE, BOX_ACTIONS, "bfloat16")
    monkeypatch.setattr(world_model_module, "frozen_weights_cast", lambda m: nullcontext())
    got, _, grads_got = _losses_and_grads(VECTOR_SPACE, BOX_ACTIONS, "bfloat16")
    for name in PARTS:
        assert torch.equal(got[name], want[name])
        assert torch.equal(grads_got[name], grads_want[name])


def test_bfloat16_is_deterministic_for_a_seed():
    first, _, grads_first = _losses_and_grads(VECTOR_SPACE, BOX_ACTIONS, "bfloat16")
    second, _, grads_second = _losses_and_grads(VECTOR_SPACE, BOX_ACTIONS, "bfloat16")
    for name in PARTS:
        assert torch.equal(first[name], second[name])
        assert torch.equal(grads_first[name], grads_second[name])


def test_learner_update_in_bfloat16_keeps_float32_weights_and_moves_them():
    learner = make_learner(precision="bfloat16")
    model = model_of(learner)
    assert learner.module[DEFAULT_MODULE_ID].unwrapped().loss_config.precision == "bfloat16"
    before = {k: v.detach().clone() for k, v in model.state_dict().items()}
    results = update(learner, make_batch())
    assert results is not None
    after = model.state_dict()
    assert all(value.dtype == before[key].dtype for key, value in after.items())
    assert all(v.dtype == torch.float32 for k, v in after.items() if v.is_floating_point())
    for part in PARTS:
        names = [f"{part}.{n}" for n, _ in getattr(model, part).named_parameters()]
        assert any(not torch.equal(before[n], after[n]) for n in names), part


def test_learner_warns_when_the_cpu_emulates_bfloat16(monkeypatch, caplog):
    from auv_ray.algorithms.dreamerv2 import dreamerv2_learner

    monkeypatch.setattr(dreamerv2_learner, "_cpu_bfloat16_supported", lambda: False)
    with caplog.at_level("WARNING", logger=dreamerv2_learner.__name__):
        make_learner(precision="bfloat16")
    assert any("emulated" in r.getMessage() for r in caplog.records)
    caplog.clear()
    with caplog.at_level("WARNING", logger=dreamerv2_learner.__name__):
        make_learner()
    assert not any("emulated" in r.getMessage() for r in caplog.records)
