"""DreamerV2Config: builder, schedule, and validate() messages that name the bad setting."""

import dataclasses
import inspect

import gymnasium as gym
import numpy as np
import pytest
from ray.rllib.core.rl_module.rl_module import RLModuleSpec

from auv_ray.algorithms.dreamerv2 import DreamerV2, DreamerV2Config, DreamerV2TorchRLModule
from auv_ray.algorithms.dreamerv2.loss_config import DreamerV2LossConfig
from auv_ray.algorithms.dreamerv2.settings import LOSS_SETTINGS, SETTINGS
from auv_ray.algorithms.dreamerv2.spaces import check_spaces, resolve_actor_grad

from ._nano_config import build_nano_config


def small_config(**training):
    """The tests' nano config with no update schedule of its own (the official every 5)."""
    return build_nano_config(**{"training_ratio": None, **training})


def test_builder_sets_values_and_defaults_follow_the_official_config():
    config = small_config(kl_balance=0.7, actor_entropy=1e-4, gamma=0.995)
    assert config.algo_class is DreamerV2
    assert (config.batch_size_B, config.batch_length_L, config.horizon_H) == (4, 8, 5)
    assert config.kl_balance == 0.7 and config.actor_entropy == 1e-4 and config.gamma == 0.995
    defaults = DreamerV2Config()
    assert (defaults.batch_size_B, defaults.batch_length_L, defaults.horizon_H) == (16, 50, 15)
    assert (defaults.world_model_lr, defaults.actor_lr, defaults.critic_lr) == (1e-4, 8e-5, 2e-4)
    assert defaults.adam_eps == 1e-5 and defaults.grad_clip_norm == 100.0
    assert defaults.weight_decay == 1e-6 and defaults.slow_critic_update == 100
    assert defaults.schedule == ("every", 5.0)
    config.validate()


def test_schedule_is_ratio_when_training_ratio_is_set():
    assert small_config(training_ratio=32).schedule == ("ratio", 32.0)
    assert small_config(train_every=10).schedule == ("every", 10.0)


def test_loss_config_and_model_config_reach_the_module():
    config = small_config(kl_scale=0.1, loss_scales={"reward": 2.0}).debugging(seed=3)
    loss_config = config.loss_config()
    assert loss_config.kl_scale == 0.1 and loss_config.loss_scales == {"reward": 2.0}
    assert loss_config.horizon == 5 and loss_config.actor_grad == "auto"
    model_config = config.model_config
    assert model_config["model_size"] == "nano" and model_config["seed"] == 3
    assert DreamerV2LossConfig(**model_config["dreamer_loss"]) == loss_config
    module = config.get_rl_module_spec(
        env=None,
        spaces={
            "default_policy": (gym.spaces.Box(-1, 1, (3,), np.float32), gym.spaces.Box(-1, 1, (2,)))
        },
    ).build()
    # The module types the config once; the model resolves "auto" by its (Box) action space.
    assert module.loss_config == loss_config
    assert resolve_actor_grad(module.loss_config.actor_grad, module.model.action_space) == (
        "dynamics"
    )


def test_loss_config_defaults_are_the_official_dreamerv2_values():
    defaults = DreamerV2LossConfig()
    assert (defaults.gamma, defaults.lambda_, defaults.horizon) == (0.99, 0.95, 15)
    assert (defaults.kl_balance, defaults.kl_free_nats, defaults.kl_scale) == (0.8, 1.0, 1.0)
    assert defaults.actor_entropy == 2e-3 and defaults.actor_grad_mix == 0.1
    assert defaults.reward_transform == "tanh" and defaults.pred_continue
    assert not defaults.return_normalization  # a DreamerV3 technique, off by default
    assert defaults.precision == "float32"
    assert DreamerV2Config().loss_config() == defaults


@pytest.mark.parametrize(
    ("overrides", "fragment"),
    [
        ({"kl_balance": 2.0}, "kl_balance=2.0 must be a number in [0, 1]"),
        ({"horizon": 1}, "horizon_H=1 must be an integer >= 2"),
        ({"return_norm_decay": 1.0}, "return_norm_decay=1.0 must be a number in [0, 1)"),
        ({"return_norm_limit": 0.0}, "return_norm_limit=0.0 must be a number > 0"),
        ({"pred_continue": 1}, "pred_continue=1 must be true or false"),
        ({"actor_grad": "up"}, "actor_grad='up' must be one of auto, dynamics, reinforce, both"),
        ({"precision": "float16"}, "precision='float16' must be one of float32, bfloat16"),
    ],
)
def test_loss_config_range_checks_name_the_setting(overrides, fragment):
    with pytest.raises(ValueError, match="DreamerV2LossConfig") as info:
        DreamerV2LossConfig(**overrides)
    assert fragment in str(info.value)


def test_loss_config_from_mapping_rejects_unknown_keys():
    with pytest.raises(ValueError, match=r"unknown loss hyperparameters \['horizont'\]"):
        DreamerV2LossConfig.from_mapping({"horizont": 3})
    config = DreamerV2LossConfig.from_mapping({"horizon": 3})
    assert config.horizon == 3 and DreamerV2LossConfig.from_mapping(config) is config


