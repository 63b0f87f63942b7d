"""Where commands write: every output checked before any work, nothing replaced unless asked, no
file ever half-written, never two writers on one file.

Every command that writes files goes through this module (``sqfilm run``, ``probe``,
``equilibrium --png``, ``export``, ``plot``, ``report``, ``sweep``), and so should new ones. Three
tools:

:class:`OutputPlan`
    The files (and directories) one command will write and the files it reads, checked together
    before any work is done::

        plan = OutputPlan(force=args.force)
        plan.input(args.config, "--config")             # an output may not be an input
        out = plan.file(args.out, "--out", in_place=True)
        figure = plan.file(out.with_suffix(".png"), "--out", what="its figure")

    A command that writes many files (every snapshot, every frame of a movie) adds each of them
    to the plan before it writes the first; an option that names a directory is added with
    :meth:`OutputPlan.directory`, the files in it with :meth:`OutputPlan.file` as usual.

    Each check fails with an :class:`OutputError`: one line naming the option and the path. A
    file is refused when it exists (unless ``force``), when it is a directory, a device such as
    ``/dev/null`` or any other non-regular file (even with ``force``), when its directory is
    missing, not a directory or not writable, when a name is longer than the file system allows,
    when two outputs of the command are the same file, or an output is one of its inputs. With
    ``force`` an existing file that another process is writing (holds a lock on) is refused all
    the same.

:func:`atomic_output`
    A file written under a temporary name in its directory and renamed into place when it is
    complete::

        with atomic_output(figure, overwrite=plan.force) as tmp:
            fig.savefig(tmp, format="png")

    A reader never sees half a file and a kill leaves the old file (or none). Unless
    ``overwrite``, an existing file is never replaced: the rename itself refuses (a hard link,
    which fails atomically if the name exists), so a file created by someone else after the
    checks survives too.

:class:`FileLock`
    An exclusive ``flock`` on a file written in place over a long time (a run file): its writer
    holds it from before the first byte is written until it closes the file. A second writer
    fails at once, without touching the file. The kernel drops the lock when the process dies, so
    a file left by a killed run never blocks the next one.

The errors of the checks are :class:`OutputError` (a ``ValueError``: the command line reports
it as bad input, exit code 2).
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
import signal
import stat
import threading
import time
from pathlib import Path
from typing import Iterator, List, Optional, Tuple, Union

try:  # POSIX; elsewhere files are still never replaced, but two writers are not kept apart
    import fcntl
except ImportError:  # pragma: no cover - not on Linux
    fcntl = None  # type: ignore[assignment]

__all__ = ["OutputError", "OutputPlan", "FileLock", "atomic_output", "publish", "temporary_name",
           "check_output_file", "check_output_directory", "remove_stale_temporaries", "sigint_deferred",
           "TEMPORARY_SUFFIX"]

PathLike = Union[str, "os.PathLike[str]"]

#: Temporary files are hidden siblings of their target: ``.<name>.<pid>-<token>.part``.
TEMPORARY_SUFFIX = ".part"
# How much of the target's name the temporary name keeps (the rest keeps it within NAME_MAX).
_TEMPORARY_STEM = 100


class OutputError(ValueError):
    """An output that cannot be written as asked (one line, naming the option and the path)."""


# ---------------------------------------------------------------------- names and paths
def _as_path(value: object, option: str) -> Path:
    if isinstance(value, bytes) or not isinstance(value, (str, os.PathLike)):
        raise OutputError(f"{option} must be a file name, got {value!r}")
    text = os.fspath(value)
    if not isinstance(text, str) or not text:
        raise OutputError(f"{option} must be a file name, got {value!r}")
    if "\0" in text:
        raise OutputError(f"{option} {text!r}: a file name cannot contain a NUL character")
    return Path(text)


def _name_max(directory: Path) -> int:
    try:
        return int(os.pathconf(directory, "PC_NAME_MAX"))
    except (OSError, ValueError, AttributeError):
        return 255


def _path_max(directory: Path) -> int:
    try:
        return int(os.pathconf(directory, "PC_PATH_MAX"))
    except (OSError, ValueError, AttributeError):
        return 4096


def _existing_ancestor(path: Path) -> Path:
    """The nearest ancestor of ``path`` (absolute) that exists (``/`` at worst)."""
    for parent in path.parents:
        if os.path.lexists(parent):
            return parent
    return Path(path.anchor or "/")


def _check_names(path: Path, label: str) -> None:
    """Every component within NAME_MAX, the whole within PATH_MAX (of the file system it lands on)."""
    absolute = Path(os.path.abspath(path))
    where = _existing_ancestor(absolute)
    limit = _name_max(where if where.is_dir() else where.parent)
    for part in absolute.parts[1:]:
        size = len(os.fsencode(part))
        if size > limit:
            shown = part if len(part) <= 40 else part[:20] + "..." + part[-12:]
            raise OutputError(f"{label}: the name {shown!r} is {size} bytes long, more than the {limit} "
                              f"this file system allows")
    total = len(os.fsencode(str(absolute)))
    path_max = _path_max(where if where.is_dir() else where.parent)
    if total >= path_max:
        raise OutputError(f"{label}: the path is {total} bytes long, more than the {path_max - 1} allowed")


def _check_directory_of(path: Path, label: str) -> None:
    """The directory that will hold ``path`` exists, is a directory and is writable."""
    parent = Path(os.path.abspath(path)).parent
    ancestor = _existing_ancestor(Path(os.path.abspath(path)))
    if ancestor != parent:
        # a component is missing, or an existing component is a file (notes.txt/x.h5)
        if os.path.lexists(ancestor) and not ancestor.is_dir():
            raise OutputError(f"{label}: {ancestor} is not a directory")
        missing = parent
        while missing.parent != ancestor:
            missing = missing.parent
        raise OutputError(f"{label}: the directory {missing} does not exist")
    if not parent.is_dir():
        raise OutputError(f"{label}: {parent} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{label}: the directory {parent} is not writable")


def _existing_kind(path: Path) -> Optional[str]:
    """None if nothing is at ``path``; else 'file', 'directory', 'dangling link' or 'special'."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return "dangling link" if os.path.islink(path) else None
    except NotADirectoryError:
        return None  # reported by _check_directory_of
    if stat.S_ISREG(st.st_mode):
        return "file"
    if stat.S_ISDIR(st.st_mode):
        return "directory"
    return "special"


