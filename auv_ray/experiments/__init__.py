"""Experiments: glue between the environments (``auv_ray.envs``) and the algorithms (RLlib, Tune)."""
