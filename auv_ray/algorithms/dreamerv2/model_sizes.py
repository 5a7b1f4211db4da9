"""Model-size presets for DreamerV2.

* ``nano`` — for unit tests: a full update runs in well under a second on one CPU core.
* ``small`` — for CPU experiments: one update at B 16 × L 50 on 64×64×3 image + dense obs takes a
  few seconds on one core.
* ``thesis`` — the thesis / DMC configuration (official ``dmc_vision`` rssm 200/200, 32×32 latents,
  MLPs 4×400, CNN depth 48): about 18 M parameters for the 64×64×3 image + 7-dim dense observation
  with a 2-d action (thesis Table 6.1).

Any field can be overridden from a plain dict (``resolve_model_size``), e.g.
``{"model_size": "small", "deter": 256}``.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from auv_ray.config_rules import POSITIVE_INT


@dataclasses.dataclass(frozen=True)
class ModelSize:
    """Sizes of every DreamerV2 network.

    Attributes:
        deter: GRU state size (deterministic part h).
        hidden: width of the RSSM's input and output layers.
        stoch: number of categorical latent variables.
        classes: classes per latent variable.
        cnn_depth: channel multiplier of the image encoder/decoder (depths d, 2d, 4d, 8d).
        mlp_units, mlp_layers: vector encoder/decoder MLPs.
        head_units, head_layers: reward and continue heads.
        actor_units, actor_layers, critic_units, critic_layers: behaviour networks.
        min_std: actor's minimum scale for continuous actions.
        ray_depth: channel multiplier of the rangefinder encoder, a 1-D CNN with circular
            padding over the rays of 2-D ``[channels, rays]`` observations (depths d, 2d, 4d, 8d);
            0 flattens those observations into the vector MLP instead.
    """

    deter: int
    hidden: int
    stoch: int
    classes: int
    cnn_depth: int
    mlp_units: int
    mlp_layers: int
    head_units: int
    head_layers: int
    actor_units: int
    actor_layers: int
    critic_units: int
    critic_layers: int
    min_std: float = 0.1
    ray_depth: int = 8


def _uniform(
    deter: int, hidden: int, stoch: int, classes: int, cnn_depth: int, units: int, layers: int
) -> ModelSize:
    return ModelSize(
        deter=deter,
        hidden=hidden,
        stoch=stoch,
        classes=classes,
        cnn_depth=cnn_depth,
        mlp_units=units,
        mlp_layers=layers,
        head_units=units,
        head_layers=layers,
        actor_units=units,
        actor_layers=layers,
        critic_units=units,
        critic_layers=layers,
    )


PRESETS: dict[str, ModelSize] = {
    "nano": _uniform(deter=32, hidden=32, stoch=4, classes=4, cnn_depth=4, units=32, layers=2),
    "small": _uniform(
        deter=200, hidden=200, stoch=16, classes=16, cnn_depth=16, units=200, layers=2
    ),
    "thesis": _uniform(
        deter=200, hidden=200, stoch=32, classes=32, cnn_depth=48, units=400, layers=4
    ),
}

DEFAULT_MODEL_SIZE = "small"  # DreamerV2Config's model_size default (settings.SETTINGS)
_INT_FIELDS = [f.name for f in dataclasses.fields(ModelSize) if f.name != "min_std"]


def resolve_model_size(model_config: dict[str, Any]) -> ModelSize:
    """Preset named by ``model_config["model_size"]`` (default :data:`DEFAULT_MODEL_SIZE`) with
    field overrides.

    Keys other than ``model_size`` and the :class:`ModelSize` fields are ignored here (the caller
    validates its own keys).
    """
    name = model_config.get("model_size", DEFAULT_MODEL_SIZE)
    if name not in PRESETS:
        raise ValueError(f"model_size must be one of {sorted(PRESETS)}, got {name!r}")
    overrides = {k: v for k, v in model_config.items() if k in _INT_FIELDS or k == "min_std"}
    for key, value in overrides.items():
        if key == "min_std":
            if not (isinstance(value, int | float) and value > 0):
                raise ValueError(
                    f"model_config['min_std'] must be a positive number, got {value!r}"
                )
        elif not POSITIVE_INT.contains(value):
            if key == "ray_depth" and value == 0:
                continue  # flatten the rays into the vector MLP
            raise ValueError(f"model_config[{key!r}] must be a positive integer, got {value!r}")
    return dataclasses.replace(PRESETS[name], **overrides)


MODEL_SIZE_FIELDS = tuple(f.name for f in dataclasses.fields(ModelSize))
