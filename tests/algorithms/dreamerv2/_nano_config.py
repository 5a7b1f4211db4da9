"""The tiny DreamerV2 that the algorithm tests train: nano model on Pendulum-v1 (or ``env``),
B = 4, L = 8, H = 5, 64 prefill steps, training ratio 16, sampled in the test's process."""

from __future__ import annotations

from auv_ray.algorithms.dreamerv2 import DreamerV2Config

NANO_B, NANO_L, NANO_H = 4, 8, 5
NANO_TRAINING = {
    "model_size": "nano",
    "batch_size_B": NANO_B,
    "batch_length_L": NANO_L,
    "horizon_H": NANO_H,
    "prefill_steps": 64,
    "training_ratio": 16.0,
}
NANO_FRAGMENT = 8  # env steps per sample


def build_nano_config(
    env: str = "Pendulum-v1", env_config: dict | None = None, **training
) -> DreamerV2Config:
    """The nano config on ``env``; ``training`` keywords override or add training settings."""
    return (
        DreamerV2Config()
        .environment(env, env_config=env_config or {})
        .env_runners(
            num_env_runners=0, num_envs_per_env_runner=1, rollout_fragment_length=NANO_FRAGMENT
        )
        .training(**{**NANO_TRAINING, **training})
        .reporting(min_sample_timesteps_per_iteration=32)
        .debugging(seed=0)
    )
