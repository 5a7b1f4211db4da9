"""DreamerV2 with two learners on CPU (torch DDP over gloo): ``train()`` end to end, each learner
on its own half of the batch, gradients averaged across learners for every optimiser (three
backward passes per update under DDP), weights equal after the updates.

Slow tier (starts Ray). Nano model on Pendulum, B=4 (two sequences per learner), L=8, H=5.
"""

import sys

import numpy as np
import pytest
import ray
import torch
from ray.rllib.core import DEFAULT_MODULE_ID
from ray.rllib.policy.sample_batch import SampleBatch
from ray.rllib.utils.metrics import NUM_ENV_STEPS_SAMPLED_LIFETIME

from auv_ray.algorithms.dreamerv2.dreamerv2 import flatten_batch
from auv_ray.algorithms.dreamerv2.dreamerv2_learner import OPTIMIZER_NAMES

from ._nano_config import NANO_B, NANO_H, NANO_L

pytestmark = pytest.mark.slow
# The learner-side helpers below travel to the learner actors by value (the actors cannot import
# the test module).
ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])

B, L, H = NANO_B, NANO_L, NANO_H


@pytest.fixture(scope="module")
def algo(nano_config):
    torch.set_num_threads(1)
    ray.init(num_cpus=2, include_dashboard=False)
    config = nano_config().learners(num_learners=2)
    algorithm = config.build_algo()
    yield algorithm
    algorithm.stop()
    ray.shutdown()


def _on_learners(algorithm, fn):
    return [result.get() for result in algorithm.learner_group.foreach_learner(fn)]


def _module_state(learner):
    return learner.module[DEFAULT_MODULE_ID].unwrapped().get_state()


def _named_grads(learner):
    model = learner.module[DEFAULT_MODULE_ID].unwrapped().model
    return {
        f"{part}.{name}": param.grad.detach().clone()
        for part in OPTIMIZER_NAMES
        for name, param in getattr(model, part).named_parameters()
    }


def _flat_weights(learner):
    model = learner.module[DEFAULT_MODULE_ID].unwrapped().model
    return torch.cat([p.detach().flatten() for p in model.parameters()])


def _reference_grads(algorithm, state, flat_batch, clip_norm):
    """Per-optimiser gradients of each batch half on the driver, averaged and clipped."""
    config = algorithm.config.copy(copy_frozen=False).learners(num_learners=0)
    local = config.build_learner(spaces=algorithm.env_runner_group.get_spaces())
    module = local.module[DEFAULT_MODULE_ID].unwrapped()
    halves = [slice(0, B // 2), slice(B // 2, B)]
    per_half = []
    for rows in halves:
        module.set_state(state)  # same weights and sampling generator as the learners
        batch = {k: torch.as_tensor(v[rows]) for k, v in flat_batch.items()}
        losses = module._forward_train(batch)["losses"]
        grads = {}
        for index, part in enumerate(OPTIMIZER_NAMES):
            named = list(getattr(module.model, part).named_parameters())
            values = torch.autograd.grad(
                losses[part], [p for _, p in named], retain_graph=index < 2, allow_unused=True
            )
            for (name, param), value in zip(named, values, strict=True):
                grads[f"{part}.{name}"] = torch.zeros_like(param) if value is None else value
        per_half.append(grads)
    mean = {k: (per_half[0][k] + per_half[1][k]) / 2 for k in per_half[0]}
    for part in OPTIMIZER_NAMES:
        keys = [k for k in mean if k.startswith(part + ".")]
        norm = torch.linalg.vector_norm(torch.stack([mean[k].norm() for k in keys]))
        if norm > clip_norm:
            for k in keys:
                mean[k] = mean[k] * (clip_norm / norm)
    return mean, per_half


def test_two_learners_train_end_to_end_with_equal_weights(algo):
    result = algo.train()
    learner = result["learners"][DEFAULT_MODULE_ID]
    assert np.isfinite(learner["wm/loss"]) and np.isfinite(learner["actor/loss"])
    assert learner["num_updates_applied"] >= 1
    first, second = _on_learners(algo, _flat_weights)
    torch.testing.assert_close(first, second, rtol=0, atol=0)


def test_each_learner_gets_its_half_and_every_optimizer_averages(algo):
    algo.train()
    states = _on_learners(algo, _module_state)
    sample = algo.replay_buffer.sample(B, L)
    flat = flatten_batch(sample)
    algo.learner_group.update(
        batch=SampleBatch(flat).as_multi_agent(),
        timesteps={NUM_ENV_STEPS_SAMPLED_LIFETIME: 0},
    )
    grads = _on_learners(algo, _named_grads)
    expected, per_half = _reference_grads(algo, states[0], flat, algo.config.grad_clip_norm)
    for part in OPTIMIZER_NAMES:
        keys = [k for k in expected if k.startswith(part + ".")]
        # The halves really differ, so the average is not what either half alone gives.
        assert any(not torch.allclose(per_half[0][k], per_half[1][k]) for k in keys), part
        for key in keys:
            torch.testing.assert_close(grads[0][key], grads[1][key], rtol=0, atol=0)
            torch.testing.assert_close(grads[0][key], expected[key], rtol=1e-4, atol=1e-6)
    first, second = _on_learners(algo, _flat_weights)
    torch.testing.assert_close(first, second, rtol=0, atol=0)
