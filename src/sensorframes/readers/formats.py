"""What a file is: its format from its name, checked against its first bytes."""

from __future__ import annotations

import os

from ..errors import DataError, UsageError


def sniff_format(path: str | os.PathLike, head: bytes | None = None) -> str:
    """The input's format: by extension (.parquet/.pq, .gz, .csv/.txt), checked against the first
    bytes (gzip magic, Parquet ``PAR1``); by those bytes alone for any other name (also ``"zip"``
    and ``"ulog"``), else ``"csv"``.

    A file whose content contradicts its extension is bad data (:class:`DataError`), never read as
    something else. ``head``: the file's first 8 bytes when the caller has read them.
    """
    if head is None:
        with open(path, "rb") as fh:
            head = fh.read(8)
    found = ("csv.gz" if head[:2] == b"\x1f\x8b" else "parquet" if head[:4] == b"PAR1"
             else "zip" if head[:4] == b"PK\x03\x04" else "ulog" if head[:4] == b"ULog" else "csv")
    try:
        named = file_format(path)
    except UsageError:
        return found
    if named != found and head:
        expected = {"parquet": "a Parquet file", "csv.gz": "a gzip file", "csv": "a text CSV file"}[named]
        raise DataError(f"not {expected} (its first bytes say {found}); the name and the content disagree",
                        str(path))
    return named


def file_format(path: str | os.PathLike) -> str:
    """``"parquet"``, ``"csv.gz"`` or ``"csv"`` from a file name's extension (case-insensitive)."""
    name = str(path).lower()
    if name.endswith((".parquet", ".pq")):
        return "parquet"
    if name.endswith(".gz"):
        return "csv.gz"
    if name.endswith((".csv", ".txt")):
        return "csv"
    raise UsageError(f"{path}: unknown output format; use a name ending in .csv, .csv.gz or .parquet")


__all__ = ["file_format", "sniff_format"]
