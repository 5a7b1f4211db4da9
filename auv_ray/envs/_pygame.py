"""Lazy pygame import shared by the ego image and the scene renderer."""

from __future__ import annotations

import os
from types import ModuleType
from typing import Any

import numpy as np


def import_pygame() -> ModuleType:
    """Import pygame on first use, without its banner, or fail with an install hint."""
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError as err:
        raise ImportError(
            "pygame is needed for image observations and rendering: pip install pygame"
        ) from err
    return pygame


def surface_to_array(pygame: ModuleType, surface: Any) -> np.ndarray:
    """[height, width, 3] uint8 copy of a surface, row 0 at the top."""
    width, height = surface.get_size()
    pixels = np.frombuffer(pygame.image.tobytes(surface, "RGB"), dtype=np.uint8)
    return pixels.reshape(height, width, 3).copy()
