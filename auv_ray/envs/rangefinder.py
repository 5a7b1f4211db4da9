"""Exact 360-degree rangefinder: analytic ray-circle and ray-segment intersections in numpy.

The sensor casts ``n_rays`` rays from the own vessel's position. Ray ``i`` points at body angle
``-pi + (i + 1) * 2 * pi / n_rays`` (ray ``n_rays / 2 - 1`` dead ahead, the seam dead astern), i.e.
world (NED) angle ``theta_i + psi``. Each ray reports the distance to the first obstacle boundary it
meets within ``range_m``, or ``range_m`` when it meets none.

Obstacles are the scene's static circles (intersected analytically, so a circle is a true circle
and not gym-auv's 17-vertex ring) and the moving vessels' hull polygons (intersected edge by edge).
Pruning loses no accuracy: obstacles whose enclosing circle lies beyond ``range_m`` are skipped,
and each remaining obstacle is intersected only with the rays inside its enclosing circle's
angular window (thesis §4.1.2); all (ray, obstacle) candidate pairs are then solved in one
vectorised pass. Rays are fresh every call; there is no stale reading.

Inside an obstacle: if the sensor lies inside (or on the boundary of; for circles, within
``CONTACT_TOLERANCE_M``) an obstacle, every ray reads 0 m for that obstacle. gym-auv would report
the exit point through the boundary instead; a sensor inside a hull is a collision, and 0 m says
so on every ray.

Obstacle velocity (thesis ``v_y``): for a ray that hits a moving vessel, the vessel's **absolute**
NED velocity (not relative to the own vessel; as in gym-auv) is projected on the ray. The radial
component is positive when the obstacle moves toward the sensor along the ray; the lateral
component is the projection on ``(-sin, cos)`` of the world ray angle, i.e. positive when the
obstacle moves to the right of the ray seen from the sensor (gym-auv's component 0). Static
circles read 0 for both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from auv_ray.envs.dynamics import WIDTH_M
from auv_ray.envs.scene import Scene

COLLISION_DISTANCE_M = WIDTH_M  # own vessel width [m]: a ray closer than this is a collision
CONTACT_TOLERANCE_M = 1e-9  # a sensor this close outside a circle counts as touching it [m]


@dataclass(frozen=True)
class RangefinderReading:
    """One sweep of the rangefinder; arrays are indexed by ray."""

    distances_m: np.ndarray  # [n_rays] distance to the first boundary hit, range_m if none [m]
    radial_speed_mps: np.ndarray  # [n_rays] hit obstacle speed toward the sensor (v_y) [m/s]
    lateral_speed_mps: np.ndarray  # [n_rays] hit obstacle's speed across the ray [m/s]
    hit_index: np.ndarray  # [n_rays] int, -1 none; index into circles, then N + vessel index


def ray_angles(n_rays: int) -> np.ndarray:
    """Body-frame ray angles [rad]: ray i at -pi + (i + 1) * 2 * pi / n_rays."""
    return -np.pi + (np.arange(n_rays) + 1.0) * (2.0 * np.pi / n_rays)


class Rangefinder:
    """Casts ``n_rays`` rays of length ``range_m`` around the own vessel and reports exact hits."""

    def __init__(self, n_rays: int = 256, range_m: float = 150.0):
        if int(n_rays) != n_rays or n_rays < 1:
            raise ValueError(f"rangefinder n_rays must be a positive integer, got {n_rays!r}")
        if not np.isfinite(range_m) or range_m <= 0.0:
            raise ValueError(
                f"rangefinder range_m must be a positive finite number, got {range_m!r}"
            )
        self.n_rays = int(n_rays)
        self.range_m = float(range_m)
        self.ray_angles_body_rad = ray_angles(self.n_rays)
        self._cos_body = np.cos(self.ray_angles_body_rad)
        self._sin_body = np.sin(self.ray_angles_body_rad)

    def ray_directions_ned(self, heading_rad: float) -> np.ndarray:
        """[n_rays, 2] unit ray directions in NED for a vessel heading ``heading_rad``."""
        c, s = np.cos(heading_rad), np.sin(heading_rad)
        return np.stack(
            (self._cos_body * c - self._sin_body * s, self._sin_body * c + self._cos_body * s),
            axis=1,
        )

    def measure(self, scene: Scene) -> RangefinderReading:
        """Cast every ray against the scene's circles and vessel hulls."""
        position_m = np.asarray(scene.position_m, dtype=float)
        heading_rad = float(scene.heading_rad)
        dirs_R_2 = self.ray_directions_ned(heading_rad)
        centers = np.asarray(scene.circle_centers_m, dtype=float).reshape(-1, 2)
        radii = np.asarray(scene.circle_radii_m, dtype=float).reshape(-1)
        hulls = np.asarray(scene.vessel_hulls_m, dtype=float)
        if hulls.ndim != 3:  # no vessels may come as an empty array of any shape
            hulls = hulls.reshape(0, 1, 2)
        n_circles = radii.shape[0]
        best_m = np.full(self.n_rays, self.range_m)
        best_index = np.full(self.n_rays, -1, dtype=np.int64)
        radial_mps = np.zeros(self.n_rays)
        lateral_mps = np.zeros(self.n_rays)

        circle_ids = _circles_in_range(centers, radii, position_m, self.range_m)
        vessel_ids = _polygons_in_range(hulls, position_m, self.range_m)
        n_c, n_v = circle_ids.shape[0], vessel_ids.shape[0]
        if n_c + n_v:
            # one angular-window pass over the enclosing circles of both kinds, circles first
            rel_C_2, radii_C = centers[circle_ids] - position_m, radii[circle_ids]
            rel_V_K_2 = hulls[vessel_ids] - position_m
            center_V_2, radius_V = _enclosing_circles(rel_V_K_2)
            ray_P, obs_P = self._candidate_pairs(
                np.concatenate((rel_C_2, center_V_2)),
                np.concatenate((radii_C, radius_V)),
                heading_rad,
            )
            split = int(np.searchsorted(obs_P, n_c))  # pairs are grouped by obstacle
            t_P = np.empty(ray_P.shape[0])
            if split:
                c_P = obs_P[:split]
                t_P[:split] = _ray_circle_distances(
                    dirs_R_2[ray_P[:split]], rel_C_2[c_P], radii_C[c_P]
                )
            if n_v:
                # the sensor can only be inside a hull whose enclosing circle holds it
                inside_V = (center_V_2**2).sum(axis=1) <= radius_V**2
                if inside_V.any():
                    inside_V[inside_V] = _origin_inside(rel_V_K_2[inside_V])
                v_P = obs_P[split:] - n_c
                next_V_K_2 = np.concatenate((rel_V_K_2[:, 1:], rel_V_K_2[:, :1]), axis=1)
                t_P[split:] = _ray_polygon_distances(
                    dirs_R_2[ray_P[split:]], rel_V_K_2[v_P], next_V_K_2[v_P], inside_V[v_P]
                )
            obstacle_O = np.concatenate((circle_ids, vessel_ids + n_circles))
            _take_closest(best_m, best_index, ray_P, t_P, obstacle_O[obs_P])

            vessel_hit = best_index >= n_circles
            if vessel_hit.any():
                v_H_2 = np.asarray(scene.vessel_velocities_mps, dtype=float)[
                    best_index[vessel_hit] - n_circles
                ]
                d_H_2 = dirs_R_2[vessel_hit]
                radial_mps[vessel_hit] = -(d_H_2[:, 0] * v_H_2[:, 0] + d_H_2[:, 1] * v_H_2[:, 1])
                lateral_mps[vessel_hit] = -d_H_2[:, 1] * v_H_2[:, 0] + d_H_2[:, 0] * v_H_2[:, 1]
        return RangefinderReading(
            distances_m=best_m,
            radial_speed_mps=radial_mps,
            lateral_speed_mps=lateral_mps,
            hit_index=best_index,
        )

    def _candidate_pairs(
        self, rel_O_2: np.ndarray, radius_O: np.ndarray, heading_rad: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """(ray index [P], obstacle index [P]) of the rays that can meet each enclosing circle.

        A ray can only meet a circle of radius R seen at distance d and body bearing beta if its
        angle is within arcsin(R / d) of beta (thesis §4.1.2); one ray of margin is added on each
        side. A sensor inside (or touching) the circle gets every ray.
        """
        n_rays = self.n_rays
        dtheta = 2.0 * np.pi / n_rays
        dist_O = np.sqrt(rel_O_2[:, 0] ** 2 + rel_O_2[:, 1] ** 2)
        bearing_O = np.arctan2(rel_O_2[:, 1], rel_O_2[:, 0]) - heading_rad
        inside_O = dist_O <= radius_O + CONTACT_TOLERANCE_M
        ratio_O = np.divide(radius_O, dist_O, out=np.ones_like(dist_O), where=dist_O > 0.0)
        half_width_O = np.where(inside_O, np.pi, np.arcsin(np.minimum(ratio_O, 1.0)))
        # ray i sits at -pi + (i + 1) dtheta, i.e. i = (angle + pi) / dtheta - 1
        lo_O = np.floor((bearing_O - half_width_O + np.pi) / dtheta).astype(np.int64) - 2
        hi_O = np.ceil((bearing_O + half_width_O + np.pi) / dtheta).astype(np.int64)
        count_O = np.minimum(hi_O - lo_O + 1, n_rays)
        lo_O = np.where(count_O >= n_rays, 0, lo_O)
        obs_P = np.repeat(np.arange(rel_O_2.shape[0]), count_O)
        first_P = np.repeat(np.cumsum(count_O) - count_O, count_O)
        ray_P = (np.repeat(lo_O, count_O) + np.arange(obs_P.shape[0]) - first_P) % n_rays
        return ray_P, obs_P


def _take_closest(
    best_m: np.ndarray,
    best_index: np.ndarray,
    ray_P: np.ndarray,
    t_P: np.ndarray,
    obstacle_P: np.ndarray,
) -> None:
    """Per ray, keep the nearest candidate hit (the first listed on ties) in place."""
    order = np.lexsort((t_P, ray_P))
    ray_sorted = ray_P[order]
    first = np.ones(order.shape[0], dtype=bool)
    first[1:] = ray_sorted[1:] != ray_sorted[:-1]
    pick = order[first]
    closer = t_P[pick] < best_m[ray_P[pick]]
    pick = pick[closer]
    best_m[ray_P[pick]] = t_P[pick]
    best_index[ray_P[pick]] = obstacle_P[pick]


def _circles_in_range(
    centers_C_2: np.ndarray, radii_C: np.ndarray, position_m: np.ndarray, range_m: float
) -> np.ndarray:
    """Indices of circles whose boundary may lie within ``range_m`` of the sensor."""
    if radii_C.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    rel = centers_C_2 - position_m
    dist = np.sqrt(rel[:, 0] ** 2 + rel[:, 1] ** 2)
    return np.flatnonzero(dist - radii_C <= range_m)


def _enclosing_circles(hulls_M_K_2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(centre [M, 2], radius [M]): vertex mean and the largest vertex distance from it."""
    centers = hulls_M_K_2.mean(axis=1)
    radii = np.sqrt(((hulls_M_K_2 - centers[:, None, :]) ** 2).sum(axis=2)).max(axis=1)
    return centers, radii


def _polygons_in_range(
    hulls_M_K_2: np.ndarray, position_m: np.ndarray, range_m: float
) -> np.ndarray:
    """Indices of hulls whose bounding box reaches within ``range_m`` of ``position_m``.

    A box test is looser than the range circle (it keeps hulls near the box corners) and
    cheaper; the angular window and the exact intersection do the rest.
    """
    if hulls_M_K_2.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    lo = hulls_M_K_2.min(axis=1) - position_m
    hi = hulls_M_K_2.max(axis=1) - position_m
    return np.flatnonzero(((lo <= range_m) & (hi >= -range_m)).all(axis=1))


def _ray_circle_distances(
    dirs_P_2: np.ndarray, rel_P_2: np.ndarray, radii_P: np.ndarray
) -> np.ndarray:
    """[P] distance along ray p to circle p's boundary (sensor at the origin), inf if missed.

    A sensor inside or on the circle (within ``CONTACT_TOLERANCE_M``) reads 0. The near root is
    computed in the cancellation-free form ``(|c|^2 - r^2) / (t_ca + sqrt(r^2 - p^2))``.
    """
    rx, ry = rel_P_2[:, 0], rel_P_2[:, 1]
    dx, dy = dirs_P_2[:, 0], dirs_P_2[:, 1]
    dist = np.sqrt(rx * rx + ry * ry)
    t_ca = dx * rx + dy * ry  # along-ray distance to the closest approach
    perp = np.abs(dx * ry - dy * rx)  # miss distance of the ray's line
    disc = (radii_P - perp) * (radii_P + perp)
    power = (dist - radii_P) * (dist + radii_P)  # |c|^2 - r^2 > 0 outside
    hit = (disc >= 0.0) & (t_ca > 0.0)
    near_root = t_ca + np.sqrt(np.maximum(disc, 0.0))  # > 0 wherever hit
    t = np.divide(power, near_root, out=np.full_like(power, np.inf), where=hit)
    t[dist <= radii_P + CONTACT_TOLERANCE_M] = 0.0
    return t


def _ray_polygon_distances(
    dirs_P_2: np.ndarray, a_P_K_2: np.ndarray, b_P_K_2: np.ndarray, inside_P: np.ndarray
) -> np.ndarray:
    """[P] distance along ray p to the boundary of polygon p (edges a -> b), inf if missed.

    Every edge is intersected exactly (vertices inclusive, so grazing a corner is a hit); an edge
    collinear with a ray reports its nearest point in front of the sensor. A sensor inside or on
    the polygon (``inside_P``) reads 0.
    """
    ax, ay = a_P_K_2[..., 0], a_P_K_2[..., 1]
    bx, by = b_P_K_2[..., 0], b_P_K_2[..., 1]
    ex, ey = bx - ax, by - ay
    dx, dy = dirs_P_2[:, 0:1], dirs_P_2[:, 1:2]

    denom = dx * ey - dy * ex  # cross(d, e)
    num_t = ax * ey - ay * ex  # cross(a, e)
    num_u = ax * dy - ay * dx  # cross(a, d)
    edge_len = np.sqrt(ex * ex + ey * ey)
    parallel = np.abs(denom) <= 1e-12 * edge_len
    crossing = ~parallel
    t = np.divide(num_t, denom, out=np.full_like(denom, np.inf), where=crossing)
    u = np.divide(num_u, denom, out=np.full_like(denom, np.inf), where=crossing)
    hit = crossing & (t >= 0.0) & (u >= 0.0) & (u <= 1.0)
    t = np.where(hit, t, np.inf)
    if parallel.any():
        on_line = parallel & (np.abs(num_u) <= 1e-9 * np.maximum(edge_len, 1.0))
        ta, tb = dx * ax + dy * ay, dx * bx + dy * by
        lo, hi = np.minimum(ta, tb), np.maximum(ta, tb)
        t_line = np.where(lo >= 0.0, lo, np.where(hi >= 0.0, 0.0, np.inf))
        t = np.where(on_line, t_line, t)
    t_P = t.min(axis=1)
    t_P[inside_P] = 0.0
    return t_P


def _origin_inside(hulls_V_K_2: np.ndarray) -> np.ndarray:
    """[V] bool: the origin lies inside or on each polygon (even-odd rule plus an on-edge check)."""
    a = hulls_V_K_2
    b = np.roll(hulls_V_K_2, -1, axis=1)
    ax, ay, bx, by = a[..., 0], a[..., 1], b[..., 0], b[..., 1]
    straddle = (ay > 0.0) != (by > 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        x_cross = ax + (bx - ax) * (0.0 - ay) / (by - ay)
    crossings = (straddle & (x_cross > 0.0)).sum(axis=1)
    inside = (crossings % 2) == 1
    cross = ax * by - ay * bx  # zero when the origin is on the edge's line
    within = (ax * bx + ay * by) <= 0.0  # origin between a and b along that line
    on_edge = ((np.abs(cross) <= 1e-12 * np.maximum(1.0, np.abs(ax) + np.abs(bx))) & within).any(
        axis=1
    )
    return inside | on_edge


def hull_overlap(scene: Scene) -> bool:
    """True when the own hull polygon intersects (or touches) any circle or vessel hull."""
    own_K_2 = np.asarray(scene.own_hull_m, dtype=float)
    own_center = own_K_2.mean(axis=0)
    own_radius = float(np.sqrt(((own_K_2 - own_center) ** 2).sum(axis=1)).max())

    radii = np.asarray(scene.circle_radii_m, dtype=float)
    if radii.size:
        centers = np.asarray(scene.circle_centers_m, dtype=float)
        near = np.sqrt(((centers - own_center) ** 2).sum(axis=1)) <= radii + own_radius
        if near.any() and _polygon_touches_circles(own_K_2, centers[near], radii[near]):
            return True

    hulls = np.asarray(scene.vessel_hulls_m, dtype=float)
    if hulls.shape[0]:
        near = _polygons_in_range(hulls, own_center, own_radius)
        for hull_K_2 in hulls[near]:
            if _polygons_touch(own_K_2, hull_K_2):
                return True
    return False


def _polygon_touches_circles(
    poly_K_2: np.ndarray, centers_C_2: np.ndarray, radii_C: np.ndarray
) -> bool:
    """Any circle whose centre is inside the polygon or within its radius of an edge."""
    a = poly_K_2[None, :, :]
    e = np.roll(poly_K_2, -1, axis=0)[None, :, :] - a
    w = centers_C_2[:, None, :] - a  # [C, K, 2]
    e_sq = np.maximum((e**2).sum(axis=2), 1e-300)
    s = np.clip((w * e).sum(axis=2) / e_sq, 0.0, 1.0)
    closest = w - s[..., None] * e
    edge_dist_C = np.sqrt((closest**2).sum(axis=2)).min(axis=1)
    if (edge_dist_C <= radii_C).any():
        return True
    inside_C = _origin_inside(poly_K_2[None, :, :] - centers_C_2[:, None, :])
    return bool(inside_C.any())


def _polygons_touch(p_K_2: np.ndarray, q_J_2: np.ndarray) -> bool:
    """Two simple polygons intersect: some pair of edges meets, or one holds the other's vertex."""
    pa, pb = p_K_2, np.roll(p_K_2, -1, axis=0)
    qa, qb = q_J_2, np.roll(q_J_2, -1, axis=0)

    def orient(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (
            b[..., 0] - o[..., 0]
        )

    P1, P2 = pa[:, None, :], pb[:, None, :]
    Q1, Q2 = qa[None, :, :], qb[None, :, :]
    d1 = orient(Q1, Q2, P1)
    d2 = orient(Q1, Q2, P2)
    d3 = orient(P1, P2, Q1)
    d4 = orient(P1, P2, Q2)
    proper = (d1 * d2 <= 0.0) & (d3 * d4 <= 0.0)
    # exclude collinear-but-disjoint edges: all four orientations zero needs an overlap check
    collinear = (d1 == 0.0) & (d2 == 0.0) & (d3 == 0.0) & (d4 == 0.0)
    if collinear.any():
        overlap = (
            (np.minimum(P1[..., 0], P2[..., 0]) <= np.maximum(Q1[..., 0], Q2[..., 0]))
            & (np.minimum(Q1[..., 0], Q2[..., 0]) <= np.maximum(P1[..., 0], P2[..., 0]))
            & (np.minimum(P1[..., 1], P2[..., 1]) <= np.maximum(Q1[..., 1], Q2[..., 1]))
            & (np.minimum(Q1[..., 1], Q2[..., 1]) <= np.maximum(P1[..., 1], P2[..., 1]))
        )
        proper = np.where(collinear, overlap, proper)
    if proper.any():
        return True
    if _origin_inside((q_J_2 - p_K_2[0])[None])[0]:
        return True
    return bool(_origin_inside((p_K_2 - q_J_2[0])[None])[0])
