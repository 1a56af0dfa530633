"""Ahead-of-time compiled search kernels: the same numba source, built once into a CPython extension.

Why: the JIT path costs a process about 120 MB (importing numba and llvmlite, then LLVM's JIT engine
when the first cached kernel loads) and about 0.6 s of start-up, which dominate a command such as
``homenav plan --map home``. numba's ahead-of-time compiler (``numba.pycc``) turns the kernels of
:mod:`homenav.search.kernels` into an extension module that needs only numpy at run time.

How: :func:`load` imports the module built for this exact kernel source, numba, numpy, Python
and CPU from the cache directory (``HOMENAV_KERNEL_DIR``, default ``~/.cache/homenav/kernels``).
``pip install`` builds it there (:mod:`homenav._build`, the project's build backend); if it is
missing, :func:`ensure` builds it once in a separate interpreter (this file run as a script,
``python .../aot.py DIR``; it needs numba, setuptools and a C compiler; on a terminal a line on
standard error says so) into a temporary folder that is renamed into place, so concurrent first
uses are safe. ``HOMENAV_JIT=1`` skips all this and uses numba's JIT; so does any failure to build
or load (the search then runs as before, only the start-up and memory costs differ). Both paths
run the same source; the tests compare them. ``python -m homenav.search.aot`` (no folder) builds
the module into the cache directory now if it is not there, and prints its path.

A build interpreter imports the kernels from this file's folder without running the packages'
``__init__`` modules (:func:`_bare_packages`): ``homenav.search`` imports the maps, hence scipy and
yaml, which pip's isolated build environment (setuptools, numba, numpy) does not have.

What the build costs, and why it is laid out so: nearly all of it is numba compiling the search
loop (:func:`homenav.search.kernels._search`, about 12 s on this project's 2-core reference
machine, three quarters of it numba copying the IR of the helpers it inlines), and the module
needs it twice: the generic ``search_kernel`` and ``search_plain`` (compiled with corner cutting and
tracing off). Exported as they stand, each is compiled twice, once as an export and once again as
what ``batch_kernel`` calls (numba types that call with an unsigned settings address and a literal
0, a signature of its own): four compilations, 52 s in all. :func:`build` instead compiles each of the two
once, through numba's JIT with the export's signature, disables further compilation of those two
dispatchers so that ``batch_kernel``'s calls resolve to the same compiled code (the unsigned
address converts to the signed one: the same bits, as user-space addresses are below 2^63), and
exports thin wrappers that call them, which numba links into the module. On two or more CPUs the
generic kernel compiles in a helper interpreter at the same time as the plain one (numba's compiler
is single-threaded), and reaches the build through numba's on-disk cache, kept in the build's own
temporary folder. On the reference machine: 18 s instead of 52 s on two idle cores, 29 s of CPU on
one.
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import os
import platform
import shutil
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

#: the two compilations of the search loop, each compiled once (see the module docstring); the
#: first is the one a helper interpreter compiles when there is a second CPU
SHARED = ("search_kernel", "search_plain")

_JIT_CACHE = ".jit-cache"  # numba's cache inside the build's temporary folder (removed when done)


def _version(dist: str) -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(dist)
    except PackageNotFoundError:
        return "none"


def tag() -> str:
    """A key of everything the built module depends on: kernel source, numba, numpy, Python, machine.

    Returns
    -------
    str
        16 hexadecimal digits (of a SHA-256).

    Examples
    --------
    >>> len(tag()), tag() == tag()
    (16, True)
    """
    here = Path(__file__).parent
    h = hashlib.sha256()
    for name in ("kernels.py", "layout.py", "aot.py"):
        h.update((here / name).read_bytes())
    # numpy too: pip's build environment may hold another numpy than the one the module loads into
    h.update(f"{_version('numba')} {_version('numpy')} {sys.version} {platform.machine()} "
             f"{platform.processor()}".encode())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    """The folder of the module built for this :func:`tag` (it may not exist yet).

    Returns
    -------
    pathlib.Path
        ``$HOMENAV_KERNEL_DIR/<tag>``, by default ``~/.cache/homenav/kernels/<tag>``.

    Examples
    --------
    >>> cache_dir().name == tag()
    True
    """
    root = os.environ.get("HOMENAV_KERNEL_DIR") or Path.home() / ".cache" / "homenav" / "kernels"
    return Path(root) / tag()


def _module_file(folder: Path) -> Path | None:
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        f = folder / f"{MODULE}{suffix}"
        if f.is_file():
            return f
    return None


def load():
    """The built module for this source, or None if there is none (nothing is built here).

    Returns
    -------
    module or None
        The extension module (:data:`MODULE`), whose functions are those of :data:`SIGNATURES`.

    Examples
    --------
    >>> mod = load()
    >>> mod is None or set(SIGNATURES) <= set(dir(mod))
    True
    """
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

    Parameters
    ----------
    timeout_s : float
        Longest wait for a build, in seconds.

    Returns
    -------
    module or None
        As :func:`load`; None if the module can be neither loaded nor built (no numba, setuptools
        or C compiler, an unusable cache folder): the caller then runs numba's JIT.

    Examples
    --------
    >>> mod = ensure()   # doctest: +SKIP
    >>> mod is None or mod.__name__ == MODULE   # doctest: +SKIP
    True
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
                      "about 20 s) ...", file=sys.stderr, flush=True)
            proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), str(target)],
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


def _cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _compile_shared(name: str) -> None:
    """Compile ``kernels.<name>`` through numba's JIT with its export's signature (cached on disk)."""
    from homenav.search import kernels

    getattr(kernels, name).compile(SIGNATURES[name])


def _wrapper(dispatcher):
    """A function calling ``dispatcher`` with the export's arguments: exported, it adds no compile
    of the search loop, only a call into the one compiled already (numba links it in)."""

    def call(mem, cfg_addr, trace_addr, sr, sc, gr, gc):
        return dispatcher(mem, cfg_addr, trace_addr, sr, sc, gr, gc)

    return call


def build(target: Path, jobs: int | None = None) -> None:
    """Compile the kernels into ``target`` (a folder, renamed into place when complete).

    Run it in a fresh interpreter (``python .../aot.py DIR``, as :func:`ensure` does):
    the two search compilations meet through numba's cache, whose folder is chosen before numba
    is imported. In a process that has imported numba already, or with ``jobs=1``, everything is
    compiled here, one after the other (the same module, about 12 s slower).

    Parameters
    ----------
    target : pathlib.Path
        The folder to create, holding only the module (its parent must exist).
    jobs : int, optional
        Interpreters compiling at once, 1 or 2 (default: 2 if this process may run on two CPUs).

    Raises
    ------
    Exception
        Whatever numba or the C compiler raise; the temporary folder is removed first.

    Examples
    --------
    >>> build(Path(tempfile.mkdtemp()) / "module")   # doctest: +SKIP
    """
    target = Path(target)
    tmp = Path(tempfile.mkdtemp(prefix=".build-", dir=target.parent))
    try:
        jit_cache = tmp / _JIT_CACHE
        jobs = min(2, _cpus()) if jobs is None else jobs
        helper = None
        fresh = "numba" not in sys.modules
        if fresh:  # numba reads its cache folder when imported
            os.environ["NUMBA_CACHE_DIR"] = str(jit_cache)
        if jobs > 1 and fresh:
            helper = subprocess.Popen([sys.executable, str(Path(__file__).resolve()), "--compile", SHARED[0]],
                                      stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL)
        from numba.pycc import CC

        from homenav.search import kernels

        for name in reversed(SHARED):  # the helper's first: this process takes the other meanwhile
            if helper is not None and name == SHARED[0]:
                helper.wait()  # on failure the next line compiles it here (numba's cache misses)
            _compile_shared(name)
            getattr(kernels, name).disable_compile()
        cc = CC(MODULE)
        cc.output_dir = str(tmp)
        cc.target_cpu = "host"
        cc.verbose = False
        for name, sig in SIGNATURES.items():
            fn = _wrapper(getattr(kernels, name)) if name in SHARED else getattr(kernels, name).py_func
            cc.export(name, sig)(fn)
        cc.compile()
        shutil.rmtree(jit_cache, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    try:
        tmp.rename(target)
    except OSError:  # another process finished first: use its module
        shutil.rmtree(tmp, ignore_errors=True)


def _bare_packages() -> None:
    """Let ``homenav.search.kernels`` be imported from this file's folder without running the
    ``__init__`` of ``homenav`` or ``homenav.search`` (packages already imported stay as they are)."""
    import types

    search = Path(__file__).resolve().parent
    for name, folder in (("homenav", search.parent), ("homenav.search", search)):
        if name not in sys.modules:
            pkg = types.ModuleType(name)
            pkg.__path__ = [str(folder)]
            sys.modules[name] = pkg


def _main(argv: list[str]) -> int:
    """``DIR``: build into DIR; ``--jobs N DIR``: with N interpreters; ``--compile NAME``: the
    helper of :func:`build`; nothing: :func:`ensure`, printing the module's path."""
    if argv[:1] == ["--compile"]:
        _compile_shared(argv[1])
        return 0
    jobs = None
    if argv[:1] == ["--jobs"]:
        jobs, argv = int(argv[1]), argv[2:]
    if argv:
        build(Path(argv[0]), jobs)
        return 0
    mod = ensure()
    if mod is None:
        print("homenav: the search kernels could not be built here (numba's JIT will run them)",
              file=sys.stderr)
        return 1
    print(mod.__file__)
    return 0


if __name__ == "__main__":
    # run as a script, this folder heads sys.path: its modules are not top-level ones
    _here = str(Path(__file__).resolve().parent)
    sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _here]
    _bare_packages()
    sys.exit(_main(sys.argv[1:]))
