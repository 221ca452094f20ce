"""Exceptions raised by dubtour.

Every failure caused by the caller's input is a :class:`DubtourError` (a ``ValueError``),
with a message that names the offending field and the value received.
"""

from __future__ import annotations

import re

# What a field looks like at the head of a message: "start[3].heading", "--spacing",
# "approach + depart", "start, goal, radius".
_FIELD = re.compile(r"[\w.\[\]-]+(?:(?:, | \+ )[\w.\[\]-]+)*")


class DubtourError(ValueError):
    """Base class of every input error raised by dubtour.

    ``field`` names the input at fault (``"start[3].heading"``, ``"targets[2].window"``): as
    given, else the message's head before ``": "`` when it reads like one (None otherwise);
    ``reason`` is the message without it.

    >>> e = DubtourError("start[3].heading: |heading| must be at most 100000 rad")
    >>> e.field, e.reason
    ('start[3].heading', '|heading| must be at most 100000 rad')
    """

    def __init__(self, message: str = "", field: str | None = None) -> None:
        super().__init__(message)
        self._field = field

    @property
    def field(self) -> str | None:
        if self._field is not None:
            return self._field
        head, sep, _ = str(self).partition(": ")
        return head if sep and _FIELD.fullmatch(head) else None

    @property
    def reason(self) -> str:
        text, field = str(self), self.field
        return text[len(field) + 2:] if field and text.startswith(field + ": ") else text


class InvalidStateError(DubtourError):
    """A state (x, y, heading) has the wrong shape or a non-finite entry."""


class InvalidRadiusError(DubtourError):
    """A turning radius is not a positive finite number."""


class UnknownWordError(DubtourError):
    """A word or word family is not one dubtour knows."""


class InvalidParameterError(DubtourError):
    """Some other parameter is out of its domain."""


class InvalidQuantityError(InvalidParameterError):
    """A quantity is not a finite number followed by one of the accepted units."""


class MissingOriginError(DubtourError):
    """A geographic output was asked for a track that has no latitude/longitude (no origin)."""


class MissionFileError(DubtourError):
    """A mission file is unreadable, malformed or incomplete (the message names file and key)."""


class OutputError(OSError):
    """An output file cannot be written: its folder is missing or read-only, the name is a
    folder, the disk is full... The message names the file. Not a :class:`DubtourError`:
    the input was fine; the command line reports it with exit status 2 all the same."""


def install_hint(extra: str) -> str:
    """How to install an optional extra of dubtour, right whether dubtour was installed from
    a checkout or from a wheel: the extra's own requirements, read from the installed
    metadata (dubtour is not on PyPI, so ``pip install 'dubtour[batch]'`` would not find it),
    and the checkout form.

    >>> install_hint("batch").startswith("pip install ")
    True
    """
    import shlex
    from importlib import metadata

    try:
        requires = metadata.requires("dubtour") or []
    except metadata.PackageNotFoundError:  # run from the sources without an install
        requires = []
    marker = f'extra == "{extra}"'
    packages = [r.split(";")[0].strip() for r in requires if marker in r.replace("'", '"')]
    checkout = f"pip install '.[{extra}]' in a dubtour checkout"
    if not packages:
        return checkout
    return f"pip install {' '.join(shlex.quote(p) for p in packages)} (or {checkout})"
