"""The ego-centric image observation: a 64 x 64 RGB top-down picture around the own vessel.

The picture covers ``view_m`` x ``view_m`` (320 m, 5 m per pixel at 64 px) centred on the own
vessel, with the bow up and starboard to the right, whatever the heading. It shows, in gym-auv's
exact colours and without anti-aliasing (thesis Table 3.2, facts §4.2): water, the path (1-px
polyline), the own trail of the last ``trail_s`` seconds (one trail point per 1-s step), static
obstacles (filled circles), vessel obstacles (filled hull polygons) and the own vessel.

Speed: one pygame ``Surface`` is reused for every frame, and only geometry that can fall inside
the view is transformed (the path polyline is cut to the segments that touch the view's bounding
box first); gym-auv built a new renderer and transformed the whole 10-point-per-metre path every
step.
"""

from __future__ import annotations

import numpy as np

from auv_ray.envs._pygame import import_pygame
from auv_ray.envs.scene import Scene

WATER_RGB = (160, 205, 255)  # LIGHT_BLUE
PATH_RGB = (130, 170, 140)  # LIGHT_GREEN
TRAIL_RGB = (0, 115, 115)  # BLUE_GREEN
STATIC_OBSTACLE_RGB = (240, 240, 240)  # EGG_WHITE
VESSEL_OBSTACLE_RGB = (255, 0, 0)  # RED
OWN_VESSEL_RGB = (250, 155, 40)  # ORANGE
IMAGE_COLOURS = (
    WATER_RGB,
    PATH_RGB,
    TRAIL_RGB,
    STATIC_OBSTACLE_RGB,
    VESSEL_OBSTACLE_RGB,
    OWN_VESSEL_RGB,
)


def polyline_runs_in_box(points_P_2: np.ndarray, center_m, half_width_m: float) -> list[np.ndarray]:
    """Pieces of a polyline whose segments touch the axis-aligned box around ``center_m``.

    Returns a list of [n, 2] point runs (n >= 2), each a contiguous piece of the original
    polyline; segments whose bounding box misses the box are dropped.
    """
    points = np.asarray(points_P_2, dtype=float)
    if points.shape[0] < 2:
        return []
    rel = points - np.asarray(center_m, dtype=float)
    lo = np.minimum(rel[:-1], rel[1:])
    hi = np.maximum(rel[:-1], rel[1:])
    keep_S = ((lo <= half_width_m) & (hi >= -half_width_m)).all(axis=1)
    if not keep_S.any():
        return []
    if keep_S.all():
        return [points]
    edges = np.diff(np.concatenate(([0], keep_S.astype(np.int8), [0])))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return [points[a : b + 1] for a, b in zip(starts, stops, strict=True)]


class EgoImageRenderer:
    """Draws the ego-centric observation image into one reused pygame surface."""

    def __init__(self, size_px: int = 64, view_m: float = 320.0, trail_s: int = 100):
        if int(size_px) != size_px or size_px < 2:
            raise ValueError(f"image size_px must be an integer >= 2, got {size_px!r}")
        if not np.isfinite(view_m) or view_m <= 0.0:
            raise ValueError(f"image view_m must be a positive finite number, got {view_m!r}")
        if int(trail_s) != trail_s or trail_s < 0:
            raise ValueError(f"image trail_s must be a non-negative integer, got {trail_s!r}")
        self.size_px = int(size_px)
        self.view_m = float(view_m)
        self.trail_s = int(trail_s)
        self.px_per_m = self.size_px / self.view_m
        # the rotated square view fits in this axis-aligned world box (plus one pixel of margin)
        self._half_box_m = 0.5 * self.view_m * np.sqrt(2.0) + 1.0 / self.px_per_m
        self._pygame = import_pygame()
        self._surface = self._pygame.Surface((self.size_px, self.size_px))

    def to_pixels(self, points_N_2: np.ndarray, position_m, heading_rad: float) -> np.ndarray:
        """[N, 2] (column, row) pixel coordinates of NED points: bow up, starboard right."""
        rel = np.asarray(points_N_2, dtype=float) - np.asarray(position_m, dtype=float)
        c, s = np.cos(heading_rad), np.sin(heading_rad)
        forward_m = rel[..., 0] * c + rel[..., 1] * s
        starboard_m = -rel[..., 0] * s + rel[..., 1] * c
        half = 0.5 * self.size_px
        return np.stack(
            (half + starboard_m * self.px_per_m, half - forward_m * self.px_per_m), axis=-1
        )

    def render(self, scene: Scene) -> np.ndarray:
        """[size, size, 3] uint8 image, row 0 at the top (ahead of the bow)."""
        pygame = self._pygame
        surface = self._surface
        position = np.asarray(scene.position_m, dtype=float)
        heading = float(scene.heading_rad)
        surface.fill(WATER_RGB)

        for run in polyline_runs_in_box(scene.path_points_m, position, self._half_box_m):
            pygame.draw.lines(surface, PATH_RGB, False, self._int_pixels(run, position, heading))

        trail = (
            np.asarray(scene.trail_m, dtype=float).reshape(-1, 2)[-self.trail_s :]
            if self.trail_s
            else None
        )
        if trail is not None and trail.shape[0]:
            trail = np.concatenate((trail, position[None]))
            for run in polyline_runs_in_box(trail, position, self._half_box_m):
                pygame.draw.lines(
                    surface, TRAIL_RGB, False, self._int_pixels(run, position, heading)
                )

        radii = np.asarray(scene.circle_radii_m, dtype=float).reshape(-1)
        if radii.size:
            centers = np.asarray(scene.circle_centers_m, dtype=float).reshape(-1, 2)
            rel = np.abs(centers - position)
            visible = (rel <= self._half_box_m + radii[:, None]).all(axis=1)
            if visible.any():
                pixels = self._int_pixels(centers[visible], position, heading)
                radii_px = np.maximum(1.0, radii[visible] * self.px_per_m)
                for (col, row), radius_px in zip(pixels, radii_px.tolist(), strict=True):
                    pygame.draw.circle(surface, STATIC_OBSTACLE_RGB, (col, row), radius_px)

        hulls = np.asarray(scene.vessel_hulls_m, dtype=float)
        if hulls.shape[0]:
            lo, hi = hulls.min(axis=1) - position, hulls.max(axis=1) - position
            visible = ((lo <= self._half_box_m) & (hi >= -self._half_box_m)).all(axis=1)
            for hull_K_2 in hulls[visible]:
                self._fill_polygon(VESSEL_OBSTACLE_RGB, hull_K_2, position, heading)

        self._fill_polygon(
            OWN_VESSEL_RGB, np.asarray(scene.own_hull_m, dtype=float), position, heading
        )
        return (
            np.frombuffer(pygame.image.tobytes(surface, "RGB"), dtype=np.uint8)
            .reshape(self.size_px, self.size_px, 3)
            .copy()
        )

    def _int_pixels(self, points_N_2, position, heading) -> list:
        """Pixel coordinates floored to the containing pixel, as a list for pygame."""
        return np.floor(self.to_pixels(points_N_2, position, heading)).astype(np.int64).tolist()

    def _fill_polygon(self, colour, polygon_K_2, position, heading) -> None:
        """Filled polygon; one smaller than a pixel still marks the pixel it lies in."""
        pixels = self._int_pixels(polygon_K_2, position, heading)
        self._pygame.draw.polygon(self._surface, colour, pixels)
