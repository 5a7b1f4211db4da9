"""The algorithm classes Tune runs, under RLlib's and our names so trials and reports keep them.

- :class:`PPO`: RLlib's PPO whose checkpoints also hold its remote env runners' envs and
  generators (``exact_resume``), falling back to an earlier checkpoint when one is corrupted.
- :class:`DreamerV2`: ours (``auv_ray.algorithms.dreamerv2``) with the same two additions (the
  sweeps sample DreamerV2 in the trial's process, where its runner's state is checkpointed anyway).
"""

from __future__ import annotations

from ray.rllib.algorithms.ppo import PPO as RLlibPPO

from auv_ray.algorithms.dreamerv2 import DreamerV2 as DreamerV2Algorithm
from auv_ray.experiments.checkpoint_fallback import EarlierCheckpointOnFailure
from auv_ray.experiments.exact_resume import RemoteRunnersExactResume


class PPO(EarlierCheckpointOnFailure, RemoteRunnersExactResume, RLlibPPO):
    """RLlib's PPO, resumed exactly with remote env runners, robust to a corrupt checkpoint."""


class DreamerV2(EarlierCheckpointOnFailure, RemoteRunnersExactResume, DreamerV2Algorithm):
    """auv_ray's DreamerV2, remote env runners checkpointed, robust to a corrupt checkpoint."""
