"""Atomic file output: write to temporary files in the target folders, then rename.

A failed run leaves nothing half-written and never clobbers a good file. Several outputs of
one command are written together (:func:`atomic_files`): every one goes to a temporary file
first, and only when all of them are complete are they renamed over their destinations, so a
failure leaves either every old file or every new one. A replaced file keeps its permission
mode; a new one gets the ordinary rights (0666 less the umask).
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterable, Iterator

from .errors import OutputError


def _mode_for(filename: str) -> int:
    """The mode a new ``filename`` should get: the existing file's, else 0666 less umask."""
    try:
        return stat.S_IMODE(os.stat(filename).st_mode)
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def check_destination(filename: str | os.PathLike) -> str:
    """Refuse (:class:`~dubtour.errors.OutputError`) a destination that cannot be a file: an
    existing folder, or one in a folder that does not exist. Returns the path as a string."""
    filename = os.fspath(filename)
    if os.path.isdir(filename):
        raise OutputError(f"{filename}: is a folder, not a file; choose another name")
    folder = os.path.dirname(os.path.abspath(filename))
    if not os.path.isdir(folder):
        raise OutputError(f"{filename}: the folder {folder} does not exist")
    return filename


def _cannot(filename: str, exc: OSError) -> OutputError:
    return OutputError(f"{filename}: cannot write: {exc.strerror or exc}")


@contextlib.contextmanager
def atomic_files(filenames: Iterable[str | os.PathLike]) -> Iterator[dict[str, str]]:
    """Yield {filename: temporary path} for every one of ``filenames``; when the block ends
    without an error, every temporary replaces its file, else all of them are removed.

    The temporaries sit beside their files (so the renames cannot cross file systems) and
    keep the suffix (so writers that pick a format from it still do). A rename that fails
    half-way through undoes the ones before it (the old files are kept as hard links until
    every rename has happened). Errors are :class:`~dubtour.errors.OutputError` naming the
    destination.

    >>> import pathlib, tempfile
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_files([folder / "a.txt", folder / "b.txt"]) as tmp:
    ...     for name, path in tmp.items():
    ...         _ = pathlib.Path(path).write_text(pathlib.Path(name).stem)
    >>> sorted(p.read_text() for p in folder.iterdir())
    ['a', 'b']
    """
    names = list(dict.fromkeys(os.fspath(f) for f in filenames))
    for name in names:
        check_destination(name)
    temps: dict[str, str] = {}
    try:
        for name in names:
            folder = os.path.dirname(os.path.abspath(name))
            try:
                fd, temps[name] = tempfile.mkstemp(prefix=".dubtour-",
                                                   suffix=os.path.splitext(name)[1], dir=folder)
            except OSError as exc:
                raise _cannot(name, exc) from None
            os.close(fd)
        yield dict(temps)
        _rename_all(temps)
    except BaseException:
        for tmp in temps.values():
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        raise


def _rename_all(temps: dict[str, str]) -> None:
    backups: dict[str, str | None] = {}
    done: list[str] = []
    try:
        for name, tmp in temps.items():
            if not os.path.isfile(tmp):
                raise OutputError(f"{name}: its temporary file {tmp} was not written")
            try:
                os.chmod(tmp, _mode_for(name))
            except OSError as exc:
                raise _cannot(name, exc) from None
            backups[name] = _backup(name)
            try:
                os.replace(tmp, name)
            except OSError as exc:
                raise _cannot(name, exc) from None
            done.append(name)
    except BaseException:
        for name in reversed(done):  # put the old files back (or remove the new ones)
            with contextlib.suppress(OSError):
                if backups[name] is not None:
                    os.replace(backups[name], name)
                else:
                    os.unlink(name)
        for backup in backups.values():
            if backup is not None:
                with contextlib.suppress(OSError):
                    os.unlink(backup)
        raise
    for backup in backups.values():
        if backup is not None:
            with contextlib.suppress(OSError):
                os.unlink(backup)


def _backup(name: str) -> str | None:
    """A hard link to the regular file ``name`` (None if there is none or links fail)."""
    if os.path.islink(name) or not os.path.isfile(name):
        return None
    folder = os.path.dirname(os.path.abspath(name))
    for attempt in range(100):
        backup = os.path.join(folder, f".dubtour-old-{os.getpid()}-{attempt}-"
                                      f"{os.path.basename(name)}")
        try:
            os.link(name, backup)
            return backup
        except FileExistsError:
            continue
        except OSError:
            return None
    return None


@contextlib.contextmanager
def atomic_path(filename: str | os.PathLike) -> Iterator[str]:
    """Yield a temporary path next to ``filename``; on success it replaces ``filename``
    (keeping the old file's mode). One file of :func:`atomic_files`.

    >>> import pathlib, tempfile
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "out.txt"
    >>> with atomic_path(target) as tmp:
    ...     _ = pathlib.Path(tmp).write_text("done")
    >>> target.read_text()
    'done'
    """
    name = os.fspath(filename)
    with atomic_files([name]) as temps:
        yield temps[name]
