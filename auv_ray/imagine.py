"""What the world model expects: ``python -m auv_ray.imagine --checkpoint PATH``.

Runs the trained DreamerV2 agent (deterministic actions) for ``context + horizon`` steps per
episode, feeds the first ``context`` real observations to the world model's posterior, imagines the
next ``horizon`` steps open loop with the actions the agent actually took, and writes per episode
under ``--out`` (default ``outputs/imagine``):

- ``episode_K/strip.png``: rows truth / prediction / |error| at a readable subset of steps;
- ``episode_K/truth_vs_prediction.gif``: the two side by side, step by step;
- ``episode_K/dense.png``: each dense feature, truth against prediction;
- ``episode_K/errors.csv``: per step ``image_mse`` and ``dense_mse``, and the same for the forecast
  "nothing changes after the context" as a yardstick (``context + horizon`` rows);

and across episodes ``error_vs_horizon.csv``, ``error_vs_horizon.png`` and ``summary.md``.
Time alignment: observation ``t`` is what the agent saw before its action ``a_t``; the model
receives ``a_{t-1}`` with observation ``t`` (zero at the episode start), so the imagined step
``C + k`` is driven by ``a_{C+k-1}``. Episode ``K`` is reset with seed ``S + K``.

``PATH`` may be an RLlib algorithm checkpoint folder, a Tune trial folder (its best checkpoint by
success rate) or a sweep folder (its best DreamerV2 trial), found as ``python -m auv_ray.evaluate``
finds them.
"""

from __future__ import annotations

import argparse
import logging
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from auv_ray.interpret import imagination

logger = logging.getLogger(__name__)

DREAMER_ALGORITHM = "DreamerV2"


class CheckpointError(ValueError):
    """A checkpoint that cannot be pictured: not DreamerV2, or not trained on Dict observations."""


def dreamer_checkpoint(path: str | Path):
    """The DreamerV2 checkpoint at ``path`` (``auv_ray.evaluation.checkpoints.find_checkpoints``
    rules: a checkpoint, a trial folder's best checkpoint, or a sweep's best DreamerV2 trial)."""
    from auv_ray.evaluation.checkpoints import find_checkpoints

    found = find_checkpoints(path)
    for info in found:
        if info.algorithm == DREAMER_ALGORITHM:
            return info
    algorithms = ", ".join(sorted({info.algorithm for info in found}))
    raise CheckpointError(
        f"{path} holds a {algorithms} policy; imagine needs a {DREAMER_ALGORITHM} checkpoint "
        "(only it has a world model)"
    )


def load_world_model(module_path: Path):
    """The ``DreamerV2Model`` inside a DreamerV2 RLModule checkpoint folder."""
    from ray.rllib.core.rl_module.rl_module import RLModule

    from auv_ray.algorithms.dreamerv2 import DreamerV2TorchRLModule

    module = RLModule.from_checkpoint(str(module_path))
    if not isinstance(module, DreamerV2TorchRLModule):
        raise CheckpointError(
            f"{module_path} holds a {type(module).__name__}; "
            f"imagine needs a {DREAMER_ALGORITHM} checkpoint"
        )
    module.eval()
    return module.model


@dataclass
class EpisodeWindow:
    """The real steps of one episode window: observations [T, ...] and actions taken [T, A]."""

    obs: dict[str, np.ndarray]
    actions: np.ndarray


def run_episode(env, model, seed: int, n_steps: int) -> EpisodeWindow:
    """Act with the model's policy (mode) for up to ``n_steps`` observations."""
    import torch

    obs, _ = env.reset(seed=seed)
    if not isinstance(obs, dict):
        raise CheckpointError(
            "imagine pictures Dict observations (image and dense); "
            f"the env gives {type(obs).__name__}"
        )
    state = model.initial_state(1)
    is_first = torch.ones(1)
    observations: list[dict[str, np.ndarray]] = []
    actions: list[np.ndarray] = []
    for _ in range(n_steps):
        observations.append({k: np.asarray(v) for k, v in obs.items()})
        obs_tensor = {k: torch.as_tensor(np.asarray(v)).unsqueeze(0) for k, v in obs.items()}
        action, state = model.act(obs_tensor, state, is_first, explore=False)
        is_first = torch.zeros(1)
        action_np = action[0].numpy()
        actions.append(action_np)
        obs, _, terminated, truncated, _ = env.step(action_np)
        if terminated or truncated:
            break
    return EpisodeWindow(
        obs={k: np.stack([o[k] for o in observations]) for k in observations[0]},
        actions=np.stack(actions),
    )


