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
* :mod:`~homenav.perception.tracking` -- movers from the returns the map does not explain
  (clustering, gated global-nearest-neighbour association, constant-velocity Kalman filters) and
  the CLEAR-MOT tracking quality.

Every piece is plain data in and out (numpy arrays, frozen dataclasses) and seeded where it draws.
The parameters and their sources: ``docs/perception.md`` and ``docs/tracking.md``. The main names,
loaded on first use (importing this package loads none of the compiled kernels):

>>> from homenav.perception import LIDAR_PRESETS, MOTION_NOISE_PRESETS
>>> sorted(LIDAR_PRESETS), sorted(MOTION_NOISE_PRESETS)
(['ideal', 'lds-01', 'lds-02', 'rplidar-a1m8'], ['low', 'none', 'typical'])
"""

from __future__ import annotations

import importlib

TYPE_CHECKING = False
if TYPE_CHECKING:  # pragma: no cover
    from typing import Any

_LAZY = {
    "LIDAR_PRESETS": "homenav.perception.lidar",
    "Lidar": "homenav.perception.lidar",
    "LidarConfig": "homenav.perception.lidar",
    "Scan": "homenav.perception.lidar",
    "LocalGrid": "homenav.perception.local_grid",
    "LocalGridConfig": "homenav.perception.local_grid",
    "Localizer": "homenav.perception.localization",
    "LocalizerConfig": "homenav.perception.localization",
    "PoseEstimate": "homenav.perception.localization",
    "distance_field": "homenav.perception.localization",
    "match_scan": "homenav.perception.localization",
    "MOTION_NOISE_PRESETS": "homenav.perception.odometry",
    "Executed": "homenav.perception.odometry",
    "MotionNoise": "homenav.perception.odometry",
    "MotionNoiseConfig": "homenav.perception.odometry",
    "Odometry": "homenav.perception.odometry",
    "WheelEncoders": "homenav.perception.odometry",
    "Tracker": "homenav.perception.tracking",
    "TrackerConfig": "homenav.perception.tracking",
    "Tracks": "homenav.perception.tracking",
    "tracking_errors": "homenav.perception.tracking",
    "tracking_quality": "homenav.perception.tracking",
}
__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'homenav.perception' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
