"""Tools that make the agent and the reward visible: recordings, trajectory classes, pictures.

Everything here is plain numpy/matplotlib/pillow/pygame; the CLIs in ``auv_ray.play``,
``auv_ray.reward_tuning``, ``auv_ray.compare`` and ``auv_ray.imagine`` glue these helpers to the
environment and to the trained agents.
"""
