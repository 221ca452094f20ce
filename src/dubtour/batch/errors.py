"""The one error of the batch layer: the job itself cannot run."""

from __future__ import annotations

from ..errors import DubtourError


class BatchError(DubtourError):
    """The batch job itself cannot run: unreadable input, bad options, an output in the way."""

