"""The path to follow: a PCHIP curve through waypoints, parameterised by arclength.

As in gym-auv, x(t) and y(t) are monotone piecewise-cubic Hermite interpolants (scipy's PCHIP) of
the waypoints over the cumulative chord length t. The curve is sampled finely, its arclength
measured, and then resampled at (nearly) uniform arclength steps of ``spacing_m``: ``points_m[i]``
lies at arclength ``arclengths_m[i]`` exactly. Positions between samples are interpolated linearly
(the chord error at 1 m spacing is far below a millimetre for the curvatures that occur) and
continue along the end tangents beyond either end, as scipy's PCHIP extrapolation does for straight
paths.

Frames: NED plane, x north and y east [m]; directions from north toward east [rad].
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import PchipInterpolator

from auv_ray.envs.dynamics import wrap_angle

FINE_STEP_M = 0.05  # chord-parameter step of the fine sampling used to measure arclength [m]
CORNER_WINDOW_M = 100.0  # a corner turns the path direction between s - this and s + this [m]
CORNER_MIN_TURN_RAD = math.radians(30.0)  # ... by at least this much [rad]


class Path:
    """An arclength-parameterised PCHIP path with nearest-point projection and path geometry."""

    def __init__(self, waypoints_m: np.ndarray, spacing_m: float = 1.0):
        waypoints = np.asarray(waypoints_m, dtype=np.float64)
        if waypoints.ndim != 2 or waypoints.shape[1] != 2 or len(waypoints) < 2:
            raise ValueError(f"waypoints_m must have shape [N >= 2, 2], got {waypoints.shape}")
        if not np.all(np.isfinite(waypoints)):
            raise ValueError("waypoints_m must be finite")
        keep = np.concatenate([[True], np.linalg.norm(np.diff(waypoints, axis=0), axis=1) > 0.0])
        waypoints = waypoints[keep]
        if len(waypoints) < 2:
            raise ValueError("waypoints_m must contain at least two distinct points")
        chord_t = np.concatenate(
            [[0.0], np.cumsum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1))]
        )
        curve = PchipInterpolator(chord_t, waypoints, axis=0)

        fine_t = np.linspace(
            0.0, chord_t[-1], max(2, int(math.ceil(chord_t[-1] / FINE_STEP_M)) + 1)
        )
        fine_xy = curve(fine_t)
        fine_s = np.concatenate(
            [[0.0], np.cumsum(np.linalg.norm(np.diff(fine_xy, axis=0), axis=1))]
        )
        length_m = float(fine_s[-1])

        n_points = max(2, int(math.ceil(length_m / spacing_m)) + 1)
        arclengths = np.linspace(0.0, length_m, n_points)
        t_at_s = np.interp(arclengths, fine_s, fine_t)
        points = curve(t_at_s)
        derivative = curve.derivative()(t_at_s)
        speed = np.linalg.norm(derivative, axis=1)
        finite_difference = np.gradient(points, axis=0)
        tangent = np.where((speed > 1e-9)[:, None], derivative, finite_difference)
        directions = np.unwrap(np.arctan2(tangent[:, 1], tangent[:, 0]))

        self.waypoints_m = waypoints
        self.length_m = length_m
        self.spacing_m = length_m / (n_points - 1)
        self.arclengths_m = arclengths  # [P] arclength of each point [m]
        self.points_m = points  # [P, 2] polyline for projection and rendering [m]
        self.directions_rad = directions  # [P] unwrapped path direction chi_p at each point [rad]
        self._segment_start_S_2 = points[:-1]
        self._segment_S_2 = np.diff(points, axis=0)
        self._segment_length2_S = np.maximum(
            np.einsum("ij,ij->i", self._segment_S_2, self._segment_S_2), 1e-18
        )
        for array in (self.waypoints_m, self.arclengths_m, self.points_m, self.directions_rad):
            array.setflags(write=False)

    @property
    def start_m(self) -> np.ndarray:
        """[2] first point of the path [m]."""
        return self.points_m[0]

    @property
    def end_m(self) -> np.ndarray:
        """[2] last point of the path, the goal [m]."""
        return self.points_m[-1]

    def positions(self, s_m: np.ndarray) -> np.ndarray:
        """[N, 2] points at arclengths ``s_m`` [m]; beyond the ends along the end tangents."""
        s = np.asarray(s_m, dtype=np.float64)
        inside = np.clip(s, 0.0, self.length_m)
        xy = np.stack(
            [
                np.interp(inside, self.arclengths_m, self.points_m[:, 0]),
                np.interp(inside, self.arclengths_m, self.points_m[:, 1]),
            ],
            axis=-1,
        )
        beyond = (s - inside)[..., None]
        direction = np.where(s < 0.0, self.directions_rad[0], self.directions_rad[-1])
        return xy + beyond * np.stack([np.cos(direction), np.sin(direction)], axis=-1)

    def position(self, s_m: float) -> np.ndarray:
        """[2] point at arclength ``s_m`` [m]."""
        return self.positions(np.array([s_m]))[0]

    def direction(self, s_m: float) -> float:
        """Path direction chi_p(s) = atan2(y'(s), x'(s)), wrapped to [-pi, pi)."""
        return wrap_angle(float(np.interp(s_m, self.arclengths_m, self.directions_rad)))

    def project(self, position_m: np.ndarray) -> float:
        """Arclength s_bar [m] of the nearest point on the path (eq. 3.2), exact over the polyline.

        A global search over every segment: it never jumps to a wrong branch because of a window,
        and is vectorised, so it costs tens of microseconds for a kilometre-long path.
        """
        relative_S_2 = np.asarray(position_m, dtype=np.float64) - self._segment_start_S_2
        t_S = np.einsum("ij,ij->i", relative_S_2, self._segment_S_2) / self._segment_length2_S
        np.clip(t_S, 0.0, 1.0, out=t_S)
        offset_S_2 = relative_S_2 - t_S[:, None] * self._segment_S_2
        nearest = int(np.argmin(np.einsum("ij,ij->i", offset_S_2, offset_S_2)))
        return float(self.arclengths_m[nearest] + t_S[nearest] * self.spacing_m)

    def corner_arclengths(
        self, window_m: float = CORNER_WINDOW_M, min_turn_rad: float = CORNER_MIN_TURN_RAD
    ) -> np.ndarray:
        """Arclengths [m] of the path's corners: the interior waypoints at which the path
        direction ``window_m`` after differs from the one ``window_m`` before by at least
        ``min_turn_rad`` (a PCHIP path bends only around its waypoints)."""
        corners = []
        for waypoint in self.waypoints_m[1:-1]:
            s_m = self.project(waypoint)
            before = self.direction(max(0.0, s_m - window_m))
            after = self.direction(min(self.length_m, s_m + window_m))
            if abs(wrap_angle(after - before)) >= min_turn_rad:
                corners.append(s_m)
        return np.array(corners, dtype=np.float64)

    def cross_track_error(self, position_m: np.ndarray, s_bar_m: float) -> float:
        """Signed cross-track error y_e [m] of thesis eq. 3.6: positive to starboard of the path.

        y_e = -(x - x_p) sin(chi_p) + (y - y_p) cos(chi_p), evaluated at the nearest point s_bar.
        """
        x_p, y_p = self.position(s_bar_m)
        chi_p = self.direction(s_bar_m)
        return float(
            -(position_m[0] - x_p) * math.sin(chi_p) + (position_m[1] - y_p) * math.cos(chi_p)
        )


def random_waypoints_through_origin(
    rng: np.random.Generator, radius_m: float = 400.0
) -> np.ndarray:
    """gym-auv's ``RandomCurveThroughOrigin`` waypoints: 5 or 7 points through the origin.

    The start lies ``radius_m`` from the origin at a uniform angle, the end opposite it. With
    k in {1, 2} (each with probability 1/2), k intermediate points on each side lie at fractions
    (k - w)/(k + 1) of the way to the start/end, each moved by one scalar
    U(-1/2, 1/2) * 2 radius/(k + 1) added to both coordinates (gym-auv's rule: the offset lies
    along the (1, 1) diagonal).
    """
    k = int(rng.integers(2, 6)) // 2
    angle = rng.uniform(-math.pi, math.pi)
    start = radius_m * np.array([math.cos(angle), math.sin(angle)])
    end = -start
    spread = 2.0 * radius_m / (k + 1)
    start_side, end_side = [], []
    for w in range(k):
        fraction = (k - w) / (k + 1)
        start_side.append(fraction * start + spread * (rng.uniform() - 0.5))
        end_side.append(fraction * end + spread * (rng.uniform() - 0.5))
    return np.array([start, *start_side, np.zeros(2), *reversed(end_side), end])
