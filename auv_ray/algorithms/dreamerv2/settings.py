"""Every DreamerV2 hyperparameter, defined once: its default, its allowed values, its meaning.

``DreamerV2Config`` takes its attributes and the keywords of ``training()`` from
:data:`SETTINGS`, ``DreamerV2LossConfig`` its fields (the settings marked ``loss``), and
``DreamerV2Config.validate()`` its range checks. Defaults are the official DreamerV2
``configs.yaml`` values (Hafner et al. 2021, danijar/dreamerv2 @07d906e); paper Table D.1 and
thesis Table 3.7 values are noted where they differ; equation numbers refer to the paper.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

from auv_ray.algorithms.dreamerv2.model_sizes import DEFAULT_MODEL_SIZE, PRESETS
from auv_ray.config_rules import (
    FLAG,
    NON_NEGATIVE,
    NON_NEGATIVE_INT,
    POSITIVE,
    POSITIVE_INT,
    UNIT_INTERVAL,
    OneOf,
    OrNone,
    OrSchedule,
    Range,
    Rule,
    Weights,
)

MODEL_SIZES = tuple(PRESETS)
ACTOR_GRADS = ("auto", "dynamics", "reinforce", "both")
REWARD_TRANSFORMS = ("tanh", "identity")
PRECISIONS = ("float32", "bfloat16")
LEARNING_RATE = OrSchedule(POSITIVE)
#: ``train_every`` when neither it nor ``training_ratio`` is set (official ``train_every: 5``).
DEFAULT_TRAIN_EVERY = 5


@dataclass(frozen=True)
class PresetOverrides:
    """A mapping of model-size preset fields to values (the preset checks the values)."""

    def allowed(self) -> str:
        return "a mapping of model-size preset fields to values"

    def problem(self, value: Any) -> str | None:
        return None if isinstance(value, dict) else f"must be {self.allowed()}"


@dataclass(frozen=True)
class Setting:
    """One hyperparameter: default, allowed values, a one-line meaning (with its equation);
    ``loss`` marks a ``DreamerV2LossConfig`` field (named ``loss_name`` where that differs)."""

    default: Any
    rule: Rule
    doc: str
    loss: bool = False
    loss_name: str | None = None

    def fresh_default(self) -> Any:
        """The default, copied (a dict default is never shared between configs)."""
        return copy.deepcopy(self.default)


def _loss(default: Any, rule: Rule, doc: str, loss_name: str | None = None) -> Setting:
    return Setting(default, rule, doc, loss=True, loss_name=loss_name)


SETTINGS: dict[str, Setting] = {
    # Model.
    "model_size": Setting(
        DEFAULT_MODEL_SIZE, OneOf(MODEL_SIZES), "preset: nano (tests), small (CPU), thesis"
    ),
    "model_overrides": Setting(
        {}, PresetOverrides(), "preset fields to override, e.g. {deter: 64}"
    ),
    "expl_noise": Setting(
        0.0, UNIT_INTERVAL, "action noise when exploring (official 0.0: the actor's entropy only)"
    ),
    # Replayed sequences, official dataset {batch: 16, length: 50} (paper D.1: B = L = 50).
    "batch_size_B": Setting(16, POSITIVE_INT, "replayed sequences per update B"),
    "batch_length_L": Setting(50, Range(low=2, integer=True), "steps per replayed sequence L"),
    # Losses (DreamerV2LossConfig).
    "horizon_H": _loss(15, Range(low=2, integer=True), "imagination horizon H (§2.2)", "horizon"),
    "gamma": _loss(
        0.99,
        Range(low=0.0, high=1.0, low_open=True),
        "discount γ, eq. 4 (paper D.1, thesis Table 3.7: 0.995)",
    ),
    "lambda_": _loss(0.95, UNIT_INTERVAL, "λ of the λ-return V^λ, eq. 4"),
    "kl_balance": _loss(0.8, UNIT_INTERVAL, "α of KL balancing, eq. 2: weight of KL(sg(q) ‖ p)"),
    "kl_scale": _loss(1.0, NON_NEGATIVE, "β, the KL loss scale, eq. 2 (DMC 1.0, D.1 Atari 0.1)"),
    "kl_free_nats": _loss(
        1.0, NON_NEGATIVE, "free nats of the KL, eq. 2 (DMC and thesis 1.0, Atari 0.0)"
    ),
    "kl_free_avg": _loss(True, FLAG, "apply free nats after averaging over batch and time"),
    "loss_scales": _loss(
        {}, Weights(), "world-model term weights (reward, continue, obs keys); missing weigh 1.0"
    ),
    "pred_continue": _loss(True, FLAG, "learn the continue head (official pred_discount), else γ"),
    "reward_transform": _loss(
        "tanh", OneOf(REWARD_TRANSFORMS), "reward squashing, thesis eq. 3.14 (official tanh)"
    ),
    "actor_grad": _loss(
        "auto",
        OneOf(ACTOR_GRADS),
        "ρ of eq. 6: auto = reinforce for Discrete, dynamics for Box (official agent.py)",
    ),
    "actor_grad_mix": _loss(0.1, UNIT_INTERVAL, "dynamics weight of actor_grad both, eq. 6"),
    "actor_entropy": _loss(2e-3, NON_NEGATIVE, "entropy weight η, eq. 6 (Atari 1e-3, DMC 1e-4)"),
    "return_normalization": _loss(
        False, FLAG, "DreamerV3 eq. 7 (off in V2): actor returns / max(limit, S)"
    ),
    "return_norm_decay": _loss(
        0.99, Range(low=0.0, high=1.0, high_open=True), "EMA decay of S, the 5-95 % return range"
    ),
    "return_norm_limit": _loss(
        1.0, Range(low=0.0, low_open=True, high_open=True), "lower limit of the divisor S"
    ),
    "precision": _loss(
        "float32",
        OneOf(PRECISIONS),
        "bfloat16: products in bfloat16 under autocast, the rest float32 (official V2: float16)",
    ),
    # Optimisers, official common/tfutils.py (D.1 Atari lrs 2e-4 / 4e-5 / 1e-4; thesis 1e-5 all).
    "world_model_lr": Setting(1e-4, LEARNING_RATE, "world-model Adam learning rate"),
    "actor_lr": Setting(8e-5, LEARNING_RATE, "actor Adam learning rate"),
    "critic_lr": Setting(2e-4, LEARNING_RATE, "critic Adam learning rate"),
    "adam_eps": Setting(1e-5, POSITIVE, "Adam ε of all three optimisers"),
    "grad_clip_norm": Setting(100.0, POSITIVE, "global-norm gradient clip of each optimiser"),
    "weight_decay": Setting(
        1e-6, Range(low=0.0, high=1.0, high_open=True), "decoupled weight decay of each optimiser"
    ),
    "slow_critic_update": Setting(100, POSITIVE_INT, "updates between slow-critic copies (§2.2)"),
    "max_consecutive_nonfinite": Setting(
        10, NON_NEGATIVE_INT, "updates with non-finite gradients in a row before failing"
    ),
    # Schedule, official train.py (thesis: prefill 50000, train_every 10).
    "prefill_steps": Setting(10_000, NON_NEGATIVE_INT, "random-action env steps before training"),
    "pretrain_updates": Setting(
        1, NON_NEGATIVE_INT, "updates right after prefill, owing nothing to the schedule (DMC 100)"
    ),
    "training_ratio": Setting(
        None, OrNone(POSITIVE), "replayed rows per env step (DreamerV3 style); replaces train_every"
    ),
    "train_every": Setting(
        None,
        OrNone(POSITIVE_INT),
        f"env steps between update rounds ({DEFAULT_TRAIN_EVERY} when neither is set)",
    ),
    "train_steps": Setting(1, POSITIVE_INT, "updates per train_every round"),
    # Replay (official capacity 2e6; a 64×64×3 image row is 12 KiB).
    "replay_capacity": Setting(1_000_000, POSITIVE_INT, "FIFO replay capacity [rows]"),
    "replay_memory_check": Setting(True, FLAG, "refuse capacities whose rows exceed the memory"),
    "store_replay_in_checkpoint": Setting(False, FLAG, "save the replay with each checkpoint"),
    # Process.
    "torch_num_threads": Setting(1, OrNone(NON_NEGATIVE_INT), "torch threads (0/None: torch's)"),
    "keep_freed_memory": Setting(
        True, FLAG, "keep freed heap memory for the next update (glibc; heap_memory.py)"
    ),
}

#: The settings that are loss hyperparameters, by ``DreamerV2LossConfig`` field name.
LOSS_SETTINGS: dict[str, str] = {s.loss_name or n: n for n, s in SETTINGS.items() if s.loss}


def setting_errors(values: dict[str, Any]) -> list[str]:
    """One ``"<name>=<value> must be ..."`` per value of ``values`` (setting names) that its
    rule refuses; names that are not DreamerV2 settings are not checked."""
    errors = []
    for name, value in values.items():
        setting = SETTINGS.get(name)
        problem = None if setting is None else setting.rule.problem(value)
        if problem:
            errors.append(f"{name}={value!r} {problem}")
    return errors