@pytest.mark.parametrize(
    ("training", "fragment"),
    [
        ({"batch_length_L": 1}, "batch_length_L=1"),
        ({"horizon_H": 1}, "horizon_H=1"),
        ({"kl_balance": 1.5}, "kl_balance=1.5"),
        ({"kl_balance": -0.1}, "kl_balance=-0.1"),
        ({"model_size": "huge"}, "model_size='huge'"),
        ({"model_overrides": {"width": 3}}, "model_overrides keys ['width']"),
        ({"training_ratio": 16, "train_every": 5}, "both set"),
        ({"training_ratio": -1.0}, "training_ratio=-1.0"),
        ({"train_every": 0}, "train_every=0"),
        ({"prefill_steps": 10}, "prefill_steps=10 must be >= batch_size_B·batch_length_L = 32"),
        ({"replay_capacity": 16}, "replay_capacity=16"),
        ({"actor_grad": "sideways"}, "actor_grad='sideways'"),
        ({"reward_transform": "log"}, "reward_transform='log'"),
        ({"actor_lr": 0.0}, "actor_lr=0.0"),
        ({"weight_decay": 1.0}, "weight_decay=1.0"),
        ({"gamma": 0.0}, "gamma=0.0"),
        ({"slow_critic_update": 0}, "slow_critic_update=0"),
        ({"pretrain_updates": -1}, "pretrain_updates=-1"),
        ({"return_norm_decay": 1.5}, "return_norm_decay=1.5"),
        ({"expl_noise": 2.0}, "expl_noise=2.0"),
        ({"keep_freed_memory": "yes"}, "keep_freed_memory='yes' must be true or false"),
        ({"training_ratio": "high"}, "training_ratio='high' must be a number"),
        ({"train_every": 2.5}, "train_every=2.5 must be an integer >= 1 or null"),
        ({"batch_size_B": True}, "batch_size_B=True must be an integer >= 1"),
        ({"adam_eps": 0.0}, "adam_eps=0.0 must be a number > 0"),
        ({"expl_noise": "none"}, "expl_noise='none' must be a number"),
    ],
)
def test_validate_names_the_incoherent_setting(training, fragment):
    with pytest.raises(ValueError, match="DreamerV2Config") as info:
        small_config(**training).validate()
    assert fragment in str(info.value)


def test_validate_rejects_uneven_batch_split_across_learners():
    config = small_config(batch_size_B=6).learners(num_learners=4)
    with pytest.raises(ValueError, match="batch_size_B=6 must be divisible by num_learners=4"):
        config.validate()


def test_validate_rejects_unnormalised_actions_and_train_batch_size():
    with pytest.raises(ValueError, match="normalize_actions"):
        small_config().environment(normalize_actions=False).validate()
    with pytest.raises(ValueError, match="train_batch_size"):
        small_config(train_batch_size=100).validate()


def test_validate_checks_declared_spaces():
    config = small_config().environment(
        observation_space=gym.spaces.Dict(
            {"dense": gym.spaces.Box(-1, 1, (3,)), "mode": gym.spaces.Discrete(3)}
        ),
        action_space=gym.spaces.MultiDiscrete([2, 2]),
    )
    with pytest.raises(ValueError) as info:
        config.validate()
    message = str(info.value)
    assert "observation_space['mode'] is Discrete" in message
    assert "action_space is MultiDiscrete" in message


def test_space_checks():
    box = gym.spaces.Box(-1, 1, (3,), np.float32)
    assert check_spaces(box, gym.spaces.Discrete(2)) == []
    assert check_spaces(gym.spaces.Dict({"a": box}), box) == []
    assert "finite" in check_spaces(box, gym.spaces.Box(-np.inf, np.inf, (2,)))[0]
    assert "allowed: Box or Dict of Box" in check_spaces(gym.spaces.Discrete(3), box)[0]
    assert resolve_actor_grad("auto", gym.spaces.Discrete(2)) == "reinforce"
    assert resolve_actor_grad("auto", box) == "dynamics"
    assert resolve_actor_grad("both", box) == "both"


def test_every_setting_is_a_config_attribute_and_a_training_keyword_with_its_default():
    config = DreamerV2Config()
    keywords = inspect.signature(DreamerV2Config.training).parameters
    for name, setting in SETTINGS.items():
        assert getattr(config, name) == setting.default, name
        assert keywords[name].kind is inspect.Parameter.KEYWORD_ONLY, name
    # A dict default is the config's own, not the table's.
    config.training(loss_scales={"reward": 2.0})
    assert SETTINGS["loss_scales"].default == {} and DreamerV2Config().loss_scales == {}


def test_the_loss_config_fields_are_exactly_the_loss_settings():
    fields = {f.name for f in dataclasses.fields(DreamerV2LossConfig)}
    assert fields == set(LOSS_SETTINGS)
    assert LOSS_SETTINGS["horizon"] == "horizon_H"
    for field, name in LOSS_SETTINGS.items():
        assert getattr(DreamerV2LossConfig(), field) == SETTINGS[name].default


def test_the_module_refuses_a_model_config_without_the_settings():
    spec = RLModuleSpec(
        module_class=DreamerV2TorchRLModule,
        observation_space=gym.spaces.Box(-1, 1, (3,), np.float32),
        action_space=gym.spaces.Box(-1, 1, (2,)),
        model_config={"model_size": "nano"},
        catalog_class=None,
    )
    with pytest.raises(ValueError, match=r"model_config lacks \['model_overrides', 'seed'"):
        spec.build()
