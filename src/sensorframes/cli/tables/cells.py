"""CSV cells: the delimiter of a header line, and the exact type a pass-through column keeps.

A pass-through column (time, gyroscope, kept columns) must come out exactly as it went in: a
column of integers (e.g. nanosecond timestamps) stays int64, never float64 (which would move
1700000000001234567 by up to 128 ns); a column of numbers stays float64; anything else (ISO-8601
times, labels) stays text.
"""

from __future__ import annotations

import csv

from ..errors import UsageError

DELIMITERS = {",": ",", ";": ";", "\t": "\t", "tab": "\t", "\\t": "\t", "|": "|"}
"""``--delimiter`` spellings and the character each one means."""


def delimiter_of(text: str, given: str | None = None) -> str:
    """The field delimiter: ``given`` (a :data:`DELIMITERS` spelling), else the one of ``,``, ``;``,
    tab that splits the header line ``text`` into the most fields (``,`` on a tie)."""
    if given is not None:
        if given not in DELIMITERS:
            raise UsageError(f"--delimiter must be one of , ; tab |, got {given!r}")
        return DELIMITERS[given]
    counts = {}
    for d in (",", ";", "\t"):
        try:
            counts[d] = len(next(csv.reader([text], delimiter=d)))
        except csv.Error:
            counts[d] = 0
    return max(counts, key=lambda d: (counts[d], d == ","))


def _trimmed_strings(arr):
    import pyarrow.compute as pc

    return pc.utf8_trim_whitespace(arr)


def passthrough_type(arr):
    """The Arrow type a CSV pass-through column keeps: int64 when every non-empty cell is an
    integer, float64 when every one is a number, else the text as it is."""
    import pyarrow as pa
    import pyarrow.compute as pc

    cells = _trimmed_strings(arr)
    filled = pc.not_equal(cells, "")
    if pc.all(pc.or_(pc.invert(filled), pc.match_substring_regex(cells, r"^[+-]?\d{1,19}$"))).as_py():
        try:
            as_passthrough(arr, pa.int64())
            return pa.int64()
        except (pa.ArrowInvalid, OverflowError):  # beyond int64: kept as the text it is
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
