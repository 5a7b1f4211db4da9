"""Env config: defaults, deep merge, errors that name the dotted key, JSON round trip."""

import json

import pytest

from auv_ray.envs.config import (
    DEFAULT_REWARD_PRESET,
    REWARD_PARAM_RANGES,
    REWARD_PRESETS,
    ConfigKeyError,
    ConfigValueError,
    default_config,
    resolve_config,
    reward_params,
)


def test_defaults_hold_the_thesis_task():
    config = resolve_config(None)
    assert config == default_config()
    assert config["max_episode_steps"] == 2000
    assert config["min_cumulative_reward"] == -2000
    assert config["goal_distance_m"] == 5
    assert config["goal_progress"] == 0.99
    assert config["lookahead_m"] == 150
    assert config["observation"] == {"image": True, "lidar": False, "vector": False, "n_sectors": 9}
    assert config["rangefinder"] == {"n_rays": 256, "range_m": 150}
    assert config["scenario"]["n_moving_obstacles"] == 17
    assert config["scenario"]["n_static_obstacles"] == 11
    assert config["reward"]["preset"] == DEFAULT_REWARD_PRESET


def test_default_config_returns_a_fresh_dict():
    first = default_config()
    first["observation"]["image"] = False
    assert default_config()["observation"]["image"] is True


def test_deep_merge_keeps_sibling_defaults():
    config = resolve_config({"observation": {"lidar": True}, "rangefinder": {"n_rays": 64}})
    assert config["observation"]["lidar"] is True
    assert config["observation"]["image"] is True
    assert config["rangefinder"] == {"n_rays": 64, "range_m": 150}


def test_user_dict_is_not_mutated():
    user = {"observation": {"lidar": True}}
    resolve_config(user)
    assert user == {"observation": {"lidar": True}}


def test_unknown_key_names_the_dotted_key():
    with pytest.raises(ConfigKeyError, match=r"observation\.colour"):
        resolve_config({"observation": {"colour": True}})
    with pytest.raises(KeyError, match="max_steps"):
        resolve_config({"max_steps": 10})


def test_out_of_range_names_key_and_range():
    with pytest.raises(ConfigValueError, match=r"goal_progress' must be a number in \[0, 1\], got"):
        resolve_config({"goal_progress": 1.5})
    with pytest.raises(ValueError, match=r"rangefinder\.n_rays' must be an integer in \[4, 4096\]"):
        resolve_config({"rangefinder": {"n_rays": 1}})


@pytest.mark.parametrize(
    "user, key",
    [
        ({"observation": {"image": 1}}, "observation.image"),
        ({"max_episode_steps": 10.5}, "max_episode_steps"),
        ({"lookahead_m": float("nan")}, "lookahead_m"),
        ({"reward": {"preset": "nope"}}, "reward.preset"),
        ({"observation": True}, "observation"),
    ],
)
def test_wrong_type_names_the_key(user, key):
    with pytest.raises(ConfigValueError, match=key.replace(".", r"\.")):
        resolve_config(user)


def test_inverted_speed_range_is_rejected():
    with pytest.raises(ConfigValueError, match="vessel_speed_min_mps"):
        resolve_config({"scenario": {"vessel_speed_min_mps": 3.0, "vessel_speed_max_mps": 1.0}})


def test_reward_preset_and_override():
    name = sorted(REWARD_PRESETS)[0]
    key = sorted(REWARD_PRESETS[name])[0]
    rule = REWARD_PARAM_RANGES[key]
    value = 0.5 * (rule.low + rule.high)
    params = reward_params(resolve_config({"reward": {"preset": name, key: value}}))
    expected = dict(REWARD_PRESETS[name])
    expected[key] = value
    assert params == expected


def test_unknown_reward_parameter_names_it():
    with pytest.raises(ConfigKeyError, match=r"reward\.not_a_parameter"):
        resolve_config({"reward": {"not_a_parameter": 1.0}})


def test_out_of_range_reward_parameter_names_it():
    key = sorted(REWARD_PARAM_RANGES)[0]
    high = REWARD_PARAM_RANGES[key].high
    with pytest.raises(ConfigValueError, match=rf"reward\.{key}' must be a number in"):
        resolve_config({"reward": {key: high + abs(high) + 1.0}})


def test_json_round_trip():
    config = resolve_config({"observation": {"lidar": True}, "reward": {"preset": "thesis"}})
    assert resolve_config(json.loads(json.dumps(config))) == config
