"""``DreamerV2LossConfig``: every hyperparameter of DreamerV2's losses, typed, with its checks.

Built once by :meth:`DreamerV2Config.loss_config` and handed through the RLModule to
:meth:`DreamerV2Model.compute_losses`. Defaults are the official DreamerV2 ``configs.yaml``
values (Hafner et al. 2021, danijar/dreamerv2 @07d906e); equation numbers refer to the paper.
Range checks live only here: :func:`loss_config_errors` lists every bad value, named as the
``DreamerV2Config`` attribute that sets it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

ACTOR_GRADS = ("auto", "dynamics", "reinforce", "both")
REWARD_TRANSFORMS = ("tanh", "identity")
PRECISIONS = ("float32", "bfloat16")


def _field(
    default: Any, check: tuple[Any, ...], config_name: str | None = None, **kwargs: Any
) -> Any:
    return dataclasses.field(
        default=default, metadata={"check": check, "config_name": config_name}, **kwargs
    )


@dataclasses.dataclass(frozen=True)
class DreamerV2LossConfig:
    """Loss hyperparameters of DreamerV2 (one line each: meaning, equation, official value)."""

    gamma: float = _field(0.99, ("range", 0.0, 1.0, False, True))  # γ, eq. 4 (D.1/thesis 0.995)
    lambda_: float = _field(0.95, ("range", 0.0, 1.0, True, True))  # λ of the λ-return, eq. 4
    horizon: int = _field(15, ("int", 2), config_name="horizon_H")  # imagination horizon H, §2.2
    kl_balance: float = _field(0.8, ("range", 0.0, 1.0, True, True))  # α of KL balancing, eq. 2
    kl_free_nats: float = _field(1.0, ("min", 0.0))  # free nats (DMC/thesis 1.0, Atari 0.0)
    kl_free_avg: bool = _field(True, ("bool",))  # clamp after averaging over batch and time
    kl_scale: float = _field(1.0, ("min", 0.0))  # β, eq. 2 (DMC 1.0, Atari 0.1)
    # Per world-model term ("reward", "continue", observation keys); missing terms weigh 1.0.
    loss_scales: dict[str, float] = _field(None, ("scales",))
    actor_grad: str = _field("auto", ("choice", ACTOR_GRADS))  # ρ of eq. 6 ("auto": by space)
    actor_grad_mix: float = _field(0.1, ("range", 0.0, 1.0, True, True))  # dynamics weight, both
    actor_entropy: float = _field(2e-3, ("min", 0.0))  # η, eq. 6 (Atari 1e-3, DMC 1e-4)
    reward_transform: str = _field("tanh", ("choice", REWARD_TRANSFORMS))  # thesis eq. 3.14
    pred_continue: bool = _field(True, ("bool",))  # learn the continue head, else disc = γ
    # DreamerV3 (Hafner et al. 2023, eq. 7), off in DreamerV2: actor returns / max(limit, S).
    return_normalization: bool = _field(False, ("bool",))
    return_norm_decay: float = _field(0.99, ("range", 0.0, 1.0, True, False))  # EMA decay of S
    return_norm_limit: float = _field(1.0, ("range", 0.0, float("inf"), False, False))
    # "bfloat16": matrix products and convolutions in bfloat16 under autocast, everything else
    # (weights, recurrent state, distributions, losses, optimiser) float32. Official V2 trains
    # in mixed float16 on GPUs (``precision: 16``); bfloat16 needs no loss scaling.
    precision: str = _field("float32", ("choice", PRECISIONS))

    def __post_init__(self) -> None:
        object.__setattr__(self, "loss_scales", dict(self.loss_scales or {}))
        errors = loss_config_errors(dataclasses.asdict(self))
        if errors:
            raise ValueError("DreamerV2LossConfig: " + "; ".join(errors))

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any] | DreamerV2LossConfig) -> DreamerV2LossConfig:
        """A config from field overrides; unknown keys raise ``ValueError`` naming them."""
        if isinstance(values, DreamerV2LossConfig):
            return values
        unknown = sorted(set(values) - set(FIELD_NAMES))
        if unknown:
            raise ValueError(
                f"unknown loss hyperparameters {unknown}; allowed: {', '.join(FIELD_NAMES)}"
            )
        return cls(**values)

    def with_actor_grad(self, actor_grad: str) -> DreamerV2LossConfig:
        return dataclasses.replace(self, actor_grad=actor_grad)


FIELDS = {f.name: f for f in dataclasses.fields(DreamerV2LossConfig)}
FIELD_NAMES = tuple(FIELDS)


def config_name(field_name: str) -> str:
    """The ``DreamerV2Config`` attribute that sets a loss field (mostly the same name)."""
    return FIELDS[field_name].metadata["config_name"] or field_name


def check_value(check: tuple[Any, ...], value: Any) -> str | None:
    """What is wrong with ``value`` under ``check`` (a field's check, e.g. ``("bool",)``), or
    None."""
    kind = check[0]
    if kind == "bool":
        return None if isinstance(value, bool) else "must be True or False"
    if kind == "choice":
        return None if value in check[1] else f"is unknown; allowed: {', '.join(check[1])}"
    if kind == "scales":
        ok = value is None or (
            isinstance(value, Mapping) and all(isinstance(v, int | float) for v in value.values())
        )
        return None if ok else "must be a dict of term name -> float"
    if kind == "int":
        ok = isinstance(value, int) and not isinstance(value, bool) and value >= check[1]
        return None if ok else f"must be an int >= {check[1]}"
    if not isinstance(value, int | float) or isinstance(value, bool):
        return "must be a number"
    if kind == "min":
        return None if value >= check[1] else f"must be >= {check[1]}"
    _, low, high, low_closed, high_closed = check
    inside = (value >= low if low_closed else value > low) and (
        value <= high if high_closed else value < high
    )
    brackets = ("[" if low_closed else "(", "]" if high_closed else ")")
    return None if inside else f"must lie in {brackets[0]}{low:g}, {high:g}{brackets[1]}"


def loss_config_errors(values: Mapping[str, Any]) -> list[str]:
    """One message per bad value, e.g. ``"kl_balance=1.5 must lie in [0, 1]"``."""
    errors = []
    for name, value in values.items():
        problem = check_value(FIELDS[name].metadata["check"], value)
        if problem:
            errors.append(f"{config_name(name)}={value!r} {problem}")
    return errors


__all__ = [
    "ACTOR_GRADS",
    "PRECISIONS",
    "REWARD_TRANSFORMS",
    "DreamerV2LossConfig",
    "check_value",
    "loss_config_errors",
]
