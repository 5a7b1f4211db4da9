"""The pieces of ``python -m auv_ray.imagine``: a DreamerV2 checkpoint's world model, an episode
run by the agent, its imagined continuation, and the per-episode pictures and error tables.

Time alignment: observation ``t`` is what the agent saw before its action ``a_t``; the model
receives ``a_{t-1}`` with observation ``t`` (zero at the episode start), so the imagined step
``C + k`` is driven by ``a_{C+k-1}``.
"""

from __future__ import annotations

import logging
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from auv_ray.interpret import image_metrics, imagination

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
    """The real steps of one episode window: observations [T, ...] (a dict, or a flat vector
    [T, D]), the actions taken [T, A], the rewards that followed them [T] and, for image
    observations, the env's obstacle label maps and nothing-there frames of the same steps."""

    obs: dict[str, np.ndarray] | np.ndarray
    actions: np.ndarray
    labels: np.ndarray | None = None
    empty_images: np.ndarray | None = None
    rewards: np.ndarray | None = None


class _ImageExtras:
    """Per step of an image env: which obstacle each pixel shows, and the nothing-there frame."""

    def __init__(self, env):
        from auv_ray.envs.auv_env import IMAGE_SIZE_PX, IMAGE_TRAIL_S, IMAGE_VIEW_M
        from auv_ray.envs.image import EgoImageRenderer

        self._env = env.unwrapped
        self._labels = EgoImageRenderer(IMAGE_SIZE_PX, IMAGE_VIEW_M, IMAGE_TRAIL_S)
        self._empty = EgoImageRenderer(IMAGE_SIZE_PX, IMAGE_VIEW_M, IMAGE_TRAIL_S)

    def __call__(self) -> tuple[np.ndarray, np.ndarray]:
        from auv_ray.envs.image import nothing_there_scene

        scene = self._env.scene
        return self._labels.obstacle_labels(scene), self._empty.render(nothing_there_scene(scene))


def run_episode(env, model, seed: int, n_steps: int) -> EpisodeWindow:
    """Act with the model's policy (mode) for up to ``n_steps`` observations."""
    import torch

    from auv_ray.evaluation.policy import batch_of_one

    state = model.initial_state(1)
    is_first = torch.ones(1)

    def next_action(obs, info) -> np.ndarray:
        nonlocal state, is_first
        action, state = model.act(batch_of_one(obs), state, is_first, explore=False)
        is_first = torch.zeros(1)
        return action[0].numpy()

    return record_window(env, next_action, seed, n_steps)


def record_window(env, next_action, seed: int, n_steps: int, extras: bool = True) -> EpisodeWindow:
    """Up to ``n_steps`` observations of ``env`` reset with ``seed``, acting with
    ``next_action(obs, info) -> action`` (``info`` of the reset or the last step); with
    ``extras`` (and an image observation) the obstacle label maps and nothing-there frames too."""
    obs, info = env.reset(seed=seed)
    image_extras = (
        _ImageExtras(env) if extras and isinstance(obs, dict) and "image" in obs else None
    )
    observations, actions, rewards, labels, empty_images = [], [], [], [], []
    for _ in range(n_steps):
        observations.append(obs)
        if image_extras is not None:
            label_map, empty = image_extras()
            labels.append(label_map)
            empty_images.append(empty)
        action_np = np.asarray(next_action(obs, info))
        actions.append(action_np)
        obs, reward, terminated, truncated, info = env.step(action_np)
        rewards.append(reward)
        if terminated or truncated:
            break
    stacked: dict[str, np.ndarray] | np.ndarray
    if isinstance(observations[0], dict):
        stacked = {k: np.stack([np.asarray(o[k]) for o in observations]) for k in observations[0]}
    else:
        stacked = np.stack([np.asarray(o) for o in observations])
    return EpisodeWindow(
        obs=stacked,
        actions=np.stack(actions),
        labels=np.stack(labels) if labels else None,
        empty_images=np.stack(empty_images) if empty_images else None,
        rewards=np.asarray(rewards, dtype=np.float32),
    )


def imagine_window(model, window: EpisodeWindow, context: int) -> dict[str, np.ndarray]:
    """Decoded predictions for every step of ``window`` (posterior on ``context``, prior after)."""
    import torch

    n_steps = len(window.actions)
    prev_actions_T = np.zeros_like(window.actions)
    prev_actions_T[1:] = window.actions[:-1]
    context_obs: dict[str, torch.Tensor] | torch.Tensor
    if isinstance(window.obs, dict):
        context_obs = {k: torch.as_tensor(v[:context]).unsqueeze(0) for k, v in window.obs.items()}
    else:
        context_obs = torch.as_tensor(window.obs[:context]).unsqueeze(0)
    is_first = torch.zeros(1, context)
    is_first[0, 0] = 1.0
    out = model.imagine_future(
        context_obs,
        torch.as_tensor(prev_actions_T[:context]).unsqueeze(0),
        is_first,
        torch.as_tensor(prev_actions_T[context:n_steps]).unsqueeze(0),
    )
    return {k: v[0].detach().cpu().float().numpy() for k, v in out.items()}


