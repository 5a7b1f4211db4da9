"""Rangefinder features for the observation: per-ray closeness and speeds, and Meyer's sectors.

Scales (every feature lies in [-1, 1]):

- closeness ``1 - clip(d / range_m, 0, 1)``: 0 when nothing is within range, 1 at contact;
- radial and lateral obstacle speeds divided by ``SPEED_SCALE_MPS`` = 3 m/s (the fastest moving
  obstacle in the training scenario, speeds U(1, 3) m/s) and clipped to [-1, 1]. gym-auv clipped
  the raw m/s to [-1, 1], which saturated for most vessels.
"""

from __future__ import annotations

import numpy as np

from auv_ray.envs.rangefinder import RangefinderReading

SPEED_SCALE_MPS = 3.0  # obstacle speed that maps to feature value 1 [m/s]
SECTOR_LOGISTIC_C = 0.1  # Meyer's sector partition steepness


def closeness(distances_m: np.ndarray, range_m: float) -> np.ndarray:
    """``1 - clip(d / range, 0, 1)``: 0 for nothing in range, 1 at contact."""
    return 1.0 - np.clip(np.asarray(distances_m, dtype=float) / float(range_m), 0.0, 1.0)


def scaled_speed(speed_mps: np.ndarray) -> np.ndarray:
    """Obstacle speed divided by ``SPEED_SCALE_MPS`` and clipped to [-1, 1]."""
    return np.clip(np.asarray(speed_mps, dtype=float) / SPEED_SCALE_MPS, -1.0, 1.0)


def lidar_features(reading: RangefinderReading, range_m: float) -> np.ndarray:
    """[3, n_rays] float32: closeness, radial speed (toward the vessel positive), lateral speed."""
    return np.stack(
        (
            closeness(reading.distances_m, range_m),
            scaled_speed(reading.radial_speed_mps),
            scaled_speed(reading.lateral_speed_mps),
        )
    ).astype(np.float32)


def sector_of_ray(n_rays: int, n_sectors: int = 9, c: float = SECTOR_LOGISTIC_C) -> np.ndarray:
    """[n_rays] sector index of each ray, Meyer's logistic partition (dense sectors ahead).

    ``sigma(x) = n_sectors / (1 + exp((n_rays / 2 - x) / (c * n_rays)))`` and
    ``sector(i) = floor(sigma(i) - sigma(0))``. Sizes for 9 sectors: 180 rays give
    [54, 15, 10, 8, 8, 9, 10, 15, 51]; 256 rays give [77, 20, 15, 11, 12, 12, 15, 22, 72].
    """
    if n_sectors < 1 or n_sectors > n_rays:
        raise ValueError(f"n_sectors must be in [1, n_rays={n_rays}], got {n_sectors!r}")
    x = np.arange(n_rays, dtype=float)

    def sigma(v: np.ndarray | float) -> np.ndarray:
        return n_sectors / (1.0 + np.exp((n_rays / 2.0 - v) / (c * n_rays)))

    sector = np.floor(sigma(x) - sigma(0.0)).astype(np.int64)
    return np.clip(sector, 0, n_sectors - 1)


_SECTOR_CACHE: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}


def _sector_layout(n_rays: int, n_sectors: int) -> tuple[np.ndarray, np.ndarray]:
    """(sector start indices [n_sectors], sector of each ray [n_rays]), cached per layout."""
    key = (n_rays, n_sectors)
    if key not in _SECTOR_CACHE:
        sector_R = sector_of_ray(n_rays, n_sectors)
        sizes = np.bincount(sector_R, minlength=n_sectors)
        if (sizes == 0).any():
            raise ValueError(
                f"{n_sectors} sectors leave an empty sector with {n_rays} rays; use fewer sectors"
            )
        starts = np.concatenate(([0], np.cumsum(sizes)[:-1]))
        _SECTOR_CACHE[key] = (starts, sector_R)
    return _SECTOR_CACHE[key]


def sector_features(reading: RangefinderReading, range_m: float, n_sectors: int = 9) -> np.ndarray:
    """[3 * n_sectors] float32: per sector, the closest ray's closeness, radial and lateral speed.

    Layout: ``[closeness_0..S-1, radial_0..S-1, lateral_0..S-1]``, sectors ordered like the rays
    (from astern on the port side, through dead ahead, to astern on the starboard side). Pooling
    is by minimum distance (Meyer's feasibility pooling is not used); speeds are those of the ray
    that gave the minimum. Scales as in ``lidar_features``.
    """
    distances = np.asarray(reading.distances_m, dtype=float)
    starts, sector_R = _sector_layout(distances.shape[0], n_sectors)
    # sectors are contiguous runs of rays: sorting by (sector, distance) puts each sector's
    # closest ray (the first one on ties) at the sector's start index
    closest_S = np.lexsort((distances, sector_R))[starts]
    return np.concatenate(
        (
            closeness(distances[closest_S], range_m),
            scaled_speed(np.asarray(reading.radial_speed_mps)[closest_S]),
            scaled_speed(np.asarray(reading.lateral_speed_mps)[closest_S]),
        )
    ).astype(np.float32)
