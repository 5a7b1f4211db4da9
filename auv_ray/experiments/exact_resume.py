"""An EnvRunner whose checkpoint state makes a restored run continue exactly as it would have.

RLlib's ``SingleAgentEnvRunner`` checkpoints its module weights, connector states and step
counter, but not its environments: after a restore every env starts a fresh, differently seeded
episode, and the process's random generators (action sampling, minibatch shuffling) start from
wherever setup left them. :class:`ExactResumeEnvRunner` adds to its state

- the state of the vector env, layer by layer down to every sub-env mid-episode (their
  ``np_random``, the vessel, obstacles and path as the env pickles them; wrapper counters; the
  vector env's autoreset flags and its action space's generator for random prefill actions),
- the ongoing episode chunks, the cached env-to-module output for the next step and the
  reset flag, so that sampling resumes at the same step of the same episodes,
- the module's own sampling generators where it has them (DreamerV2's ``get_rng_state``),
- the process-wide generators of ``random``, ``numpy`` and ``torch`` (CPU and CUDA).

PPO's learner adapts its KL coefficient during training but RLlib does not checkpoint it;
:class:`ExactResumePPOLearner` does.

With ``num_env_runners=0`` the sampling env runner, the learner and the algorithm share one
process, so train → save → restore → train gives the same env trajectories and the same losses
as an uninterrupted run (DreamerV2 also needs ``store_replay_in_checkpoint=True``). RLlib
checkpoints no remote env runner; :class:`RemoteRunnersExactResume` (mixed into the sweeps'
PPO, ``trial_algorithms``) adds theirs to the algorithm's own state, so PPO with remote runners
resumes exactly too (same ``num_env_runners``).
"""

from __future__ import annotations

import logging
import pickle
import random
from typing import Any

import numpy as np
import torch
from ray.rllib.algorithms.ppo.torch.ppo_torch_learner import PPOTorchLearner
from ray.rllib.env.single_agent_env_runner import SingleAgentEnvRunner

logger = logging.getLogger(__name__)

EXACT_STATE_KEY = "exact_resume"
REMOTE_RUNNERS_KEY = "remote_env_runners_exact_resume"
KL_COEFFS_KEY = "curr_kl_coeffs"
_RUNNER_ATTRIBUTES = (
    "_ongoing_episodes",
    "_ongoing_episodes_for_metrics",
    "_cached_to_module",
    "_needs_initial_reset",
    "_shared_data",
)


def process_rng_state() -> dict[str, Any]:
    """The generators of ``random``, ``numpy`` and ``torch`` in this process."""
    state = {
        "random": random.getstate(),
        "numpy": np.random.get_state(),
        "torch": torch.get_rng_state(),
    }
    if torch.cuda.is_available() and torch.cuda.is_initialized():
        state["torch_cuda"] = torch.cuda.get_rng_state_all()
    return state


def set_process_rng_state(state: dict[str, Any]) -> None:
    random.setstate(state["random"])
    np.random.set_state(state["numpy"])
    torch.set_rng_state(state["torch"])
    if "torch_cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["torch_cuda"])


# Attributes that hold the next layer (or how to build it), not state of the layer itself.
_LINKS = frozenset({"env", "envs", "env_fns", "spec", "_cached_spec"})


def _layers(env) -> list:
    """``env`` and the envs it wraps, outermost first (Gymnasium wrappers keep theirs in .env)."""
    chain = []
    while env is not None:
        chain.append(env)
        env = vars(env).get("env")
    return chain


def _own_state(layer) -> dict[str, Any]:
    custom = type(layer).__getstate__ is not object.__getstate__  # the env says how it pickles
    state = layer.__getstate__() if custom else vars(layer)
    return {k: v for k, v in state.items() if k not in _LINKS}


def capture_env_state(env) -> list[dict[str, Any]]:
    """Every layer's own attributes, with the sub-envs of vector envs, as picklable data."""
    captured = []
    for layer in _layers(env):
        entry = {"class": type(layer).__qualname__, "own": _own_state(layer)}
        if isinstance(vars(layer).get("envs"), list):
            entry["envs"] = [capture_env_state(sub) for sub in layer.envs]
        captured.append(entry)
    return captured


def restore_env_state(env, captured: list[dict[str, Any]]) -> None:
    """Put :func:`capture_env_state`'s data back into an env built the same way."""
    layers = _layers(env)
    classes = [type(layer).__qualname__ for layer in layers]
    if classes != [entry["class"] for entry in captured]:
        raise ValueError(f"env layers {classes} differ from the checkpoint's")
    for layer, entry in zip(layers, captured, strict=True):
        if hasattr(type(layer), "__setstate__"):  # the env says how it unpickles (and upgrades)
            layer.__setstate__(entry["own"])
        else:
            layer.__dict__.update(entry["own"])
        for sub, sub_captured in zip(
            layer.__dict__.get("envs", []), entry.get("envs", []), strict=True
        ):
            restore_env_state(sub, sub_captured)


