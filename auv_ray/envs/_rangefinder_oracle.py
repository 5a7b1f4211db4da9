"""Brute-force reference rangefinder, one ray at a time, for tests and the speed benchmark.

Vessel hulls are intersected with shapely (one ``LineString`` per ray against every hull
boundary, gym-auv's method without pruning). Circles cannot be represented exactly by shapely
(``Point.buffer`` is a polygon whose edges lie inside the circle), so they are handled in one of
two ways:

- ``circles="analytic"``: a scalar textbook root of ``|t d - c|^2 = r^2`` per ray and circle in
  plain Python floats, an implementation independent of the vectorised one (used by the tests);
- ``circles="shapely"``: the circle buffered into a polygon with ``quad_segs`` segments per
  quarter, which is what gym-auv does (used by the speed benchmark, and by a test that checks the
  buffered distance brackets the exact one within the polygon's sagitta).

A sensor inside or on an obstacle reads 0 for that obstacle, as in ``Rangefinder`` (for circles,
"on" means within ``CONTACT_TOLERANCE_M`` outside, the same convention).
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry import LineString, Point, Polygon

from auv_ray.envs.rangefinder import CONTACT_TOLERANCE_M, RangefinderReading, ray_angles
from auv_ray.envs.scene import Scene


def oracle_measure(
    scene: Scene,
    n_rays: int = 256,
    range_m: float = 150.0,
    circles: str = "analytic",
    quad_segs: int = 16,
) -> RangefinderReading:
    """Reading computed ray by ray with no pruning (slow, for reference only)."""
    if circles not in ("analytic", "shapely"):
        raise ValueError(f"circles must be 'analytic' or 'shapely', got {circles!r}")
    px, py = float(scene.position_m[0]), float(scene.position_m[1])
    origin = Point(px, py)
    centers = np.asarray(scene.circle_centers_m, dtype=float).reshape(-1, 2)
    radii = np.asarray(scene.circle_radii_m, dtype=float).reshape(-1)
    n_circles = len(radii)
    hulls = [Polygon(h) for h in np.asarray(scene.vessel_hulls_m, dtype=float)]
    circle_polys = (
        [Point(c).buffer(r, quad_segs=quad_segs) for c, r in zip(centers, radii, strict=True)]
        if circles == "shapely"
        else []
    )
    shapely_obstacles = circle_polys + hulls  # indices: circles first when buffered
    shapely_offset = 0 if circles == "shapely" else n_circles
    inside = [poly.covers(origin) for poly in shapely_obstacles]

    distances = np.full(n_rays, float(range_m))
    hit_index = np.full(n_rays, -1, dtype=np.int64)
    radial = np.zeros(n_rays)
    lateral = np.zeros(n_rays)
    for i, body_angle in enumerate(ray_angles(n_rays)):
        angle = body_angle + float(scene.heading_rad)
        dx, dy = math.cos(angle), math.sin(angle)
        best, best_j = float(range_m), -1
        if circles == "analytic":
            for j in range(n_circles):
                t = _analytic_circle(px, py, dx, dy, centers[j, 0], centers[j, 1], radii[j])
                if t is not None and t < best:
                    best, best_j = t, j
        ray = LineString([(px, py), (px + range_m * dx, py + range_m * dy)])
        for k, poly in enumerate(shapely_obstacles):
            if inside[k]:
                t = 0.0
            else:
                hit = ray.intersection(poly.exterior)
                if hit.is_empty:
                    continue
                coords = shapely.get_coordinates(hit)
                t = float(np.min(np.hypot(coords[:, 0] - px, coords[:, 1] - py)))
            if t < best:
                best, best_j = t, k + shapely_offset
        distances[i] = best
        hit_index[i] = best_j
        if best_j >= n_circles:
            vx, vy = (float(v) for v in scene.vessel_velocities_mps[best_j - n_circles])
            radial[i] = -(dx * vx + dy * vy)
            lateral[i] = -dy * vx + dx * vy
    return RangefinderReading(distances, radial, lateral, hit_index)


def _analytic_circle(
    px: float, py: float, dx: float, dy: float, cx: float, cy: float, r: float
) -> float | None:
    """Near root of |p + t d - c| = r for t >= 0, 0 inside, None when missed."""
    ox, oy = px - cx, py - cy
    if math.hypot(ox, oy) <= r + CONTACT_TOLERANCE_M:
        return 0.0
    c = ox * ox + oy * oy - r * r
    b = ox * dx + oy * dy
    disc = b * b - c
    if disc < 0.0 or b >= 0.0:
        return None
    return -b - math.sqrt(disc)
