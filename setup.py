"""Packages of the distribution: everything under auv_ray/, plus the sweep files.

The sweep files stay at the top level (``tune_configs/``, where users edit them) and are
installed as ``auv_ray/tune_configs/``, so ``python -m auv_ray.tune --sweep seeds`` finds them
in a wheel install too. The rest of the metadata is in pyproject.toml.
"""

from setuptools import find_packages, setup

setup(
    packages=[*find_packages(include=["auv_ray*"]), "auv_ray.tune_configs"],
    package_dir={"auv_ray.tune_configs": "tune_configs"},
)
