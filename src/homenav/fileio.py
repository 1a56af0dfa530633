"""File input and output with homenav's guarantees: bounded reads, atomic writes, one writer per folder.

* **Reading** (:func:`read_input`, :func:`check_input_file`): a path that is missing, a folder, a
  FIFO or a device, unreadable, or has a name the OS refuses, gives a
  :class:`~homenav.errors.MapFormatError` naming it; a file larger than its limit is refused
  before it is read whole. A FIFO is never opened for reading (that would wait for a writer).
* **Writing one file** (:func:`atomic_open`, :func:`atomic_write_text`, :func:`atomic_write_bytes`,
  :func:`atomic_save`): the data goes to a temporary file beside the target (named with
  :data:`TEMP_PREFIX`), is flushed to disk (``fsync``), renamed onto the target, and the folder is
  synced, so after a crash the target holds either the old or the new content, never a mix.
  Any OS failure is an :class:`~homenav.errors.OutputError` naming the file.
* **Writing a folder** (:class:`OutputFolder`): checked and locked before the work starts,
  written into a staging folder, moved into place at the end. :class:`FolderLock` is the OS lock
  (``flock`` on the folder itself) that admits one writer per folder; the OS releases it when the
  process ends in any way, so a killed run never blocks the next one. Temporary files a killed
  writer left behind (:data:`TEMP_PREFIX`) are removed by the next writer holding the lock.
"""

from __future__ import annotations

import errno
import fnmatch
import os
import shutil
import stat
import tempfile
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from homenav.errors import MapFormatError, OutputError, OutputExistsError, OutputInUseError, os_reason

#: Every temporary name homenav writes starts with this; such entries are never results.
TEMP_PREFIX = ".homenav-tmp-"

PathLike = str | os.PathLike


