"""Where the third-party benchmark maps live: one setting, the ``HOMENAV_DATA`` environment variable.

Default ``../shared/data`` (relative to the current directory). Tests and benchmarks use this to
find the Moving AI, ROS and HouseExpo maps; homenav itself never needs them.
"""

from __future__ import annotations

import os
from pathlib import Path

ENV_VAR = "HOMENAV_DATA"
DEFAULT = "../shared/data"


def shared_data_dir() -> Path:
    """The configured data folder (it may not exist)."""
    return Path(os.environ.get(ENV_VAR, DEFAULT)).expanduser().resolve()
