"""Ahead-of-time compiled search kernels: the same numba source, built once into a CPython extension.

Why: the JIT path costs a process about 120 MB (importing numba and llvmlite, then LLVM's JIT engine
when the first cached kernel loads) and about 0.6 s of start-up, which dominate a command such as
``homenav plan --map home``. numba's ahead-of-time compiler (``numba.pycc``) turns the kernels of
:mod:`homenav.search.kernels` into an extension module that needs only numpy at run time.

How: :func:`load` imports the module built for this exact kernel source, numba, Python and CPU
from the cache directory (``HOMENAV_KERNEL_DIR``, default ``~/.cache/homenav/kernels``). If it is
missing, :func:`ensure` builds it once in a separate interpreter (``python -m
homenav.search.aot DIR``; 40-60 s, it needs numba and a C compiler; on a terminal a line on
standard error says so) into a temporary folder that
is renamed into place, so concurrent first uses are safe. ``HOMENAV_JIT=1`` skips all this and uses
numba's JIT; so does any failure to build or load (the search then runs as before, only the
start-up and memory costs differ). Both paths run the same source; the tests compare them.
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

MODULE = "homenav_search_kernels"

#: exported kernel -> numba signature (C-contiguous arrays, as the workspace passes them)
SIGNATURES = {
    "search_kernel": "UniTuple(i8, 9)(u1[::1], i8, i8, i8, i8, i8, i8)",
    "search_plain": "UniTuple(i8, 9)(u1[::1], i8, i8, i8, i8, i8, i8)",
    "batch_kernel": "i8(u1[::1], f8[::1], i8[:, ::1], i8[:, ::1], i8[:, ::1], f8[::1], i8[:, ::1])",
    "turning_points": "i8[:, ::1](i8[:, ::1])",
    "chain_kernel": "i8(u1[::1], i8[:, ::1])",
    "expand_chain": "i8(i8[:, ::1], i8[:, ::1])",
}


def _version(dist: str) -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(dist)
    except PackageNotFoundError:
        return "none"


def tag() -> str:
    """A key of everything the built module depends on: kernel source, numba, Python, machine."""
    here = Path(__file__).parent
    h = hashlib.sha256()
    for name in ("kernels.py", "layout.py", "aot.py"):
        h.update((here / name).read_bytes())
    h.update(f"{_version('numba')} {sys.version} {platform.machine()} {platform.processor()}".encode())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    root = os.environ.get("HOMENAV_KERNEL_DIR") or Path.home() / ".cache" / "homenav" / "kernels"
    return Path(root) / tag()


def _module_file(folder: Path) -> Path | None:
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        f = folder / f"{MODULE}{suffix}"
        if f.is_file():
            return f
    return None


def load():
    """The built module for this source, or None if there is none."""
    f = _module_file(cache_dir())
    if f is None:
        return None
    spec = importlib.util.spec_from_file_location(MODULE, f)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def ensure(timeout_s: float = 900.0):
    """The built module, building it first (in a separate interpreter) if needed; None on failure.

    Processes that start together wait on a lock file for the one build instead of each building.
    """
    try:
        mod = load()
        if mod is not None:
            return mod
        target = cache_dir()
        target.parent.mkdir(parents=True, exist_ok=True)
        with open(target.parent / f".{target.name}.lock", "w") as lock:
            try:
                import fcntl

                fcntl.flock(lock, fcntl.LOCK_EX)
            except ImportError:  # pragma: no cover - no POSIX locks: concurrent builds still end well
                pass
            mod = load()
            if mod is not None:
                return mod
            # a first use waits for the build: say so on a terminal (as the progress bars do)
            tty = sys.stderr is not None and sys.stderr.isatty()
            if tty:
                print("homenav: building the search kernels for this machine (once per version, "
                      "up to a minute) ...", file=sys.stderr, flush=True)
            proc = subprocess.run([sys.executable, "-m", "homenav.search.aot", str(target)],
                                  capture_output=True, text=True, timeout=timeout_s, check=False)
            if tty:
                print("homenav: kernels " + ("built" if proc.returncode == 0 else
                                             "not built: using numba's JIT instead"),
                      file=sys.stderr, flush=True)
            if proc.returncode != 0:
                return None
        return load()
    except (OSError, ImportError, subprocess.SubprocessError):
        return None


def build(target: Path) -> None:
    """Compile the kernels into ``target`` (a folder, renamed into place when complete)."""
    from numba.pycc import CC

    from homenav.search import kernels

    target = Path(target)
    tmp = Path(tempfile.mkdtemp(prefix=".build-", dir=target.parent))
    cc = CC(MODULE)
    cc.output_dir = str(tmp)
    cc.target_cpu = "host"
    cc.verbose = False
    for name, sig in SIGNATURES.items():
        cc.export(name, sig)(getattr(kernels, name).py_func)
    cc.compile()
    try:
        tmp.rename(target)
    except OSError:  # another process finished first: use its module
        import shutil

        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    build(Path(sys.argv[1]))
