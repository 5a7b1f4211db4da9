"""The arms of ``benchmarks/dreamer_ablation.py``: the tasks, and each arm as its changes to the
DreamerV2 of a sweep file (``BASE_SWEEP`` at ``BASE_BUDGET``), in order of importance."""

from __future__ import annotations

from dataclasses import dataclass, field

from learning_common import arm_plan, dreamer_reporting


@dataclass(frozen=True)
class Task:
    env_id: str
    env_config: dict  # the observation; the task itself is as registered


def _task(env_id: str, *, image: bool = False, lidar: bool = False, vector: bool = False) -> Task:
    return Task(env_id, {"observation": {"image": image, "lidar": lidar, "vector": vector}})


TASKS = {
    "path_following": _task("auv_ray/PathFollowing-v0"),  # the 7 dense features alone
    "moving_obstacles": _task("auv_ray/MovingObstacles-v0", vector=True),  # dense + 9 sectors
    # The thesis configuration: the 64x64 RGB ego image + the 7 dense features.
    "moving_obstacles_image": _task("auv_ray/MovingObstacles-v0", image=True),
    # Thesis §7.2.1: the full rangefinder (closeness and two velocities per ray, 3 x 256) + dense.
    "moving_obstacles_lidar": _task("auv_ray/MovingObstacles-v0", lidar=True),
}

#: Every arm is this sweep's DreamerV2 at this budget (tune_configs/blocks/dreamerv2_cpu.yaml:
#: small model, B 16 x L 32, H 15, tanh rewards, DMC learning rates) with the arm's changes.
BASE_SWEEP, BASE_BUDGET = "path_following", "full"
#: The settings with which DreamerV2 idled (benchmarks/dreamer_learning.py before the fix), as
#: changes to the base (None: the DreamerV2 default): entropy 1e-4, gamma 0.995, prefill 5000,
#: an update every 10 env steps, no pretraining, 2000-step training episodes.
CURRENT = {
    "actor_entropy": 1e-4,
    "gamma": 0.995,
    "prefill_steps": 5000,
    "train_every": 10,
    "pretrain_updates": 0,
    "return_normalization": None,
    "replay_capacity": None,
}
CURRENT_EPISODES = {"max_episode_steps": None}
#: The five changes of the first probe, as (training settings, training-env settings).
PROBE_TRAINING = {"actor_entropy": 3e-3, "train_every": 5, "prefill_steps": 3000, "gamma": 0.99}
PROBE_EPISODES = {"max_episode_steps": 300}


@dataclass(frozen=True)
class Arm:
    name: str
    what: str
    training: dict = field(default_factory=dict)  # over CURRENT
    episodes: dict = field(default_factory=dict)  # training env only, over CURRENT_EPISODES

    def plan(self, task: Task, eval_every: int):
        """The arm's resolved experiment: the base sweep's DreamerV2 with :meth:`overrides`."""
        return arm_plan(BASE_SWEEP, BASE_BUDGET, "dreamerv2", self.overrides(task, eval_every))

    def overrides(self, task: Task, eval_every: int) -> dict:
        """The arm's changes to the base sweep's DreamerV2, for ``learning_common.arm_plan``."""
        return {
            "env": task.env_id,
            "env_config": task.env_config,
            "training": {**CURRENT, **self.training},
            "training_episode_limits": {**CURRENT_EPISODES, **self.episodes},
            "reporting": dreamer_reporting(eval_every),
        }


def _probe(name: str, what: str, training=None, episodes=None, drop=()) -> Arm:
    t = {**PROBE_TRAINING, **(training or {})}
    e = {**PROBE_EPISODES, **(episodes or {})}
    for key in drop:
        t.pop(key, None)
        e.pop(key, None)
    return Arm(name, what, t, e)