def imagine_window(model, window: EpisodeWindow, context: int) -> dict[str, np.ndarray]:
    """Decoded predictions for every step of ``window`` (posterior on ``context``, prior after)."""
    import torch

    n_steps = len(window.actions)
    prev_actions_T = np.zeros_like(window.actions)
    prev_actions_T[1:] = window.actions[:-1]
    context_obs = {k: torch.as_tensor(v[:context]).unsqueeze(0) for k, v in window.obs.items()}
    is_first = torch.zeros(1, context)
    is_first[0, 0] = 1.0
    out = model.imagine_future(
        context_obs,
        torch.as_tensor(prev_actions_T[:context]).unsqueeze(0),
        is_first,
        torch.as_tensor(prev_actions_T[context:n_steps]).unsqueeze(0),
    )
    return {k: v[0].detach().cpu().numpy() for k, v in out.items()}


def write_episode(
    out_dir: Path,
    window: EpisodeWindow,
    predicted: dict[str, np.ndarray],
    context: int,
    dense_names,
) -> dict[str, np.ndarray]:
    """All per-episode pictures and the error CSV; returns the per-step errors."""
    out_dir.mkdir(parents=True, exist_ok=True)
    true_images = window.obs.get("image")
    pred_images = predicted.get("image")
    true_dense = window.obs.get("dense")
    pred_dense = predicted.get("dense")
    errors = imagination.per_step_errors(true_images, pred_images, true_dense, pred_dense, context)
    imagination.write_errors_csv(errors, context, out_dir / "errors.csv")
    if true_images is not None and pred_images is not None:
        imagination.image_strip(true_images, pred_images, context, out_dir / "strip.png")
        imagination.truth_vs_prediction_gif(
            true_images, pred_images, context, out_dir / "truth_vs_prediction.gif"
        )
    if true_dense is not None and pred_dense is not None:
        imagination.dense_plot(true_dense, pred_dense, context, dense_names, out_dir / "dense.png")
    return errors


def run(
    checkpoint_path: str | Path,
    env_id: str | None = None,
    seed: int = 0,
    context: int = 5,
    horizon: int = 45,
    episodes: int = 3,
    out_dir: str | Path = "outputs/imagine",
) -> dict[str, Any]:
    """The whole tool as a function; returns the horizon summary it writes."""
    if context < 1 or horizon < 1 or episodes < 1:
        raise ValueError(
            f"context, horizon and episodes must be >= 1, got {context}, {horizon}, {episodes}"
        )
    from auv_ray.envs.navigation import DENSE_FEATURE_NAMES
    from auv_ray.experiments.environments import make_experiment_env
    from auv_ray.experiments.threads import limit_torch_threads

    limit_torch_threads()
    checkpoint = dreamer_checkpoint(checkpoint_path)
    model = load_world_model(checkpoint.module_path)
    env_id = env_id or checkpoint.env_id
    env = make_experiment_env(env_id, checkpoint.env_config, inject_faults=False)
    out = Path(out_dir)
    all_errors = []
    try:
        for episode in range(episodes):
            window = run_episode(env, model, seed + episode, context + horizon)
            if len(window.actions) <= context:
                logger.warning(
                    "episode %d ended after %d steps, before imagination began; skipped",
                    episode,
                    len(window.actions),
                )
                continue
            predicted = imagine_window(model, window, context)
            all_errors.append(
                write_episode(
                    out / f"episode_{episode}", window, predicted, context, DENSE_FEATURE_NAMES
                )
            )
    finally:
        env.close()
    if not all_errors:
        raise ValueError(
            f"every episode ended within the {context}-step context; nothing was imagined"
        )
    summary = imagination.horizon_summary(all_errors, context)
    imagination.write_summary_csv(summary, out / "error_vs_horizon.csv")
    imagination.plot_summary(summary, context, out / "error_vs_horizon.png")
    (out / "summary.md").write_text(
        imagination.summary_markdown(summary, context, str(checkpoint.path))
    )
    return summary


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m auv_ray.imagine",
        description="World-model predictions against reality, as pictures.",
    )
    parser.add_argument(
        "--checkpoint",
        required=True,
        help="DreamerV2 checkpoint (algorithm, trial or module folder)",
    )
    parser.add_argument(
        "--env", default=None, help="env id (default: the one the checkpoint was trained on)"
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="seed of episode 0 (episode K uses seed + K)"
    )
    parser.add_argument(
        "--context", type=int, default=5, help="real steps observed before imagining (thesis: 5)"
    )
    parser.add_argument("--horizon", type=int, default=45, help="imagined steps (thesis: 45)")
    parser.add_argument("--episodes", type=int, default=3, help="episodes to picture")
    parser.add_argument("--out", default="outputs/imagine", help="output folder")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        run(
            args.checkpoint,
            args.env,
            args.seed,
            args.context,
            args.horizon,
            args.episodes,
            args.out,
        )
    except (
        FileNotFoundError,
        ValueError,
    ) as error:  # CheckpointError and CheckpointNotFoundError too
        print(f"error: {error}", file=sys.stderr)
        return 2
    print(f"pictures and summary: {Path(args.out) / 'summary.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
