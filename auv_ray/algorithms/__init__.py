"""Learning algorithms for auv_ray.

Each subpackage is a self-contained algorithm that works on any Gymnasium space of the supported
kinds; nothing here imports the environment package (`auv_ray.envs`), so the algorithms can be
reused on other tasks and the environment can be used without torch or Ray.
"""
