"""The ego-centric image observation: a 64 x 64 RGB top-down picture around the own vessel.

The picture covers ``view_m`` x ``view_m`` (320 m, 5 m per pixel at 64 px) centred on the own
vessel, with the bow up and starboard to the right, whatever the heading. It shows, in gym-auv's
exact colours and without anti-aliasing (thesis Table 3.2, as gym-auv draws them): water, the
path (1-px polyline), the own trail of the last ``trail_s`` seconds (one trail point per 1-s step),
static obstacles (filled circles), vessel obstacles (filled hull polygons) and the own vessel.

Speed: one pygame ``Surface`` is reused for every frame, and only geometry that can fall inside
the view is transformed (the path polyline, thinned to half a pixel between points once per
episode, is cut to the segments that touch the view's bounding box first); gym-auv built a new
renderer and transformed the whole 10-point-per-metre path every step.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from auv_ray.envs._pygame import import_pygame, surface_to_array
from auv_ray.envs.scene import Scene

WATER_RGB = (160, 205, 255)  # LIGHT_BLUE
PATH_RGB = (130, 170, 140)  # LIGHT_GREEN
TRAIL_RGB = (0, 115, 115)  # BLUE_GREEN
STATIC_OBSTACLE_RGB = (240, 240, 240)  # EGG_WHITE
VESSEL_OBSTACLE_RGB = (255, 0, 0)  # RED
OWN_VESSEL_RGB = (250, 155, 40)  # ORANGE
#: Every colour the ego image uses, by what it shows (drawn in this order, later on top).
IMAGE_COLOURS_BY_NAME = {
    "water": WATER_RGB,
    "path": PATH_RGB,
    "trail": TRAIL_RGB,
    "static_obstacle": STATIC_OBSTACLE_RGB,
    "vessel_obstacle": VESSEL_OBSTACLE_RGB,
    "own_vessel": OWN_VESSEL_RGB,
}
IMAGE_COLOURS = tuple(IMAGE_COLOURS_BY_NAME.values())

# One thing to draw: ("lines" | "polygon" | "circle", colour, NED points [N, 2] [m], radius [px])
_Piece = tuple[str, tuple[int, int, int], np.ndarray, float]


def thin_polyline(points_P_2: np.ndarray, spacing_m: float) -> np.ndarray:
    """The polyline's points at least ``spacing_m`` of arclength apart (ends kept).

    The ego image draws the path at 5 m per pixel; a path sampled every metre or closer is
    thinned to half a pixel between points, which leaves the drawn line unchanged to within
    a pixel of rasterisation and transforms far fewer points.
    """
    points = np.asarray(points_P_2, dtype=float).reshape(-1, 2)
    if points.shape[0] <= 2:
        return points
    arclength = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))))
    bucket = np.floor(arclength / spacing_m)
    keep = np.concatenate(([True], bucket[1:] != bucket[:-1]))
    keep[-1] = True
    return points[keep]


def segment_boxes(points_P_2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(lower [P-1, 2], upper [P-1, 2]) corners of each polyline segment's bounding box."""
    points = np.asarray(points_P_2, dtype=float)
    return np.minimum(points[:-1], points[1:]), np.maximum(points[:-1], points[1:])


