"""Full-scene top-down rendering for ``render_mode="rgb_array"`` and ``"human"``.

North (NED ``x``) is up and east (``y``) to the right. The view fits the path and the own vessel
with a margin, so the whole task is visible. Drawn in order: water, path, own trail (the whole
history), static obstacles, vessel obstacles, the rangefinder rays (when a reading is given; hits
shaded from yellow, far, to red, near; misses faint), the own vessel (its true hull, and a glyph
of fixed size pointing along the heading so it stays visible at any zoom), and a text overlay
with one ``name: value`` line per overlay entry (step, reward, progress, ...).

``"rgb_array"`` returns the frame as [height, width, 3] uint8; ``"human"`` shows it in a pygame
window and returns None (under ``SDL_VIDEODRIVER=dummy`` the window is virtual).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from auv_ray.envs._pygame import import_pygame, surface_to_array
from auv_ray.envs.image import (
    OWN_VESSEL_RGB,
    PATH_RGB,
    STATIC_OBSTACLE_RGB,
    TRAIL_RGB,
    VESSEL_OBSTACLE_RGB,
    WATER_RGB,
)
from auv_ray.envs.rangefinder import RangefinderReading, ray_angles
from auv_ray.envs.scene import Scene

RENDER_MODES = ("human", "rgb_array")
OUTLINE_RGB = (55, 75, 105)  # DARK_BLUE, obstacle outlines and text
RAY_MISS_RGB = (200, 225, 255)
MARGIN_M = 60.0  # free water around the path in the frame [m]
GLYPH_PX = 14.0  # length of the own-vessel glyph [px]

_ToPixels = Callable[[np.ndarray], list[list[float]]]  # NED points [N, 2] -> pixel list


class SceneRenderer:
    """Draws whole scenes into a reused surface; in human mode also shows them in a window."""

    def __init__(self, render_mode: str, width_px: int = 720, height_px: int = 600):
        if render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode must be one of {RENDER_MODES}, got {render_mode!r}")
        if (
            int(width_px) != width_px
            or int(height_px) != height_px
            or min(width_px, height_px) < 16
        ):
            raise ValueError(
                f"render size must be integers >= 16 px, got {width_px!r} x {height_px!r}"
            )
        self.render_mode = render_mode
        self.width_px, self.height_px = int(width_px), int(height_px)
        self._pygame = import_pygame()
        self._pygame.font.init()
        self._font = self._pygame.font.Font(None, 22)
        self._surface = self._pygame.Surface((self.width_px, self.height_px))
        self._window = None
        self._scale = 1.0  # [px/m] of the last frame

    def render(
        self, scene: Scene, overlay: dict[str, float], reading: RangefinderReading | None
    ) -> np.ndarray | None:
        """Draw one frame; the array in rgb_array mode, None in human mode."""
        pygame = self._pygame
        surface = self._surface
        to_px = self._view_transform(scene)
        surface.fill(WATER_RGB)

        path_px = to_px(scene.path_points_m)
        if len(path_px) >= 2:
            pygame.draw.lines(surface, PATH_RGB, False, path_px, 3)
        trail = np.concatenate(
            (
                np.asarray(scene.trail_m, dtype=float).reshape(-1, 2),
                np.asarray(scene.position_m)[None],
            )
        )
        if len(trail) >= 2:
            pygame.draw.lines(surface, TRAIL_RGB, False, to_px(trail), 2)

        centers_px = to_px(scene.circle_centers_m)
        for (col, row), radius_m in zip(
            centers_px, np.asarray(scene.circle_radii_m).tolist(), strict=True
        ):
            radius_px = max(2.0, radius_m * self._scale)
            pygame.draw.circle(surface, STATIC_OBSTACLE_RGB, (col, row), radius_px)
            pygame.draw.circle(surface, OUTLINE_RGB, (col, row), radius_px, 1)
        for hull in np.asarray(scene.vessel_hulls_m, dtype=float):
            hull_px = to_px(hull)
            pygame.draw.polygon(surface, VESSEL_OBSTACLE_RGB, hull_px)
            pygame.draw.polygon(surface, OUTLINE_RGB, hull_px, 1)

        if reading is not None:
            self._draw_rays(scene, reading, to_px)
        self._draw_own_vessel(scene, to_px)
        self._draw_overlay(overlay)

        if self.render_mode == "human":
            self._show()
            return None
        return surface_to_array(pygame, surface)

    def close(self) -> None:
        """Close the window (human mode); the renderer can draw again afterwards."""
        if self._window is not None:
            self._pygame.display.quit()
            self._window = None

    def _view_transform(self, scene: Scene) -> _ToPixels:
        """A function NED points [N, 2] -> pixel list, fitting the path and the vessel."""
        points = np.concatenate(
            (
                np.asarray(scene.path_points_m, dtype=float).reshape(-1, 2),
                np.asarray(scene.position_m, dtype=float)[None],
            )
        )
        lo = points.min(axis=0) - MARGIN_M
        hi = points.max(axis=0) + MARGIN_M
        north_m, east_m = hi - lo
        scale = min(self.width_px / east_m, self.height_px / north_m)  # [px/m]
        center = 0.5 * (lo + hi)
        self._scale = scale
        half_w, half_h = 0.5 * self.width_px, 0.5 * self.height_px

        def to_px(points_N_2: np.ndarray) -> list[list[float]]:
            p = np.asarray(points_N_2, dtype=float).reshape(-1, 2)
            cols = half_w + (p[:, 1] - center[1]) * scale
            rows = half_h - (p[:, 0] - center[0]) * scale
            return np.stack((cols, rows), axis=1).tolist()

        return to_px

    def _draw_rays(self, scene: Scene, reading: RangefinderReading, to_px: _ToPixels) -> None:
        distances = np.asarray(reading.distances_m, dtype=float)
        angles = ray_angles(distances.shape[0]) + float(scene.heading_rad)
        ends = np.asarray(scene.position_m, dtype=float) + distances[:, None] * np.stack(
            (np.cos(angles), np.sin(angles)), axis=1
        )
        origin = to_px(scene.position_m)[0]
        range_m = max(float(distances.max()), 1e-9)
        hit = np.asarray(reading.hit_index) >= 0
        for end, d, is_hit in zip(to_px(ends), distances.tolist(), hit.tolist(), strict=True):
            if is_hit:
                closeness = 1.0 - min(d / range_m, 1.0)
                colour = (255, int(220 * (1.0 - closeness)), 0)
                self._pygame.draw.line(self._surface, colour, origin, end, 1)
            else:
                self._pygame.draw.line(self._surface, RAY_MISS_RGB, origin, end, 1)

    def _draw_own_vessel(self, scene: Scene, to_px: _ToPixels) -> None:
        self._pygame.draw.polygon(self._surface, OWN_VESSEL_RGB, to_px(scene.own_hull_m))
        (col, row) = to_px(scene.position_m)[0]
        psi = float(scene.heading_rad)
        fwd = np.array([np.sin(psi), -np.cos(psi)])  # heading in (col, row) pixel axes
        side = np.array([-fwd[1], fwd[0]])
        center = np.array([col, row])
        glyph = [
            center + GLYPH_PX * 0.6 * fwd,
            center - GLYPH_PX * 0.4 * fwd + GLYPH_PX * 0.3 * side,
            center - GLYPH_PX * 0.4 * fwd - GLYPH_PX * 0.3 * side,
        ]
        points = [p.tolist() for p in glyph]
        self._pygame.draw.polygon(self._surface, OWN_VESSEL_RGB, points)
        self._pygame.draw.polygon(self._surface, OUTLINE_RGB, points, 1)

    def _draw_overlay(self, overlay: dict[str, float]) -> None:
        for line_no, (name, value) in enumerate(overlay.items()):
            text = f"{name}: {value:.4g}" if isinstance(value, int | float) else f"{name}: {value}"
            label = self._font.render(text, False, OUTLINE_RGB)
            self._surface.blit(label, (8, 6 + 20 * line_no))

    def _show(self) -> None:
        pygame = self._pygame
        if self._window is None:
            try:
                pygame.display.init()
                self._window = pygame.display.set_mode((self.width_px, self.height_px))
            except pygame.error as err:
                raise RuntimeError(
                    f"render_mode='human' could not open a window ({err}); use "
                    "render_mode='rgb_array', or SDL_VIDEODRIVER=dummy for a headless window"
                ) from err
            pygame.display.set_caption("auv_ray")
        pygame.event.pump()
        self._window.blit(self._surface, (0, 0))
        pygame.display.flip()