def _module_model(runner: SingleAgentEnvRunner):
    model = getattr(runner.module, "model", None) if runner.module is not None else None
    return model if hasattr(model, "get_rng_state") else None


class ExactResumeEnvRunner(SingleAgentEnvRunner):
    """``SingleAgentEnvRunner`` that checkpoints its envs, episodes and random generators."""

    def get_state(self, components=None, *, not_components=None, **kwargs) -> dict:
        state = super().get_state(components, not_components=not_components, **kwargs)
        if components is not None or self.env is None:  # weight syncs ask for the module only
            return state
        state[EXACT_STATE_KEY] = self.get_exact_state()
        return state

    def set_state(self, state: dict) -> None:
        exact = state.get(EXACT_STATE_KEY)
        super().set_state({k: v for k, v in state.items() if k != EXACT_STATE_KEY})
        if exact is not None:
            self.set_exact_state(exact)

    def get_exact_state(self) -> dict[str, Any]:
        """What RLlib's state leaves out: envs, ongoing episodes and random generators."""
        model = _module_model(self)
        return {
            "env": pickle.dumps(capture_env_state(self.env)),
            "runner": pickle.dumps({name: getattr(self, name) for name in _RUNNER_ATTRIBUTES}),
            "process_rng": process_rng_state(),
            "module_rng": model.get_rng_state() if model is not None else None,
        }

    def set_exact_state(self, exact: dict[str, Any]) -> None:
        restore_env_state(self.env, pickle.loads(exact["env"]))
        for name, value in pickle.loads(exact["runner"]).items():
            setattr(self, name, value)
        model = _module_model(self)
        if model is not None and exact["module_rng"] is not None:
            model.set_rng_state(exact["module_rng"])
        set_process_rng_state(exact["process_rng"])


class RemoteRunnersExactResume:
    """Algorithm mixin: the exact states of the remote env runners in the algorithm's state.

    RLlib checkpoints the local env runner only (with remote runners there is none to speak of),
    so this adds ``{worker_index: exact state}`` of every remote :class:`ExactResumeEnvRunner`,
    and the generators of the algorithm's own process (the local learner shuffles with them), to
    the algorithm's own state (``state.pkl``) and hands each restored runner its own.
    """

    def get_state(self, components=None, *, not_components=None, **kwargs) -> dict:
        state = super().get_state(components, not_components=not_components, **kwargs)
        group = self.env_runner_group
        if components is None and group is not None and group.num_remote_env_runners() > 0:
            pairs = group.foreach_env_runner(
                lambda runner: (runner.worker_index, runner.get_exact_state()),
                local_env_runner=False,
            )
            # The learner's shuffling draws from this process's generators, which no local
            # env runner captures when the remote ones sample.
            state[REMOTE_RUNNERS_KEY] = {"runners": dict(pairs), "process_rng": process_rng_state()}
        return state

    def set_state(self, state: dict) -> None:
        remote = state.get(REMOTE_RUNNERS_KEY)
        super().set_state({k: v for k, v in state.items() if k != REMOTE_RUNNERS_KEY})
        if not remote:
            return
        runners = remote["runners"]
        restored = sorted(
            self.env_runner_group.foreach_env_runner(
                lambda runner: _set_own_exact_state(runner, runners), local_env_runner=False
            )
        )
        if restored != sorted(runners):  # e.g. another num_env_runners, or a runner was down
            logger.warning(
                "the checkpoint holds the envs of remote env runners %s, this algorithm has %s: "
                "runners without a saved state start new episodes; the run is not exact",
                sorted(runners),
                restored,
            )
        set_process_rng_state(remote["process_rng"])


def _set_own_exact_state(runner: ExactResumeEnvRunner, states: dict[int, dict]) -> int:
    if runner.worker_index in states:
        runner.set_exact_state(states[runner.worker_index])
    return runner.worker_index


class ExactResumePPOLearner(PPOTorchLearner):
    """``PPOTorchLearner`` whose checkpoint holds the adapted KL coefficient of every module."""

    def get_state(self, components=None, *, not_components=None, **kwargs) -> dict:
        state = super().get_state(components, not_components=not_components, **kwargs)
        if components is None:
            state[KL_COEFFS_KEY] = {
                module_id: float(coeff)
                for module_id, coeff in self.curr_kl_coeffs_per_module.items()
            }
        return state

    def set_state(self, state: dict) -> None:
        super().set_state({k: v for k, v in state.items() if k != KL_COEFFS_KEY})
        for module_id, coeff in state.get(KL_COEFFS_KEY, {}).items():
            self.curr_kl_coeffs_per_module[module_id].data.fill_(coeff)