def polyline_runs_in_box(
    points_P_2: np.ndarray,
    center_m: np.ndarray,
    half_width_m: float,
    boxes: tuple[np.ndarray, np.ndarray] | None = None,
) -> list[np.ndarray]:
    """Pieces of a polyline whose segments touch the axis-aligned box around ``center_m``.

    Returns a list of [n, 2] point runs (n >= 2), each a contiguous piece of the original
    polyline; segments whose bounding box misses the box are dropped. ``boxes`` may pass the
    precomputed ``segment_boxes(points_P_2)``.
    """
    points = np.asarray(points_P_2, dtype=float)
    if points.shape[0] < 2:
        return []
    lo, hi = segment_boxes(points) if boxes is None else boxes
    center = np.asarray(center_m, dtype=float)
    keep_S = ((lo <= center + half_width_m) & (hi >= center - half_width_m)).all(axis=1)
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
        self._path_ref: np.ndarray | None = None  # the scene path the cache below was made from
        self._path_m = np.zeros((0, 2))
        self._path_boxes: tuple[np.ndarray, np.ndarray] | None = None

    def to_pixels(
        self, points_N_2: np.ndarray, position_m: np.ndarray, heading_rad: float
    ) -> np.ndarray:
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
        position = np.asarray(scene.position_m, dtype=float)
        # gather every point to draw, transform them in one go, then draw piece by piece
        pieces = [
            *self._path_pieces(scene, position),
            *self._trail_pieces(scene, position),
            *self._obstacle_pieces(scene, position),
            ("polygon", OWN_VESSEL_RGB, np.asarray(scene.own_hull_m, dtype=float), 0.0),
        ]
        return self._draw(pieces, WATER_RGB, position, scene.heading_rad)

    def obstacle_labels(self, scene: Scene) -> np.ndarray:
        """[size, size] int32 map of which obstacle each pixel of ``render(scene)`` shows.

        0 where the image shows no obstacle, ``k + 1`` for static obstacle ``k`` and
        ``n_static + m + 1`` for vessel ``m`` (indices into the scene's arrays). Drawn with the
        same transform and primitives as the image, the own vessel on top, so a pixel has a
        label exactly where the image has that obstacle's colour.
        """
        position = np.asarray(scene.position_m, dtype=float)
        labels = self._obstacle_indices(scene, position)
        pieces: list[_Piece] = [
            (kind, (label & 0xFF, label >> 8, 0), points, radius_px)  # the label as a colour
            for (kind, _, points, radius_px), label in zip(
                self._obstacle_pieces(scene, position), labels, strict=True
            )
        ]
        pieces.append(("polygon", (0, 0, 0), np.asarray(scene.own_hull_m, dtype=float), 0.0))
        rgb = self._draw(pieces, (0, 0, 0), position, scene.heading_rad).astype(np.int32)
        return rgb[..., 0] + (rgb[..., 1] << 8)

    def _draw(
        self,
        pieces: list[_Piece],
        background: tuple[int, int, int],
        position: np.ndarray,
        heading_rad: float,
    ) -> np.ndarray:
        """``pieces`` drawn in order over ``background``: every point transformed in one go."""
        all_pixels = self._int_pixels(
            np.concatenate([points for _, _, points, _ in pieces]), position, heading_rad
        )
        pygame, surface = self._pygame, self._surface
        surface.fill(background)
        start = 0
        for kind, colour, points, radius_px in pieces:
            pixels = all_pixels[start : start + points.shape[0]]
            start += points.shape[0]
            if kind == "lines":
                pygame.draw.lines(surface, colour, False, pixels)
            elif kind == "polygon":
                pygame.draw.polygon(surface, colour, pixels)
            else:
                pygame.draw.circle(surface, colour, pixels[0], radius_px)
        return surface_to_array(pygame, surface)

    def _path_pieces(self, scene: Scene, position: np.ndarray) -> list[_Piece]:
        """The path's runs inside the view; its thinning is cached per path array."""
        # the path array is fixed for an episode (never modified in place): cache its thinning
        if scene.path_points_m is not self._path_ref:
            self._path_ref = scene.path_points_m
            self._path_m = thin_polyline(scene.path_points_m, 0.5 / self.px_per_m)
            self._path_boxes = segment_boxes(self._path_m) if len(self._path_m) >= 2 else None
        if self._path_boxes is None:
            return []
        runs = polyline_runs_in_box(self._path_m, position, self._half_box_m, self._path_boxes)
        return [("lines", PATH_RGB, run, 0.0) for run in runs]

    def _trail_pieces(self, scene: Scene, position: np.ndarray) -> list[_Piece]:
        """The own trail of the last ``trail_s`` seconds, ending at the vessel."""
        if not self.trail_s:
            return []
        trail = np.asarray(scene.trail_m, dtype=float).reshape(-1, 2)[-self.trail_s :]
        if not trail.shape[0]:
            return []
        trail = np.concatenate((trail, position[None]))
        runs = polyline_runs_in_box(trail, position, self._half_box_m)
        return [("lines", TRAIL_RGB, run, 0.0) for run in runs]

    def _visible_obstacles(
        self, scene: Scene, position: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Indices of the static circles and of the vessel hulls whose bounding boxes reach into
        the view."""
        half_box = self._half_box_m
        radii = np.asarray(scene.circle_radii_m, dtype=float).reshape(-1)
        centers = np.asarray(scene.circle_centers_m, dtype=float).reshape(-1, 2)
        circles = np.flatnonzero((np.abs(centers - position) <= half_box + radii[:, None]).all(1))
        hulls = np.asarray(scene.vessel_hulls_m, dtype=float)
        vessels = np.zeros(0, dtype=np.int64)
        if hulls.shape[0]:
            lo, hi = hulls.min(axis=1) - position, hulls.max(axis=1) - position
            vessels = np.flatnonzero(((lo <= half_box) & (hi >= -half_box)).all(axis=1))
        return circles, vessels

    def _obstacle_pieces(self, scene: Scene, position: np.ndarray) -> list[_Piece]:
        """Static circles and vessel hulls that reach into the view, circles first."""
        circles, vessels = self._visible_obstacles(scene, position)
        centers = np.asarray(scene.circle_centers_m, dtype=float).reshape(-1, 2)
        radii = np.asarray(scene.circle_radii_m, dtype=float).reshape(-1)
        hulls = np.asarray(scene.vessel_hulls_m, dtype=float)
        pieces: list[_Piece] = [
            ("circle", STATIC_OBSTACLE_RGB, centers[i][None], max(1.0, radii[i] * self.px_per_m))
            for i in circles.tolist()
        ]
        pieces += [("polygon", VESSEL_OBSTACLE_RGB, hulls[i], 0.0) for i in vessels.tolist()]
        return pieces

    def _obstacle_indices(self, scene: Scene, position: np.ndarray) -> list[int]:
        """The labels (see ``obstacle_labels``) of ``_obstacle_pieces``, in the same order."""
        circles, vessels = self._visible_obstacles(scene, position)
        n_circles = np.asarray(scene.circle_radii_m).size
        return (circles + 1).tolist() + (vessels + n_circles + 1).tolist()

    def _int_pixels(
        self, points_N_2: np.ndarray, position: np.ndarray, heading: float
    ) -> list[list[int]]:
        """Pixel coordinates floored to the containing pixel, as a list for pygame."""
        return np.floor(self.to_pixels(points_N_2, position, heading)).astype(np.int64).tolist()


def nothing_there_scene(scene: Scene) -> Scene:
    """``scene`` without the path and the obstacles: rendered, water, own trail and own vessel.

    Its image is the yardstick of a world model that has learned only the background and the
    own motion: a prediction must beat it on the pixels that matter.
    """
    return dataclasses.replace(
        scene,
        path_points_m=np.zeros((0, 2)),
        circle_centers_m=np.zeros((0, 2)),
        circle_radii_m=np.zeros(0),
        vessel_hulls_m=np.zeros((0, 0, 2)),
        vessel_velocities_mps=np.zeros((0, 2)),
    )
