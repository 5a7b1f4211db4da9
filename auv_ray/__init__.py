"""auv_ray: distributed reinforcement learning for autonomous surface vessels.

Importing the package registers the ``auv_ray/*`` Gymnasium ids (``auv_ray.envs``), so
``gym.make("auv_ray:auv_ray/MovingObstacles-v0")`` works in any process, a Ray worker included.
It imports neither ray nor torch.
"""

from auv_ray import envs as envs

__version__ = "0.1.0"
