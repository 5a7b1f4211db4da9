"""Per-ray lidar features and Meyer's sector pooling."""

from __future__ import annotations

import numpy as np
import pytest
from _scenes import make_scene, pentagon

from auv_ray.envs.lidar import SPEED_SCALE_MPS, lidar_features, sector_features, sector_of_ray
from auv_ray.envs.rangefinder import Rangefinder, RangefinderReading


def _reading(distances, radial=None, lateral=None) -> RangefinderReading:
    distances = np.asarray(distances, dtype=float)
    zeros = np.zeros_like(distances)
    return RangefinderReading(
        distances_m=distances,
        radial_speed_mps=zeros if radial is None else np.asarray(radial, dtype=float),
        lateral_speed_mps=zeros if lateral is None else np.asarray(lateral, dtype=float),
        hit_index=np.where(distances < 150.0, 0, -1),
    )


def test_meyer_sector_sizes_for_180_rays():
    sizes = np.bincount(sector_of_ray(180, 9), minlength=9)
    assert sizes.tolist() == [54, 15, 10, 8, 8, 9, 10, 15, 51]


def test_sector_sizes_for_256_rays_are_dense_ahead():
    sector = sector_of_ray(256, 9)
    sizes = np.bincount(sector, minlength=9)
    assert sizes.tolist() == [77, 20, 15, 11, 12, 12, 15, 22, 72]
    assert np.all(np.diff(sector) >= 0)  # contiguous, in ray order
    assert sector[127] == 4  # dead ahead is in the middle sector


def test_nothing_in_range_gives_zero_closeness_and_speed():
    reading = Rangefinder(256).measure(make_scene())
    lidar = lidar_features(reading, 150.0)
    sectors = sector_features(reading, 150.0)
    assert lidar.shape == (3, 256) and lidar.dtype == np.float32
    assert sectors.shape == (27,) and sectors.dtype == np.float32
    assert not lidar.any() and not sectors.any()


def test_closeness_and_speed_scaling():
    distances = np.full(8, 150.0)
    distances[[1, 2, 3]] = [0.0, 75.0, 300.0]
    radial = np.zeros(8)
    radial[[1, 2]] = [1.5, -9.0]
    lidar = lidar_features(_reading(distances, radial=radial, lateral=-radial), 150.0)
    assert lidar[0, 1] == 1.0 and lidar[0, 2] == pytest.approx(0.5) and lidar[0, 3] == 0.0
    assert lidar[1, 1] == pytest.approx(1.5 / SPEED_SCALE_MPS)
    assert lidar[1, 2] == -1.0  # clipped
    assert lidar[2, 1] == pytest.approx(-1.5 / SPEED_SCALE_MPS)
    assert np.all(np.abs(lidar) <= 1.0)


def test_sector_pooling_takes_the_closest_ray_and_its_speed():
    n_rays = 180
    sector = sector_of_ray(n_rays, 9)
    distances = np.full(n_rays, 150.0)
    radial = np.zeros(n_rays)
    ahead = np.flatnonzero(sector == 4)
    distances[ahead[0]], radial[ahead[0]] = 60.0, 3.0
    distances[ahead[-1]], radial[ahead[-1]] = 30.0, -1.5  # the closest one in the sector
    features = sector_features(_reading(distances, radial=radial), 150.0)
    closeness, radial_S = features[:9], features[9:18]
    assert closeness[4] == pytest.approx(0.8)
    assert radial_S[4] == pytest.approx(-1.5 / SPEED_SCALE_MPS)
    assert np.all(np.delete(closeness, 4) == 0.0)


def test_vessel_ahead_shows_in_the_middle_sector():
    hull = pentagon(10.0, (60.0, 0.0), np.pi)
    reading = Rangefinder().measure(make_scene(hulls=[hull], velocities=[(-2.0, 0.0)]))
    features = sector_features(reading, 150.0)
    assert features[4] == features[:9].max() > 0.5
    assert features[9 + 4] == pytest.approx(2.0 / SPEED_SCALE_MPS)


def test_too_many_sectors_is_rejected():
    with pytest.raises(ValueError, match="n_sectors"):
        sector_of_ray(8, 9)