def _special_text(path: Path) -> str:
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return "not a regular file"
    for test, name in ((stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISFIFO, "a named pipe"), (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return f"{name}, not a regular file"
    return "not a regular file"


def _identity(path: Path) -> str:
    """The file a path names, for comparing outputs and inputs (symbolic links resolved)."""
    return os.path.normcase(os.path.realpath(path))


def check_output_file(path: PathLike, option: str = "out", force: bool = False, what: Optional[str] = None,
                      in_place: bool = False, planned_directories: Tuple[str, ...] = ()) -> Path:
    """Check one output file (see :class:`OutputPlan`); returns it as a Path. ``what`` names a file
    the command derives from ``option`` (``"its figure"``); ``planned_directories`` are directories
    the command will create (a file in one of them needs no existing parent). ``in_place`` marks a
    file written in place over a long time (a run file); every existing file is checked for a
    writer anyway, so it changes nothing in the checks.

    Parameters
    ----------
    path : str or Path
        The file.
    option : str, optional
        The option that names it (for messages).
    force : bool, optional
        An existing regular file may be replaced.
    what : str, optional
        What the file is, when derived from ``option``.
    in_place : bool, optional
        The file is written in place over a long time (a run file).
    planned_directories : tuple of str, optional
        Directories the command will create.

    Returns
    -------
    Path
        The path.
    """
    path = _as_path(path, option)
    label = f"{option} {path}" if what is None else f"{path} ({what}, from {option})"
    _check_names(path, label)
    if _identity(path.parent) not in planned_directories:
        _check_directory_of(path, label)
    kind = _existing_kind(path)
    if kind == "directory":
        raise OutputError(f"{label} is a directory, not a file")
    if kind == "special":
        raise OutputError(f"{label} is {_special_text(path)}")
    if kind == "dangling link":
        raise OutputError(f"{label} is a symbolic link to a missing file")
    if kind == "file":
        if not force:
            raise OutputError(f"{label} already exists (--force replaces it)")
        holder = FileLock.holder_text(path)  # not even --force replaces a file another process writes
        if holder is not None:
            raise OutputError(f"{label} is being written by another process{holder}; it was not touched")
    return path


def check_output_directory(path: PathLike, option: str = "out", what: Optional[str] = None) -> Path:
    """Check a directory a command writes into: an existing writable directory, or a name whose
    nearest existing ancestor is a writable directory (the command creates it and its parents).

    Parameters
    ----------
    path : str or Path
        The directory.
    option : str, optional
        The option that names it.
    what : str, optional
        What the directory is, when derived from ``option``.

    Returns
    -------
    Path
        The path.
    """
    path = _as_path(path, option)
    label = f"{option} {path}" if what is None else f"{path} ({what}, from {option})"
    _check_names(path, label)
    kind = _existing_kind(path)
    if kind == "directory":
        if not os.access(path, os.W_OK | os.X_OK):
            raise OutputError(f"{label}: the directory is not writable")
        return path
    if kind == "file":
        raise OutputError(f"{option} must be a directory, got the file {path}" if what is None else
                          f"{label} must be a directory, got a file")
    if kind == "special":
        raise OutputError(f"{label} is {_special_text(path)}, not a directory")
    if kind == "dangling link":
        raise OutputError(f"{label} is a symbolic link to a missing directory")
    _check_creatable_directory(path, label)
    return path


def _check_creatable_directory(path: Path, label: str) -> None:
    """A missing directory can be made with its missing parents (as ``mkdir -p``): the nearest
    existing ancestor is a writable directory. Creating directories destroys nothing, so a study
    directory (``--out study/shape``) need not exist beforehand, unlike the directory of a file."""
    ancestor = _existing_ancestor(Path(os.path.abspath(path)))
    if not ancestor.is_dir():
        raise OutputError(f"{label}: {ancestor} is not a directory")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise OutputError(f"{label}: the directory {ancestor} is not writable")


class OutputPlan:
    """The outputs and inputs of one command, checked as they are added (see the module docstring).

    ``force``: existing regular files may be replaced (the command line's ``--force``).

    Parameters
    ----------
    force : bool, optional
        Existing regular files may be replaced.
    """

    def __init__(self, force: bool = False):
        self.force = bool(force)
        self._taken: dict = {}  # identity -> label
        self._directories: List[str] = []
        self.files: List[Path] = []
        self.directories: List[Path] = []

    def _claim(self, path: Path, label: str) -> None:
        keys = [_identity(path)]
        try:  # the same file under another name (a hard link) too
            st = os.stat(path)
            keys.append((st.st_dev, st.st_ino))
        except OSError:
            pass
        for key in keys:
            if key in self._taken:
                other = self._taken[key]
                raise OutputError(f"{label} and {other} are the same file: one command's files must differ")
        for key in keys:
            self._taken[key] = label

    def input(self, path: Optional[PathLike], option: str) -> Optional[Path]:
        """A file the command reads (no output may be it); None is ignored.

        Parameters
        ----------
        path : str or Path or None
            The file read.
        option : str
            The option that names it.

        Returns
        -------
        Path or None
            The path.
        """
        if path is None:
            return None
        path = _as_path(path, option)
        self._claim(path, f"the {option} file {path}")
        return path

    def file(self, path: PathLike, option: str, what: Optional[str] = None, in_place: bool = False) -> Path:
        """An output file, checked now; returns it as a Path.

        Parameters
        ----------
        path : str or Path
            The file to write.
        option : str
            The option that names it.
        what : str, optional
            What the file is, when the command derives it from ``option``.
        in_place : bool, optional
            The file is written in place over a long time (a run file): one another process writes is
            refused, ``force`` or not.

        Returns
        -------
        Path
            The path.
        """
        path = check_output_file(path, option, force=self.force, what=what, in_place=in_place,
                                 planned_directories=tuple(self._directories))
        self._claim(path, f"{option} {path}" if what is None else f"{path} ({what}, from {option})")
        self.files.append(path)
        return path

    def directory(self, path: PathLike, option: str, what: Optional[str] = None) -> Path:
        """A directory the command writes into (created if missing), checked now.

        Parameters
        ----------
        path : str or Path
            The directory.
        option : str
            The option that names it.
        what : str, optional
            What the directory is, when the command derives it from ``option``.

        Returns
        -------
        Path
            The path.
        """
        path = check_output_directory(path, option, what=what)
        self._directories.append(_identity(path))
        self.directories.append(path)
        return path


# ---------------------------------------------------------------------- atomic files
@contextlib.contextmanager
def sigint_deferred():
    """Hold back Ctrl-C (SIGINT) until the block is done, then raise it: the writes of one step (or
    the swap of a file for its new version) are not torn apart by an interrupt. Only the main
    thread can handle signals; elsewhere (a Dask worker thread) this does nothing. Blocks nest."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: caught.append(signum))
    try:
        yield
    finally:
        # None: a handler installed outside Python, which cannot be put back; the default instead
        signal.signal(signal.SIGINT, previous if previous is not None else signal.default_int_handler)
    if caught and previous is not signal.SIG_IGN:
        if callable(previous):
            previous(signal.SIGINT, None)
        else:  # SIG_DFL or a handler installed outside Python: Python's meaning of Ctrl-C
            raise KeyboardInterrupt


def temporary_name(path: PathLike) -> Path:
    """A fresh hidden name in the directory of ``path`` for writing it: ``.<name>.<pid>-<token>.part``
    (short whatever the length of ``path``'s name).

    Parameters
    ----------
    path : str or Path
        The file to be written.

    Returns
    -------
    Path
        The temporary name.
    """
    path = Path(path)
    stem = path.name[:_TEMPORARY_STEM]
    return path.with_name(f".{stem}.{os.getpid()}-{secrets.token_hex(4)}{TEMPORARY_SUFFIX}")


def remove_stale_temporaries(path: PathLike) -> List[Path]:
    """Delete the temporary files of ``path`` left by processes that died while writing it (a
    temporary name carries its writer's pid); returns those removed. Safe at any time: a live
    writer's temporary is never touched.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    list of Path
        The files removed.
    """
    path = Path(path)
    removed = []
    prefix = f".{path.name[:_TEMPORARY_STEM]}."
    try:
        entries = list(os.scandir(path.parent if str(path.parent) else "."))
    except OSError:
        return removed
    for entry in entries:
        name = entry.name
        if not (name.startswith(prefix) and name.endswith(TEMPORARY_SUFFIX)):
            continue
        middle = name[len(prefix):-len(TEMPORARY_SUFFIX)]
        pid_text, _, token = middle.partition("-")
        if not (pid_text.isdigit() and token):
            continue
        if _alive(int(pid_text)):
            continue
        with contextlib.suppress(OSError):
            os.unlink(entry.path)
            removed.append(Path(entry.path))
    return removed


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True
    return True


def publish(tmp: PathLike, path: PathLike, overwrite: bool = False, locked: bool = False) -> Path:
    """Rename the complete file ``tmp`` to ``path`` (same directory), atomically.

    Unless ``overwrite``, an existing ``path`` is never replaced (OutputError, ``tmp`` is left
    for the caller to remove). Only a regular file that no other process is writing is ever
    replaced: a directory, a device, a link to nothing or a locked file is refused whatever
    ``overwrite`` says (``locked``: the caller itself holds the lock of ``path``).

    Parameters
    ----------
    tmp : str or Path
        The complete file.
    path : str or Path
        Its name.
    overwrite : bool, optional
        Replace an existing ``path``.
    locked : bool, optional
        The caller holds the lock of ``path``.

    Returns
    -------
    Path
        ``path``.
    """
    tmp, path = Path(tmp), Path(path)
    kind = _existing_kind(path)
    if kind == "directory":
        raise OutputError(f"{path} is a directory, not a file")
    if kind == "special":
        raise OutputError(f"{path} is {_special_text(path)}")
    if kind == "dangling link":
        raise OutputError(f"{path} is a symbolic link to a missing file")
    if os.path.islink(path):  # write the file the link names, keep the link
        path = Path(os.path.realpath(path))
    if overwrite:
        holder = FileLock.holder_text(path) if kind == "file" and not locked else None
        if holder is not None:
            raise OutputError(f"{path} is being written by another process{holder}; it was not replaced")
        os.replace(tmp, path)
        return path
    try:
        os.link(tmp, path)  # fails atomically if path exists
    except FileExistsError:
        raise OutputError(f"{path} already exists (--force replaces it); it was not replaced") from None
    except OSError as exc:
        if exc.errno not in (errno.EPERM, errno.EOPNOTSUPP, errno.EXDEV, errno.EMLINK, errno.ENOSYS):
            raise
        # a file system without hard links: check, then rename (a narrow window, not atomic)
        if os.path.lexists(path):
            raise OutputError(f"{path} already exists (--force replaces it); it was not replaced") from None
        os.rename(tmp, path)
        return path
    os.unlink(tmp)
    return path


@contextlib.contextmanager
def atomic_output(path: PathLike, overwrite: bool = False) -> Iterator[Path]:
    """Yield a temporary path to write ``path`` through; on leaving the block normally it is
    renamed into place (see :func:`publish`), on an exception (or Ctrl-C) it is removed and
    ``path`` is left as it was.

    Parameters
    ----------
    path : str or Path
        The file to write.
    overwrite : bool, optional
        Replace an existing ``path``.

    Yields
    ------
    Path
        The temporary file to write.
    """
    path = Path(path)
    tmp = temporary_name(path)
    try:
        yield tmp
        publish(tmp, path, overwrite=overwrite)
    finally:
        with contextlib.suppress(OSError):
            os.unlink(tmp)


# ---------------------------------------------------------------------- locks
def _lock_holders(st: os.stat_result) -> List[int]:
    """The pids holding a lock on the file ``st`` (Linux: /proc/locks), best effort."""
    pids = []
    try:
        with open("/proc/locks") as stream:
            lines = stream.read().splitlines()
    except OSError:
        return pids
    major, minor = os.major(st.st_dev), os.minor(st.st_dev)
    for line in lines:
        fields = line.split()
        if "->" in fields:  # a waiter, not a holder
            continue
        for k, field in enumerate(fields):
            parts = field.split(":")
            if len(parts) == 3 and k >= 1 and fields[k - 1].lstrip("-").isdigit():
                try:
                    ma, mi, ino = int(parts[0], 16), int(parts[1], 16), int(parts[2])
                except ValueError:
                    continue
                if (ma, mi, ino) == (major, minor, st.st_ino):
                    pids.append(int(fields[k - 1]))
                break
    return pids


#: flock errors of file systems that have no locks (some network and FUSE file systems).
_NO_LOCKS = (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL)


class FileLock:
    """An exclusive, non-blocking ``flock`` on the file at a path, held until :meth:`release`.

    :meth:`acquire` opens the file (read-only: the lock needs no write permission), locks it and
    checks that the path still names the file it locked (a writer may have renamed a new version
    into place meanwhile; then it tries again). The lock belongs to the open file, so it dies
    with the process however it ends; it does not stop programs that do not ask for it.

    Parameters
    ----------
    path : Path
        The locked file.
    fd : int
        The file descriptor that holds the lock.
    """

    def __init__(self, path: Path, fd: int):
        self.path = Path(path)
        self._fd: Optional[int] = fd

    @classmethod
    def acquire(cls, path: PathLike, wait: float = 0.0, what: Optional[str] = None) -> "FileLock":
        """Lock the existing file ``path``; OutputError if another process holds it (after trying
        for ``wait`` seconds). ``what`` names the file in the message (default: the path).

        Parameters
        ----------
        path : str or Path
            The file.
        wait : float, optional
            How long to keep trying [s].
        what : str, optional
            How to name the file in the message.

        Returns
        -------
        FileLock
            The lock, held.
        """
        path = Path(path)
        deadline = time.monotonic() + max(0.0, float(wait))
        while True:
            fd = os.open(path, os.O_RDONLY | getattr(os, "O_CLOEXEC", 0))
            try:
                if fcntl is not None:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                if exc.errno in _NO_LOCKS:  # a file system without locks: files still never replaced
                    return cls(path, fd)
                if not isinstance(exc, BlockingIOError):
                    os.close(fd)
                    raise
                holder = cls._holder_of_fd(fd)
                writer = cls._exclusively_held(fd)
                os.close(fd)
                if time.monotonic() < deadline:
                    time.sleep(0.05)
                    continue
                name = what or str(path)
                if writer:
                    raise OutputError(f"{name} is being written by another process{holder}; it was not touched") from None
                raise OutputError(f"{name} is open in another process that locks it for reading{holder} (h5py "
                                  f"does, unless locking=False); close it there first. It was not touched") from None
            except BaseException:
                os.close(fd)
                raise
            try:
                same = os.path.samestat(os.fstat(fd), os.stat(path))
            except OSError:
                same = False
            if same:
                return cls(path, fd)
            os.close(fd)  # replaced between open and lock: lock the new file

    @staticmethod
    def _holder_of_fd(fd: int) -> str:
        try:
            pids = _lock_holders(os.fstat(fd))
        except OSError:
            pids = []
        pids = [p for p in pids if p != os.getpid()]
        return f" (pid {pids[0]})" if pids else ""

    @staticmethod
    def _exclusively_held(fd: int) -> bool:
        """Whether another open file holds an exclusive lock (a writer's) on the file of ``fd``;
        shared locks (readers') do not count."""
        if fcntl is None:
            return False
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        except OSError:
            return False
        fcntl.flock(fd, fcntl.LOCK_UN)
        return False

    @classmethod
    def holder_text(cls, path: PathLike) -> Optional[str]:
        """None if no process is writing ``path`` (holds an exclusive lock on it; readers' shared
        locks do not count) or it does not exist; else ``" (pid N)"``, or ``""`` for a writer whose
        pid is unknown.

        Parameters
        ----------
        path : str or Path
            The file.

        Returns
        -------
        str or None
            See above.
        """
        try:
            fd = os.open(path, os.O_RDONLY | getattr(os, "O_CLOEXEC", 0))
        except OSError:
            return None
        try:
            return cls._holder_of_fd(fd) if cls._exclusively_held(fd) else None
        finally:
            os.close(fd)

    @property
    def held(self) -> bool:
        """Whether the lock is still held.

        Returns
        -------
        bool
            False after :meth:`release`.
        """
        return self._fd is not None

    def moved_to(self, path: PathLike) -> None:
        """The locked file was renamed to ``path`` (the lock follows the file).

        Parameters
        ----------
        path : str or Path
            The file's new name.
        """
        self.path = Path(path)

    def release(self) -> None:
        """Drop the lock (closing a released lock does nothing)."""
        if self._fd is not None:
            fd, self._fd = self._fd, None
            os.close(fd)  # closing the only descriptor of the open file drops its flock

    def __enter__(self) -> "FileLock":
        return self

    def __exit__(self, *exc) -> None:
        self.release()

    def __del__(self) -> None:  # pragma: no cover - a safety net; writers release explicitly
        with contextlib.suppress(Exception):
            self.release()

    def __repr__(self) -> str:
        return f"<FileLock {str(self.path)!r} {'held' if self.held else 'released'}>"
