"""Atomic file output: write to a temporary file in the target folder, then rename.

A failed run leaves nothing half-written and never clobbers a good file.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator


@contextlib.contextmanager
def atomic_path(filename: str | os.PathLike) -> Iterator[str]:
    """Yield a temporary path next to ``filename``; on success it replaces ``filename``.

    >>> import pathlib, tempfile
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "out.txt"
    >>> with atomic_path(target) as tmp:
    ...     _ = pathlib.Path(tmp).write_text("done")
    >>> target.read_text()
    'done'
    """
    filename = os.fspath(filename)
    folder = os.path.dirname(os.path.abspath(filename))
    suffix = os.path.splitext(filename)[1]
    fd, tmp = tempfile.mkstemp(prefix=".dubtour-", suffix=suffix, dir=folder)
    os.close(fd)
    try:
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file ordinary rights
        os.replace(tmp, filename)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
