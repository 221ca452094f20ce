"""The six Dubins words and the named families of them.

A word is three letters: ``L`` (turn left, counter-clockwise), ``R`` (turn right, clockwise)
and ``S`` (straight). The curvature sign of a letter is +1, -1 and 0 respectively.
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import lru_cache

import numpy as np

from .errors import UnknownWordError

WORDS: tuple[str, ...] = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")
"""All six words, in the order every per-word array of dubtour uses."""

FAMILIES: dict[str, tuple[str, ...]] = {
    "all": WORDS,
    "csc": ("LSL", "RSR", "LSR", "RSL"),
    "ccc": ("RLR", "LRL"),
}
"""Named word families: ``all``, ``csc`` (circle-line-circle) and ``ccc`` (circle-circle-circle)."""

_SIGN = {"L": 1.0, "S": 0.0, "R": -1.0}

#: Curvature sign of each segment of each word, shape (6, 3).
CURVATURE = np.array([[_SIGN[c] for c in w] for w in WORDS])

WordsLike = str | Iterable[str]


def parse_words(words: WordsLike = "all") -> tuple[str, ...]:
    """Resolve a word selection into a tuple of words in canonical order.

    ``words`` is a family name (``"all"``, ``"csc"``, ``"ccc"``), a single word (``"LSR"``), a
    comma-separated list (``"LSL,RSR"``) or an iterable of words; case does not matter.

    >>> parse_words("ccc")
    ('RLR', 'LRL')
    >>> parse_words(["rsr", "LSL"])
    ('LSL', 'RSR')
    """
    if _cacheable(words):
        return _parse_text(words)
    return _parse(words)


def _cacheable(words) -> bool:
    """A text or a tuple of texts: its parse can be kept."""
    return type(words) is str or (type(words) is tuple  # noqa: E721 - exactly, no subclass
                                  and all(type(w) is str for w in words))  # noqa: E721


@lru_cache(maxsize=256)
def _parse_text(words: str | tuple[str, ...]) -> tuple[str, ...]:
    """:func:`parse_words` of a text (or a tuple of texts), once per value (a refused one is
    not kept)."""
    return _parse(words)


def _parse(words: WordsLike) -> tuple[str, ...]:
    if isinstance(words, str):
        items = [w.strip() for w in words.split(",")]
    else:
        try:
            items = [str(w).strip() for w in words]
        except TypeError:
            raise UnknownWordError(
                f"words: expected a family name or a list of words, got {words!r}"
            ) from None
    chosen: set[str] = set()
    for item in items:
        key = item.lower()
        if key in FAMILIES:
            chosen.update(FAMILIES[key])
        elif item.upper() in WORDS:
            chosen.add(item.upper())
        else:
            raise UnknownWordError(
                f"words: unknown word or family {item!r}; valid words are "
                f"{', '.join(WORDS)} and families are {', '.join(FAMILIES)}"
            )
    if not chosen:
        raise UnknownWordError(f"words: the selection {words!r} is empty")
    return tuple(w for w in WORDS if w in chosen)


def word_mask(words: WordsLike = "all") -> np.ndarray:
    """Boolean mask of shape (6,) over :data:`WORDS` for a word selection."""
    if _cacheable(words):
        return _text_mask(words).copy()
    chosen = parse_words(words)
    return np.array([w in chosen for w in WORDS])


@lru_cache(maxsize=256)
def _text_mask(words: str | tuple[str, ...]) -> np.ndarray:
    chosen = _parse_text(words)
    return np.array([w in chosen for w in WORDS])
