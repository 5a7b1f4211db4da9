"""DreamerV2 on RLlib's new API stack: config, algorithm, learner, RLModule, replay."""

from auv_ray.algorithms.dreamerv2.dreamerv2 import DreamerV2, DreamerV2Config
from auv_ray.algorithms.dreamerv2.dreamerv2_rl_module import DreamerV2TorchRLModule

__all__ = ["DreamerV2", "DreamerV2Config", "DreamerV2TorchRLModule"]