# ------------------------------------------------------------------------------------------ reading
def check_input_file(path: PathLike, what: str = "file") -> Path:
    """``path`` as a :class:`~pathlib.Path` if it names a regular file, else a MapFormatError.

    >>> check_input_file("/nonexistent/x.map")
    Traceback (most recent call last):
    ...
    homenav.errors.MapFormatError: /nonexistent/x.map: file not found
    """
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise MapFormatError(p, f"{what} not found" if what != "file" else "file not found") from None
    except OSError as e:
        raise MapFormatError(p, f"cannot read: {os_reason(e)}") from None
    except ValueError:  # os.stat refuses a NUL byte in a path
        raise MapFormatError(repr(str(p)), "not a valid path (it holds a NUL byte)") from None
    if stat.S_ISDIR(st.st_mode):
        raise MapFormatError(p, f"is a folder, not a {what}" if what != "file" else "is a folder, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise MapFormatError(p, "not a regular file")
    return p


def read_input(path: PathLike, limit: int, env: str, what: str = "file") -> bytes:
    """The bytes of the regular file ``path``, refusing one larger than ``limit`` bytes.

    ``env`` names the environment variable that raises the limit (said in the error).

    >>> import tempfile, os
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = os.path.join(d, "a.txt")
    ...     _ = open(p, "w").write("hello")
    ...     read_input(p, 10, "HOMENAV_MAX_TEXT_BYTES")
    b'hello'
    """
    p = check_input_file(path, what)
    try:
        # O_NONBLOCK: if the file was swapped for a FIFO since the check, open does not wait
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as e:
        raise MapFormatError(p, f"cannot read: {os_reason(e)}") from None
    try:
        with os.fdopen(fd, "rb") as fh:
            if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
                raise MapFormatError(p, "not a regular file")
            data = fh.read(limit + 1)
    except OSError as e:
        raise MapFormatError(p, f"cannot read: {os_reason(e)}") from None
    if len(data) > limit:
        raise MapFormatError(p, f"larger than the limit of {limit} bytes (set {env} to raise it)")
    return data


# ------------------------------------------------------------------------------------ one file, atomic
def _umask_mode() -> int:
    """The mode ``open()`` would give a new file (mkstemp's 0600 is too strict for outputs)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def fsync_folder(folder: PathLike) -> None:
    """Flush a folder's entries (a rename in it) to disk; a no-op where folders cannot be opened."""
    try:
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass  # some file systems refuse fsync on a folder; the rename itself is still atomic
    finally:
        os.close(fd)


def _fsync_path(path: PathLike) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _make_parent(path: Path) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise OutputError(f"cannot write {path}: a part of its folder path is a file") from None
    except OSError as e:
        raise OutputError(f"cannot write {path}: {os_reason(e)}") from None


@contextmanager
def _temporary_beside(path: PathLike, suffix: str) -> Iterator[str]:
    """A temporary file name in ``path``'s folder; synced and renamed onto ``path`` if the block
    succeeds, removed if it raises. OS failures become :class:`OutputError`."""
    path = Path(path)
    _make_parent(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f"{TEMP_PREFIX}{path.name[:80]}.", suffix=suffix, dir=path.parent)
    except OSError as e:
        raise OutputError(f"cannot write {path}: {os_reason(e)}") from None
    os.close(fd)
    try:
        try:
            yield tmp
            _fsync_path(tmp)
            os.chmod(tmp, _umask_mode())
            os.replace(tmp, path)
        except IsADirectoryError:
            raise OutputError(f"cannot write {path}: it is a folder") from None
        except OSError as e:
            raise OutputError(f"cannot write {path}: {os_reason(e)}") from None
        fsync_folder(path.parent)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


@contextmanager
def atomic_open(path: PathLike, mode: str = "w", **kwargs: Any) -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path``; on success sync it and rename it onto ``path``.

    >>> import tempfile, os
    >>> with tempfile.TemporaryDirectory() as d:
    ...     with atomic_open(os.path.join(d, "a.txt")) as fh:
    ...         _ = fh.write("hi")
    ...     sorted(os.listdir(d))
    ['a.txt']
    """
    with _temporary_beside(path, ".tmp") as tmp, open(tmp, mode, **kwargs) as fh:
        yield fh


def atomic_write_text(path: PathLike, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically (see :func:`atomic_open`)."""
    with atomic_open(path, "w", encoding="utf-8") as fh:
        fh.write(text)


def atomic_write_bytes(path: PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_open`)."""
    with atomic_open(path, "wb") as fh:
        fh.write(data)


def atomic_save(path: PathLike, writer: Callable[[str], object]) -> None:
    """Call ``writer(tmp_path)`` (e.g. ``fig.savefig``), then sync and rename tmp onto ``path``.

    The temporary name keeps ``path``'s suffix so that writers choosing a format by suffix work.
    """
    with _temporary_beside(path, Path(path).suffix) as tmp:
        writer(tmp)


def atomic_write_files(files: Iterable[tuple[PathLike, bytes]]) -> None:
    """Write several files so that either all of them change or none: every file goes to a
    temporary name first; only when all are on disk are they renamed, in the given order. If a
    rename fails, the files already renamed are removed again (their old content is gone: the
    set stays consistent by being absent rather than mixed)."""
    items = [(Path(p), data) for p, data in files]
    temps: list[tuple[str, Path]] = []
    done: list[Path] = []
    try:
        for target, data in items:
            _make_parent(target)
            try:
                fd, tmp = tempfile.mkstemp(prefix=f"{TEMP_PREFIX}{target.name[:80]}.", suffix=".tmp",
                                           dir=target.parent)
                temps.append((tmp, target))
                with os.fdopen(fd, "wb") as fh:
                    fh.write(data)
                    fh.flush()
                    os.fsync(fh.fileno())
                os.chmod(tmp, _umask_mode())
            except OSError as e:
                raise OutputError(f"cannot write {target}: {os_reason(e)}") from None
        for tmp, target in temps:
            try:
                os.replace(tmp, target)
            except OSError as e:
                for renamed in done:
                    renamed.unlink(missing_ok=True)
                raise OutputError(f"cannot write {target}: {os_reason(e)}") from None
            done.append(target)
        for folder in {t.parent for _, t in temps}:
            fsync_folder(folder)
    finally:
        for tmp, _ in temps:
            if os.path.lexists(tmp):
                os.unlink(tmp)


# ------------------------------------------------------------------------------------- folder lock
try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: no flock; one writer per folder is not enforced
    fcntl = None  # type: ignore[assignment]

#: realpath of a locked folder -> [fd, reentry count] (the lock is per process, reentrant in it)
_HELD: dict[str, list[int]] = {}


def _close_held_in_child() -> None:
    # A forked worker must not keep its parent's folder locks alive after the parent is gone:
    # flock belongs to the open file, which the child shares until it closes its copy.
    for fd, _ in _HELD.values():
        try:
            os.close(fd)
        except OSError:
            pass
    _HELD.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_close_held_in_child)


class FolderLock:
    """An exclusive OS lock on a folder: one homenav process writes it at a time.

    Reentrant within a process: every :meth:`acquire` of the folder (through any FolderLock
    object) nests, and the lock is dropped when as many :meth:`release` calls follow. A folder
    held by another process raises :class:`~homenav.errors.OutputInUseError` at once (no waiting).
    The lock lives on the folder itself (no lock file is left behind) and ends with the process.

    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d, FolderLock(d):
    ...     FolderLock(d).held()
    True
    """

    def __init__(self, folder: PathLike, what: str = "output folder"):
        self.folder = Path(folder)
        self.what = what
        self._key = os.path.realpath(self.folder)

    def held(self) -> bool:
        """True if this process holds the folder's lock."""
        return self._key in _HELD

    def acquire(self) -> FolderLock:
        entry = _HELD.get(self._key)
        if entry is not None:
            entry[1] += 1
            return self
        try:
            flags = os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_CLOEXEC", 0)
            fd = os.open(self.folder, flags)
        except OSError as e:
            raise OutputError(f"cannot open {self.what} {self.folder}: {os_reason(e)}") from None
        if fcntl is not None:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as e:
                os.close(fd)
                if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                    raise OutputInUseError(
                        f"{self.what} {self.folder} is being written by another homenav run; "
                        "wait for it to finish or use another folder"
                    ) from None
                raise OutputError(f"cannot lock {self.what} {self.folder}: {os_reason(e)}") from None
        _HELD[self._key] = [fd, 1]
        return self

    def release(self) -> None:
        """Undo one :meth:`acquire` of this folder by this process (a no-op if it holds none)."""
        entry = _HELD.get(self._key)
        if entry is None:
            return
        entry[1] -= 1
        if entry[1] == 0:
            del _HELD[self._key]
            os.close(entry[0])  # closing the last descriptor releases the flock

    def __enter__(self) -> FolderLock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()


def remove_stale_temps(folder: PathLike) -> list[str]:
    """Remove the temporary entries (:data:`TEMP_PREFIX`) a killed writer left in ``folder``.

    Call only while holding the folder's :class:`FolderLock`: then no live writer owns them.
    Returns the names removed.
    """
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        if not entry.name.startswith(TEMP_PREFIX):
            continue
        try:
            if entry.is_dir(follow_symlinks=False):
                shutil.rmtree(entry.path)
            else:
                os.unlink(entry.path)
            removed.append(entry.name)
        except OSError:
            pass
    return removed


def check_output_file(path: PathLike, what: str = "output file") -> Path:
    """Make sure ``path`` can be written later, before the work that produces it starts.

    Creates its folder (with parents) if missing, refuses a folder in its place or a name the
    file system cannot hold, and proves the folder writable by creating and removing a temporary
    file in it. Returns ``path`` as a Path.

    Raises
    ------
    OutputError
        Naming the path and the reason.

    >>> check_output_file("/proc/no/such/x.png")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    homenav.errors.OutputError: cannot write output file /proc/no/such/x.png: ...
    """
    p = Path(path)
    if not p.name:
        raise OutputError(f"{what} {p} names no file")
    try:
        if p.is_dir():
            raise OutputError(f"cannot write {what} {p}: it is a folder")
        p.parent.mkdir(parents=True, exist_ok=True)
        try:
            name_max = os.pathconf(p.parent, "PC_NAME_MAX")
        except (OSError, ValueError, AttributeError):
            name_max = 255
        if len(os.fsencode(p.name)) > name_max:
            raise OutputError(f"cannot write {what} {p}: its name is longer than {name_max} bytes")
        fd, probe = tempfile.mkstemp(prefix=TEMP_PREFIX, dir=p.parent)
        os.close(fd)
        os.unlink(probe)
    except (FileExistsError, NotADirectoryError):
        raise OutputError(f"cannot write {what} {p}: a part of its folder path is a file") from None
    except OSError as e:
        if isinstance(e, OutputError):
            raise
        raise OutputError(f"cannot write {what} {p}: {os_reason(e)}") from None
    return p


def _is_temp(name: str) -> bool:
    return name.startswith(TEMP_PREFIX)


def prepare_folder(folder: PathLike, what: str = "output folder") -> Path:
    """Create ``folder`` (and its parents), or an :class:`OutputError` saying why it cannot be."""
    p = Path(folder)
    if p.exists() and not p.is_dir():
        raise OutputError(f"{what} {p} exists and is not a folder")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise OutputError(f"cannot create {what} {p}: a part of its path is a file") from None
    except OSError as e:
        raise OutputError(f"cannot create {what} {p}: {os_reason(e)}") from None
    return p


class OutputFolder:
    """The output folder of one run: checked and locked before the work, written all at the end.

    On :meth:`open` (or entering the ``with`` block) the folder is created, locked
    (:class:`FolderLock`), cleared of temporary entries a killed run left, refused if it holds other
    files and ``force`` is not set, and a staging folder is made in it (which also proves it is
    writable). Files are written to :meth:`stage` paths; :meth:`commit` moves them into place and,
    with ``force``, first removes the files of a previous run: entries whose names match one of
    ``owned`` (fnmatch patterns of the names this kind of run writes). Other files are never
    touched. Leaving the block without :meth:`commit` (an error, Ctrl-C) removes the staging folder
    and leaves the folder as it was.

    >>> import tempfile, os
    >>> with tempfile.TemporaryDirectory() as d:
    ...     with OutputFolder(os.path.join(d, "out"), owned=("*.txt",)) as out:
    ...         _ = out.stage("a.txt").write_text("x")
    ...         [p.name for p in out.commit()]
    ...     sorted(os.listdir(os.path.join(d, "out")))
    ['a.txt']
    ['a.txt']
    """

    def __init__(self, folder: PathLike, force: bool = False, owned: Iterable[str] = (),
                 what: str = "output folder"):
        self.path = Path(folder)
        self.force = bool(force)
        self.owned = tuple(owned)
        self.what = what
        self._lock = FolderLock(self.path, what)
        self._staging: Path | None = None

    def open(self) -> OutputFolder:
        prepare_folder(self.path, self.what)
        self._lock.acquire()
        try:
            remove_stale_temps(self.path)
            others = sorted(n for n in os.listdir(self.path) if not _is_temp(n))
            if others and not self.force:
                raise OutputExistsError(
                    f"{self.what} {self.path} is not empty ({len(others)} entries, e.g. {others[0]!r}); "
                    "use --force to replace a previous run's files in it"
                )
            try:
                self._staging = Path(tempfile.mkdtemp(prefix=f"{TEMP_PREFIX}run.", dir=self.path))
            except OSError as e:
                raise OutputError(f"cannot write into {self.what} {self.path}: {os_reason(e)}") from None
        except BaseException:
            self._lock.release()
            raise
        return self

    def stage(self, name: str) -> Path:
        """Where to write the output file ``name`` (a plain file name) before :meth:`commit`."""
        if self._staging is None:
            raise RuntimeError("OutputFolder.stage before open")
        if Path(name).name != name or not name or _is_temp(name):
            raise ValueError(f"output name must be a plain file name, got {name!r}")
        return self._staging / name

    def commit(self) -> list[Path]:
        """Move every staged file into the folder (replacing the previous run's with ``force``)."""
        if self._staging is None:
            raise RuntimeError("OutputFolder.commit before open")
        new = sorted(os.listdir(self._staging))
        try:
            if self.force:
                for name in os.listdir(self.path):
                    target = self.path / name
                    if _is_temp(name) or not any(fnmatch.fnmatchcase(name, pat) for pat in self.owned):
                        continue
                    if target.is_dir() and not target.is_symlink():
                        # an owned folder (a bag) is replaced whole: os.replace cannot overwrite
                        # a non-empty one
                        shutil.rmtree(target)
                    elif name not in new and target.is_file():
                        target.unlink()
            for name in new:
                src = self._staging / name
                if src.is_file():
                    _fsync_path(src)
                os.replace(src, self.path / name)
        except OSError as e:
            raise OutputError(f"cannot write into {self.what} {self.path}: {os_reason(e)}") from None
        fsync_folder(self.path)
        self._discard_staging()
        return [self.path / n for n in new]

    @contextmanager
    def reporting(self) -> Iterator[None]:
        """Within the block, an :class:`OutputError` names the file's final place, not its staging one."""
        try:
            yield
        except OutputError as e:
            if self._staging is None:
                raise
            raise OutputError(str(e).replace(str(self._staging), str(self.path))) from None

    def _discard_staging(self) -> None:
        if self._staging is not None:
            shutil.rmtree(self._staging, ignore_errors=True)
            self._staging = None

    def close(self) -> None:
        self._discard_staging()
        self._lock.release()

    def __enter__(self) -> OutputFolder:
        return self.open()

    def __exit__(self, *exc: object) -> None:
        self.close()
