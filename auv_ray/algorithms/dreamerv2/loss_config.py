"""``DreamerV2LossConfig``: every hyperparameter of DreamerV2's losses, typed and checked.

Built once by :meth:`DreamerV2Config.loss_config` and handed through the RLModule to
:meth:`DreamerV2Model.compute_losses`. Each field's default, allowed values and meaning are the
entry of the same name in :data:`~auv_ray.algorithms.dreamerv2.settings.SETTINGS` (``horizon``
is the setting ``horizon_H``); errors name the ``DreamerV2Config`` setting.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from auv_ray.algorithms.dreamerv2.settings import (
    ACTOR_GRADS,
    LOSS_SETTINGS,
    PRECISIONS,
    REWARD_TRANSFORMS,
    SETTINGS,
    setting_errors,
)


def _field(loss_name: str) -> Any:
    setting = SETTINGS[LOSS_SETTINGS[loss_name]]
    if isinstance(setting.default, dict):
        return dataclasses.field(default_factory=setting.fresh_default)
    return dataclasses.field(default=setting.default)


@dataclasses.dataclass(frozen=True)
class DreamerV2LossConfig:
    """Loss hyperparameters of DreamerV2 (see ``SETTINGS`` for each one's meaning)."""

    gamma: float = _field("gamma")
    lambda_: float = _field("lambda_")
    horizon: int = _field("horizon")
    kl_balance: float = _field("kl_balance")
    kl_free_nats: float = _field("kl_free_nats")
    kl_free_avg: bool = _field("kl_free_avg")
    kl_scale: float = _field("kl_scale")
    loss_scales: dict[str, float] = _field("loss_scales")
    actor_grad: str = _field("actor_grad")
    actor_grad_mix: float = _field("actor_grad_mix")
    actor_entropy: float = _field("actor_entropy")
    reward_transform: str = _field("reward_transform")
    pred_continue: bool = _field("pred_continue")
    return_normalization: bool = _field("return_normalization")
    return_norm_decay: float = _field("return_norm_decay")
    return_norm_limit: float = _field("return_norm_limit")
    precision: str = _field("precision")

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


FIELD_NAMES = tuple(f.name for f in dataclasses.fields(DreamerV2LossConfig))


def config_name(field_name: str) -> str:
    """The ``DreamerV2Config`` setting of a loss field (mostly the same name)."""
    return LOSS_SETTINGS[field_name]


def loss_config_errors(values: Mapping[str, Any]) -> list[str]:
    """One message per bad value, e.g. ``"kl_balance=1.5 must be a number in [0, 1]"``."""
    return setting_errors({config_name(name): value for name, value in values.items()})


__all__ = [
    "ACTOR_GRADS",
    "PRECISIONS",
    "REWARD_TRANSFORMS",
    "DreamerV2LossConfig",
    "loss_config_errors",
]