@dataclass(frozen=True)
class Modalities:
    """One window's observations or predictions split by what they show: image ``[T, H, W, 3]``
    uint8, dense ``[T, D]`` and rangefinder closeness ``[T, rays or sectors]``, each or None."""

    image: np.ndarray | None
    dense: np.ndarray | None
    ranges: np.ndarray | None


def split_modalities(values, n_dense: int) -> Modalities:
    """Observations (a dict, or the flat vector: dense, then closeness, radial and lateral
    speed per sector) or the world model's decoded predictions of them."""
    if isinstance(values, dict) and "obs" in values and "dense" not in values:
        values = values["obs"]  # a flat observation's prediction, under the model's single key
    if not isinstance(values, dict):
        flat = np.asarray(values)
        n_sectors = (flat.shape[-1] - n_dense) // 3
        return Modalities(None, flat[..., :n_dense], flat[..., n_dense : n_dense + n_sectors])
    image = values.get("image")
    lidar = values.get("lidar")
    return Modalities(
        None if image is None else np.asarray(image).astype(np.uint8),
        values.get("dense"),
        None if lidar is None else np.asarray(lidar)[:, 0],
    )


def range_angles(env, n_values: int) -> np.ndarray:
    """Body angle [rad] of each rangefinder value: the rays', or each sector's mean ray angle."""
    from auv_ray.envs.lidar import sector_of_ray

    rangefinder = env.unwrapped.rangefinder
    angles = rangefinder.ray_angles_body_rad
    if n_values == rangefinder.n_rays:
        return np.asarray(angles)
    sector = sector_of_ray(rangefinder.n_rays, n_values)
    return np.array([angles[sector == k].mean() for k in range(n_values)])


def write_episode(
    out_dir: Path,
    window: EpisodeWindow,
    predicted: dict[str, np.ndarray],
    context: int,
    env,
    with_pictures: bool = True,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray] | None]:
    """The per-episode error CSV and, ``with_pictures``, the pictures; returns the per-step errors
    and, for image models, the per-class pixel counts."""
    from auv_ray.envs.image import IMAGE_COLOURS_BY_NAME
    from auv_ray.envs.navigation import DENSE_FEATURE_NAMES, N_DENSE

    out_dir.mkdir(parents=True, exist_ok=True)
    truth, pred = split_modalities(window.obs, N_DENSE), split_modalities(predicted, N_DENSE)
    errors = imagination.per_step_errors(
        truth.image,
        pred.image,
        truth.dense,
        pred.dense,
        context,
        empty_images_T=window.empty_images,
        true_ranges_T=truth.ranges,
        pred_ranges_T=pred.ranges,
    )
    imagination.write_errors_csv(errors, context, out_dir / "errors.csv")
    counts = None
    if truth.image is not None and pred.image is not None:
        counts = image_metrics.class_counts(
            truth.image, pred.image, IMAGE_COLOURS_BY_NAME, window.labels, context
        )
    if not with_pictures:
        return errors, counts
    if truth.image is not None and pred.image is not None:
        imagination.image_strip(truth.image, pred.image, context, out_dir / "strip.png")
        imagination.truth_vs_prediction_gif(
            truth.image, pred.image, context, out_dir / "truth_vs_prediction.gif"
        )
    if truth.dense is not None and pred.dense is not None:
        imagination.dense_plot(
            truth.dense, pred.dense, context, DENSE_FEATURE_NAMES, out_dir / "dense.png"
        )
    if truth.ranges is not None and pred.ranges is not None:
        imagination.rangefinder_plot(
            truth.ranges,
            pred.ranges,
            range_angles(env, truth.ranges.shape[1]),
            env.unwrapped.rangefinder.range_m,
            context,
            out_dir / "rangefinder.png",
        )
    return errors, counts


def imagine_episodes(env, model, seeds, context, horizon, out: Path, pictures: int):
    """Per-step errors and (image models) class counts of each episode that outlasts the
    context; pictures for the first ``pictures`` episodes, errors.csv for every one."""
    from tqdm import tqdm

    all_errors, all_counts = [], []
    progress = tqdm(seeds, desc="imagine", unit="episode", disable=not sys.stderr.isatty())
    for episode, episode_seed in enumerate(progress):
        window = run_episode(env, model, episode_seed, context + horizon)
        if len(window.actions) <= context:
            logger.warning(
                "episode %d ended after %d steps, before imagination began; skipped",
                episode,
                len(window.actions),
            )
            continue
        predicted = imagine_window(model, window, context)
        errors, counts = write_episode(
            out / f"episode_{episode}", window, predicted, context, env, episode < pictures
        )
        all_errors.append(errors)
        if counts is not None:
            all_counts.append(counts)
            if not progress.disable:  # re-pooling every episode is only worth it on a terminal
                pooled = image_metrics.pooled_counts(all_counts)
                recall = image_metrics.rates(pooled)["path_recall"]
                progress.set_postfix(path_recall=f"{np.nanmean(recall):.2f}")
    return all_errors, all_counts
