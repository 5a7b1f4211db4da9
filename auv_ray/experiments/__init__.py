"""Experiments: the glue between the envs (``auv_ray.envs``) and the algorithms (RLlib, Tune)."""
