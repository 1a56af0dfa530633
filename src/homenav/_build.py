"""homenav's build backend: setuptools' (PEP 517), which then builds the search kernels for this machine.

What it does: ``pip install`` (``-e .`` or ``.``) calls :func:`build_editable` or
:func:`build_wheel`; each returns setuptools' wheel, after building the ahead-of-time search
kernels (:mod:`homenav.search.aot`) into their cache folder (``HOMENAV_KERNEL_DIR``, default
``~/.cache/homenav/kernels``), so that the first ``homenav`` command finds them instead of
waiting for them (18-30 s here). The kernels are compiled for this CPU, so they are never put in
the wheel: a wheel carried to another machine builds them there on first use, as does an install
whose build environment got another numba or numpy than the one installed (the module's key
names both), or one that skipped the build.

Why at install time: a newcomer's first command otherwise spends most of its time on this build
(measured in ``benchmarks/first_run.py``). For it pip's isolated build environment needs numba
(with numpy and llvmlite), which :func:`get_requires_for_build_wheel` and
:func:`get_requires_for_build_editable` add to setuptools' requirements (:data:`KERNEL_REQUIRES`,
the runtime dependency's own range); ``build_sdist`` needs only setuptools.

``HOMENAV_BUILD_KERNELS=0`` skips the build and the extra requirements. A build that fails (no C
compiler, say) never fails the install: the first use tries again and, failing that, runs numba's
JIT. Nothing here imports setuptools until a hook runs, so the module imports anywhere.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

#: what pip's build environment needs beyond setuptools to build the kernels (the runtime range)
KERNEL_REQUIRES = ["numba>=0.59"]

_AOT = Path(__file__).resolve().parent / "search" / "aot.py"


def kernels_wanted() -> bool:
    """Whether this build also builds the search kernels (not with ``HOMENAV_BUILD_KERNELS=0``).

    Returns
    -------
    bool
        True unless the environment variable ``HOMENAV_BUILD_KERNELS`` is ``0``.

    Examples
    --------
    >>> import os
    >>> kernels_wanted() == (os.environ.get("HOMENAV_BUILD_KERNELS", "1") != "0")
    True
    """
    return os.environ.get("HOMENAV_BUILD_KERNELS", "1") != "0"


def build_kernels(timeout_s: float = 900.0) -> bool:
    """Build the search kernels into their cache folder unless they are there (or not wanted).

    Runs :mod:`homenav.search.aot` as a script in this interpreter (which, in pip's build
    environment, has numba but not homenav's other dependencies).

    Parameters
    ----------
    timeout_s : float
        Longest wait for the build, in seconds.

    Returns
    -------
    bool
        True if the kernels are there now; False if the build was skipped or failed (the first use
        of the search tries again).

    Examples
    --------
    >>> import os
    >>> saved = os.environ.get("HOMENAV_BUILD_KERNELS")
    >>> os.environ["HOMENAV_BUILD_KERNELS"] = "0"
    >>> build_kernels()
    False
    >>> if saved is None:
    ...     del os.environ["HOMENAV_BUILD_KERNELS"]
    ... else:
    ...     os.environ["HOMENAV_BUILD_KERNELS"] = saved
    """
    if not kernels_wanted():
        return False
    print("homenav: building the search kernels for this machine (once per version) ...",
          file=sys.stderr, flush=True)
    try:
        proc = subprocess.run([sys.executable, str(_AOT)], stdin=subprocess.DEVNULL, capture_output=True,
                              text=True, timeout=timeout_s, check=False)
    except (OSError, subprocess.SubprocessError) as exc:
        print(f"homenav: kernels not built ({exc}); the first use builds them", file=sys.stderr)
        return False
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["?"])[-1]
        print(f"homenav: kernels not built ({last}); the first use builds them", file=sys.stderr)
        return False
    print(f"homenav: kernels in {proc.stdout.strip()}", file=sys.stderr)
    return True


def _setuptools() -> Any:
    from setuptools import build_meta  # type: ignore[import-untyped]  # (no stubs installed)

    return build_meta


def get_requires_for_build_wheel(config_settings: dict | None = None) -> list[str]:
    """setuptools' requirements, and numba's when the kernels are built (PEP 517 hook)."""
    extra = KERNEL_REQUIRES if kernels_wanted() else []
    return list(_setuptools().get_requires_for_build_wheel(config_settings)) + extra


def get_requires_for_build_editable(config_settings: dict | None = None) -> list[str]:
    """As :func:`get_requires_for_build_wheel`, for an editable install (PEP 660 hook)."""
    extra = KERNEL_REQUIRES if kernels_wanted() else []
    return list(_setuptools().get_requires_for_build_editable(config_settings)) + extra


def get_requires_for_build_sdist(config_settings: dict | None = None) -> list[str]:
    """setuptools' requirements (PEP 517 hook): an sdist holds no kernels."""
    return list(_setuptools().get_requires_for_build_sdist(config_settings))


def prepare_metadata_for_build_wheel(metadata_directory: str, config_settings: dict | None = None) -> str:
    """setuptools' (PEP 517 hook)."""
    return str(_setuptools().prepare_metadata_for_build_wheel(metadata_directory, config_settings))


def prepare_metadata_for_build_editable(metadata_directory: str, config_settings: dict | None = None) -> str:
    """setuptools' (PEP 660 hook)."""
    return str(_setuptools().prepare_metadata_for_build_editable(metadata_directory, config_settings))


def build_sdist(sdist_directory: str, config_settings: dict | None = None) -> str:
    """setuptools' sdist (PEP 517 hook)."""
    return str(_setuptools().build_sdist(sdist_directory, config_settings))


def build_wheel(wheel_directory: str, config_settings: dict | None = None,
                metadata_directory: str | None = None) -> str:
    """setuptools' wheel, then :func:`build_kernels` (PEP 517 hook)."""
    name = str(_setuptools().build_wheel(wheel_directory, config_settings, metadata_directory))
    build_kernels()
    return name


def build_editable(wheel_directory: str, config_settings: dict | None = None,
                   metadata_directory: str | None = None) -> str:
    """setuptools' editable wheel, then :func:`build_kernels` (PEP 660 hook)."""
    name = str(_setuptools().build_editable(wheel_directory, config_settings, metadata_directory))
    build_kernels()
    return name
