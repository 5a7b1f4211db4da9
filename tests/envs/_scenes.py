"""Hand-built scenes for the sensing tests (no environment needed)."""

from __future__ import annotations

import numpy as np

from auv_ray.envs.scene import Scene


def pentagon(width_m: float, position_m, heading_rad: float) -> np.ndarray:
    """[5, 2] gym-auv vessel hull (length 2w, beam w, bow along heading) about ``position_m``."""
    w = width_m
    base = np.array(
        [(-w / 2, -w / 2), (-w / 2, w / 2), (w / 2, w / 2), (3 * w / 2, 0.0), (w / 2, -w / 2)]
    )
    c, s = np.cos(heading_rad), np.sin(heading_rad)
    return base @ np.array([[c, -s], [s, c]]).T + np.asarray(position_m, dtype=float)


def make_scene(
    position_m=(0.0, 0.0),
    heading_rad: float = 0.0,
    circles=(),
    hulls=None,
    velocities=None,
    path_points_m=None,
    trail_m=None,
    velocity_ned_mps=(0.0, 0.0),
    own_width_m: float = 1.0,
) -> Scene:
    """A Scene from plain lists: ``circles`` as (x, y, r) triples, ``hulls`` as [M, K, 2]."""
    circles = np.asarray(circles, dtype=float).reshape(-1, 3)
    hulls = np.zeros((0, 5, 2)) if hulls is None else np.asarray(hulls, dtype=float)
    velocities = (
        np.zeros((hulls.shape[0], 2)) if velocities is None else np.asarray(velocities, dtype=float)
    )
    position = np.asarray(position_m, dtype=float)
    return Scene(
        position_m=position,
        heading_rad=float(heading_rad),
        velocity_ned_mps=np.asarray(velocity_ned_mps, dtype=float),
        path_points_m=np.zeros((0, 2))
        if path_points_m is None
        else np.asarray(path_points_m, float),
        trail_m=np.zeros((0, 2)) if trail_m is None else np.asarray(trail_m, dtype=float),
        circle_centers_m=circles[:, :2],
        circle_radii_m=circles[:, 2],
        vessel_hulls_m=hulls,
        vessel_velocities_mps=velocities.reshape(-1, 2),
        own_hull_m=_centred(pentagon(own_width_m, position, heading_rad), position),
    )


def _centred(hull_K_2: np.ndarray, position_m: np.ndarray) -> np.ndarray:
    """The hull shifted so that its vertex mean sits on ``position_m``."""
    return hull_K_2 - hull_K_2.mean(axis=0) + position_m
