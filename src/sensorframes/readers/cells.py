"""CSV cells: the delimiter of a header line, and the exact type a pass-through column keeps.

A pass-through column (time, gyroscope, kept columns) must come out exactly as it went in: a
column of integers (e.g. nanosecond timestamps) stays int64, never float64 (which would move
1700000000001234567 by up to 128 ns); a column of numbers stays float64; anything else (ISO-8601
times, labels) stays text.
"""

from __future__ import annotations

import csv

import numpy as np

from ..errors import UsageError
from ..log.settle import spell

DELIMITERS = {",": ",", ";": ";", "\t": "\t", "tab": "\t", "\\t": "\t", "|": "|"}
"""The ``delimiter`` parameter's spellings and the character each one means."""


def delimiter_of(text: str, given: str | None = None) -> str:
    """The field delimiter: ``given`` (a :data:`DELIMITERS` spelling), else the one of ``,``, ``;``,
    tab, ``|`` that splits the header line ``text`` into the most fields (``,`` on a tie)."""
    if given is not None:
        if given not in DELIMITERS:
            raise UsageError(f"{spell('delimiter')} must be one of , ; tab |, got {given!r}")
        return DELIMITERS[given]
    counts = {}
    for d in (",", ";", "\t", "|"):
        try:
            counts[d] = len(next(csv.reader([text], delimiter=d)))
        except csv.Error:
            counts[d] = 0
    return max(counts, key=lambda d: (counts[d], d == ","))


def delimiter_hint(names) -> str:
    """Advice for a header read as one column: its fields may be separated by another character."""
    if len(names) != 1:
        return ""
    return (" (one column only: if its fields are separated by another character than , ; tab |, give "
            f"{spell('delimiter')})")


def _trimmed_strings(arr):
    import pyarrow.compute as pc

    return pc.utf8_trim_whitespace(arr)


INT64_FROM = 2**31
"""All-integer pass-through columns reaching this magnitude (timestamps, counters) are kept as int64."""


def passthrough_type(arr):
    """The Arrow type a CSV pass-through column keeps, from its first block of cells.

    int64 when every non-empty cell is an integer and one reaches :data:`INT64_FROM` (epoch or boot
    timestamps in ms/us/ns: float64 would round them above 2**53 and print them as 1.7e+18);
    float64 when every one is a number (small integers too: a later block may bring fractions, and
    float64 holds them exactly and prints them as written); else the text as it is.
    """
    import pyarrow as pa
    import pyarrow.compute as pc

    cells = _trimmed_strings(arr)
    filled = pc.not_equal(cells, "")
    if not pc.any(filled).as_py():
        return pa.float64()  # nothing to go by yet: the commonest kind
    integer = pc.match_substring_regex(cells, r"^[+-]?\d+$")
    # an integer of 16 digits or more (2**53 has 16) may be rounded by float64 (epoch ns or us stamps)
    large = pc.any(pc.and_(integer, pc.greater_equal(pc.utf8_length(pc.utf8_ltrim(cells, "+-0")), 16))).as_py()
    if pc.all(pc.or_(pc.invert(filled), integer)).as_py():
        try:
            ints = as_passthrough(arr, pa.int64())
        except (pa.ArrowInvalid, OverflowError):  # beyond int64: kept as the text it is
            return pa.string()
        low, high = pc.min(ints).as_py(), pc.max(ints).as_py()
        if high >= INT64_FROM or low <= -INT64_FROM:
            return pa.int64()
    elif large:  # large integers among decimals: neither int64 nor float64 keeps them exactly
        return pa.string()
    grammar = r"^[+-]?((\d+\.?\d*|\.\d+)([eE][+-]?\d+)?|(?i:nan|inf|infinity))$"
    if pc.all(pc.or_(pc.invert(filled), pc.match_substring_regex(cells, grammar))).as_py():
        return pa.float64()
    return pa.string()


def as_passthrough(arr, typ):
    """A text column as ``typ`` (empty cells become nulls in numeric columns)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    if typ == pa.string():
        return arr
    cells = _trimmed_strings(arr)
    cells = pc.if_else(pc.equal(cells, ""), pa.scalar(None, pa.string()), cells)
    return pc.cast(cells, typ)


def joined_columns(parts: list[dict[str, object]], wanted) -> dict[str, object]:
    """Columns of consecutive pieces of a block as one (NumPy arrays, or Arrow arrays for pass-through)."""
    import pyarrow as pa

    if len(parts) == 1:
        return parts[0]
    out: dict[str, object] = {}
    for n in wanted:
        pieces = [p[n] for p in parts]
        if isinstance(pieces[0], np.ndarray):
            out[n] = np.concatenate(pieces)
        else:
            arrays = [c for p in pieces for c in (p.chunks if isinstance(p, pa.ChunkedArray) else [p])]
            out[n] = pa.chunked_array(arrays, type=pieces[0].type)
    return out
