"""What a real robot has instead of the simulator's omniscience: its sensors and its local map.

* :mod:`~homenav.perception.lidar` -- a seeded 2-D LiDAR model (noise, dropouts, spurious returns,
  quantisation; presets from the datasheets of common home-robot LiDARs) on the exact ray caster;
  beams stop at walls, unmapped objects and movers, so what is behind them is not seen.
* :mod:`~homenav.perception.local_grid` -- a rolling local obstacle grid (Nav2's obstacle layer:
  marking and ray-trace clearing, clamped log-odds) and the static map merged with it.
* :mod:`~homenav.perception.odometry` -- actuation noise (the velocity motion model, latency, a
  first-order response), wheel encoders with calibration errors, dead reckoning.
* :mod:`~homenav.perception.localization` -- scan-to-map correction (a correlative search and a
  robust Gauss-Newton refinement on the map's signed distance field) that keeps the pose error
  bounded, with its uncertainty.

Every piece is plain data in and out (numpy arrays, frozen dataclasses) and seeded where it draws.
The parameters and their sources: ``docs/perception.md``.
"""

from __future__ import annotations

from homenav.perception.lidar import LIDAR_PRESETS, Lidar, LidarConfig, Scan
from homenav.perception.local_grid import LocalGrid, LocalGridConfig
from homenav.perception.localization import (
    Localizer,
    LocalizerConfig,
    PoseEstimate,
    distance_field,
    match_scan,
)
from homenav.perception.odometry import (
    MOTION_NOISE_PRESETS,
    Executed,
    MotionNoise,
    MotionNoiseConfig,
    Odometry,
    WheelEncoders,
)

__all__ = [
    "LIDAR_PRESETS",
    "MOTION_NOISE_PRESETS",
    "Executed",
    "Lidar",
    "LidarConfig",
    "LocalGrid",
    "LocalGridConfig",
    "Localizer",
    "LocalizerConfig",
    "MotionNoise",
    "MotionNoiseConfig",
    "Odometry",
    "PoseEstimate",
    "Scan",
    "WheelEncoders",
    "distance_field",
    "match_scan",
]
