"""The command line's two kinds of failure, and where a bad row is.

:class:`UsageError` (exit code 2): the command cannot run as given (a bad option, an unknown
layout, a refused output). :class:`DataError` (exit code 1): the input data is bad (a malformed
row, a truncated or empty file); it names the file, line and column. Line numbers are 1-based file
lines (the header is line 1), or 1-based row numbers for Parquet; column numbers are 1-based.
"""

from __future__ import annotations

import dataclasses
import os


class UsageError(Exception):
    """The command cannot run as given (bad option, unknown layout, refused output): exit code 2."""


class DataError(Exception):
    """The input data is bad (malformed row, truncated or empty file): exit code 1.

    ``path``, ``line`` (1-based file line, or row for Parquet) and ``column`` (1-based) locate it.
    """

    def __init__(self, message: str, path: str | os.PathLike | None = None, line: int | None = None,
                 column: int | None = None, column_name: str | None = None):
        self.message, self.path, self.line = message, path, line
        self.column, self.column_name = column, column_name
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = "" if self.path is None else str(self.path)
        if self.line is not None:
            where += f":{self.line}"
        if self.column is not None:
            where += f": column {self.column}"
            if self.column_name is not None:
                where += f" ({self.column_name!r})"
        return f"{where}: {self.message}" if where else self.message


@dataclasses.dataclass(frozen=True)
class RowError:
    """One malformed row: where it is, what is wrong, and (a prefix of) its text."""

    path: str
    line: int
    column: int | None
    column_name: str | None
    message: str
    text: str

    def as_error(self) -> DataError:
        return DataError(self.message, self.path, self.line, self.column, self.column_name)
