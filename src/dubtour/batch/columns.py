"""The columns a batch job reads and the columns it adds: names, types, the reader's note."""

from __future__ import annotations

import pyarrow as pa

PROBLEM_COLUMNS = ("start_x", "start_y", "start_heading", "goal_x", "goal_y", "goal_heading",
                   "target_x", "target_y", "radius", "approach", "depart")
"""The required columns, in the order of the problem's fields."""
HEADING_COLUMNS = ("start_heading", "goal_heading")
"""Heading columns; the same name with a ``_deg`` suffix means degrees."""
WORDS_COLUMN = "words"
RESULT_SCHEMA = pa.schema([
    ("heading", pa.float64()), ("length", pa.float64()), ("legs_length", pa.float64()),
    ("inbound_word", pa.string()), ("outbound_word", pa.string()), ("optimum", pa.string()),
    ("infimum_heading", pa.float64()), ("infimum_length", pa.float64()), ("error", pa.string()),
])
"""Columns added to every input row. ``heading`` and ``length`` (and the words) are those of
:func:`dubtour.solve_tours`: at a breakpoint optimum, a margin inside it, which other
implementations evaluate alike; ``infimum_heading`` / ``infimum_length`` are the exact infimum
(the same as ``heading`` / ``length`` at a stationary optimum)."""
NOTE = "__dubtour_note__"  # a reader's per-row message (a JSON Lines line that is not JSON)
