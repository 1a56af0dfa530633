"""Shared fixtures.

Third-party maps are found through HOMENAV_DATA (default: ../shared/data beside the repo).
Without them those tests skip with the reason; under CI (CI=true) missing data is a failure.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
FIXTURES = Path(__file__).resolve().parent / "fixtures"

os.environ.setdefault("HOMENAV_DATA", str(REPO.parent / "shared" / "data"))
os.environ.setdefault("MPLBACKEND", "Agg")
# tuned baselines are cached per test process in a folder of its own, never in the user's cache
os.environ["HOMENAV_TUNING_DIR"] = tempfile.mkdtemp(prefix="homenav-tuning-")


def _data_dir() -> Path:
    from homenav.maps.shared_data import shared_data_dir

    return shared_data_dir()


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The third-party data folder; skips (or fails under CI) when it is absent."""
    d = _data_dir()
    if not (d / "SOURCES.md").is_file():
        msg = f"third-party maps not found at {d} (set HOMENAV_DATA to the shared/data folder)"
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(msg + "; under CI=true missing data is a failure")
        pytest.skip(msg)
    return d


@pytest.fixture(scope="session")
def fixtures_dir() -> Path:
    return FIXTURES


def pytest_collection_modifyitems(config, items):
    """The long fuzz campaign (marker ``fuzz``) and the whole behaviour battery (``battery``) run only
    when asked for with ``-m fuzz`` / ``-m battery``."""
    chosen = config.getoption("-m") or ""
    reasons = (("fuzz", "the long fuzz campaign runs only with -m fuzz (see README, Tests)"),
               ("battery", "the whole behaviour battery runs only with -m battery (tests/battery.py)"))
    for marker, why in reasons:
        if marker in chosen:
            continue
        skip = pytest.mark.skip(reason=why)
        for item in items:
            if marker in item.keywords:
                item.add_marker(skip)
