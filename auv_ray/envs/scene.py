"""A read-only snapshot of the world at one instant, shared by the sensors and the renderers.

Frames: positions are in the NED plane, ``x`` north and ``y`` east, in metres; headings are
measured from north (``x``) toward east (``y``), in radians. Seen from above with north up,
east is to the right and a positive heading turns clockwise. The body frame has ``x`` forward
(bow) and ``y`` to starboard.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Scene:
    """Everything the rangefinder, the ego image and the full-scene renderer look at."""

    position_m: np.ndarray  # [2] own vessel position, NED [m]
    heading_rad: float  # own vessel heading psi, wrapped to [-pi, pi)
    velocity_ned_mps: np.ndarray  # [2] own vessel velocity over ground, NED [m/s]
    path_points_m: np.ndarray  # [P, 2] the path as a polyline, NED [m]
    trail_m: np.ndarray  # [T, 2] past own positions, oldest first, NED [m]
    circle_centers_m: np.ndarray  # [N, 2] static obstacle centres, NED [m]
    circle_radii_m: np.ndarray  # [N] static obstacle radii [m]
    vessel_hulls_m: np.ndarray  # [M, K, 2] moving vessel hull polygons in the world frame, NED [m]
    vessel_velocities_mps: np.ndarray  # [M, 2] moving vessel velocities, NED [m/s]
    own_hull_m: np.ndarray  # [K, 2] own hull polygon in the world frame, NED [m]
