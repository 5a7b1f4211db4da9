"""Fixtures of the DreamerV2 tests."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from auv_ray.algorithms.dreamerv2 import DreamerV2Config

from ._nano_config import build_nano_config


@pytest.fixture(scope="session")
def nano_config() -> Callable[..., DreamerV2Config]:
    """The tiny DreamerV2 config (:func:`._nano_config.build_nano_config`) as a builder."""
    return build_nano_config