#: The training changes of the image arm ``retnorm-entropy1e-2-bf16-kl0.1`` (over the probe's),
#: which the larger image arm builds on.
KL01_IMAGE_TRAINING = {
    "return_normalization": True,
    "actor_entropy": 1e-2,
    "precision": "bfloat16",
    "kl_scale": 0.1,
    "replay_capacity": 200_000,  # 2.5 GB of image rows, not the default 12.3 GB
}
#: In order of importance: the first seven name which of the probe's changes matter.
ARMS = (
    Arm("current", "the shipped settings that idled"),
    _probe("probe", "the five changes together"),
    _probe(
        "probe-no-cap", "probe without the 300-step training episodes", drop=["max_episode_steps"]
    ),
    _probe("probe-no-entropy", "probe with actor_entropy 1e-4", drop=["actor_entropy"]),
    _probe("probe-no-every5", "probe with an update every 10 env steps", drop=["train_every"]),
    _probe("probe-no-prefill", "probe with prefill 5000", drop=["prefill_steps"]),
    _probe("probe-no-gamma", "probe with gamma 0.995", drop=["gamma"]),
    _probe(
        "probe-retnorm", "probe + DreamerV3 return normalisation", {"return_normalization": True}
    ),
    Arm(
        "current-retnorm",
        "current + DreamerV3 return normalisation",
        {"return_normalization": True},
    ),
    _probe(
        "probe-pretrain",
        "probe + pretrain 100 + an update every 3",
        {"pretrain_updates": 100, "train_every": 3},
    ),
    _probe("probe-reinforce", "probe with actor_grad reinforce", {"actor_grad": "reinforce"}),
    _probe("probe-both", "probe with actor_grad both (mix 0.1)", {"actor_grad": "both"}),
    _probe("probe-noise", "probe + expl_noise 0.3", {"expl_noise": 0.3}),
    _probe(
        "retnorm-entropy1e-2",
        "probe + return normalisation + actor_entropy 1e-2",
        {"return_normalization": True, "actor_entropy": 1e-2},
    ),
    _probe(
        "retnorm-entropy1e-2-width64",
        "retnorm-entropy1e-2 with every width 64 instead of 200 (3x cheaper updates)",
        {
            "return_normalization": True,
            "actor_entropy": 1e-2,
            "model_overrides": {
                key: 64
                for key in (
                    "deter",
                    "hidden",
                    "mlp_units",
                    "head_units",
                    "actor_units",
                    "critic_units",
                )
            },
        },
    ),
    _probe(
        "retnorm-entropy1e-2-bf16",
        "retnorm-entropy1e-2 with bfloat16 mixed precision (matrix products in bfloat16)",
        {"return_normalization": True, "actor_entropy": 1e-2, "precision": "bfloat16"},
    ),
    _probe(
        "retnorm-entropy1e-2-bf16-kl0.1",
        "retnorm-entropy1e-2-bf16 with KL scale 0.1 (official Atari) instead of 1.0 (DMC): a "
        "small, low-contrast obstacle is worth a few nats of reconstruction, about what encoding "
        "it costs at scale 1.0",
        KL01_IMAGE_TRAINING,
    ),
    _probe(
        "retnorm-entropy1e-2-bf16-kl0.1-cnn32-z32",
        "retnorm-entropy1e-2-bf16-kl0.1 with the thesis's 32 x 32 latent (instead of 16 x 16) and "
        "image encoder/decoder depth 32 (DreamerV2's DMC depth of the paper era; the small model "
        "has 16): at 16 x 16 and 16 the posterior drew 9 % of the path's colour and 7 % of the "
        "vessels' at their true pixels after 49 k env steps, and what is new in a frame reaches "
        "the decoder only through the latent (at most 64 bits a step at 16 x 16)",
        {**KL01_IMAGE_TRAINING, "model_overrides": {"cnn_depth": 32, "stoch": 32, "classes": 32}},
    ),
    _probe(
        "retnorm-entropy1e-2-bf16-kl0.1-cnn32",
        "retnorm-entropy1e-2-bf16-kl0.1 with image encoder/decoder depth 32 and the small model's "
        "16 x 16 latent: the depth of the arm above without its latent",
        {**KL01_IMAGE_TRAINING, "model_overrides": {"cnn_depth": 32}},
    ),
    _probe(
        "retnorm-entropy1e-2-bf16-kl0.1-z32",
        "retnorm-entropy1e-2-bf16-kl0.1 with the thesis's 32 x 32 latent and the small model's "
        "image depth 16: the latent of the arm above without its 1.5x dearer encoder and decoder",
        {**KL01_IMAGE_TRAINING, "model_overrides": {"stoch": 32, "classes": 32}},
    ),
    _probe(
        "retnorm-both",
        "probe + return normalisation + actor_grad both (mix 0.1)",
        {"return_normalization": True, "actor_grad": "both"},
    ),
    _probe(
        "retnorm-reinforce",
        "probe + return normalisation + actor_grad reinforce",
        {"return_normalization": True, "actor_grad": "reinforce"},
    ),
    _probe(
        "retnorm-horizon30",
        "probe + return normalisation + imagination horizon 30",
        {"return_normalization": True, "horizon_H": 30},
    ),
    _probe(
        "retnorm-entropy1e-2-horizon30",
        "probe + return normalisation + actor_entropy 1e-2 + horizon 30",
        {"return_normalization": True, "actor_entropy": 1e-2, "horizon_H": 30},
    ),
    _probe(
        "probe-threshold",
        "probe, training episodes end below return −300 instead of at 300 steps",
        episodes={"min_cumulative_reward": -300.0},
        drop=["max_episode_steps"],
    ),
)
ARMS_BY_NAME = {arm.name: arm for arm in ARMS}

CURVE_COLUMNS = (
    "env_steps",
    "wall_s",
    "updates",
    "eval_episodes",
    "eval_success_rate",
    "eval_return_mean",
    "entropy_dim0",
    "entropy_dim1",
    "thrust_small_heading",
    "thrust_large_heading",
    "train_episode_return_mean",
    "wm_loss",
)
INT_COLUMNS = ("env_steps", "updates", "eval_episodes")
#: The four panels of curves.png.
CURVE_KEYS = ("eval_success_rate", "eval_return_mean", "thrust_small_heading", "entropy_dim0")
CURVE_TITLES = (
    "greedy success, held-out seeds",
    "greedy return",
    "greedy thrust fraction on replay states facing the path (|χ| < 45°)",
    "actor entropy of the thrust dimension (−1.58: pinned to a bound)",
)
