"""A log opened once: what its header or format says, one sample of its first rows, and its passes;
and :func:`read_recording` (behind :func:`sensorframes.read_log`), which reads any layout the command line reads into a
:class:`~sensorframes.Recording`.

The command line and :func:`read_recording` share this path, so they settle a log the same way: the
:class:`~sensorframes.log.conventions.LayoutFacts` of the reader (a merged Sensor Logger export or a
ULog knows its own columns and units) or of the header (:func:`.layouts.header_facts`), the first
:data:`~sensorframes.log.recording.SAMPLE_ROWS` rows read once (:meth:`LogSource.sample`), and
:func:`~sensorframes.log.conventions.settle_conventions`.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Sequence

import numpy as np

from ..errors import DataError, UsageError
from ..log.conventions import Given, LayoutFacts, Sample, settle_conventions
from ..log.recording import SAMPLE_ROWS, Recording, issue
from ..log.settle import Note, info
from .layouts import header_facts
from .read import Reader


def arrow_numbers(parts: Sequence) -> np.ndarray | None:
    """Arrow (or NumPy) pieces of one column as one NumPy array: int64 when every value is an
    integer (exact), float64 for numbers; None when the column holds text."""
    import pyarrow as pa

    out = []
    for arr in parts:
        typ = getattr(arr, "type", None)
        if typ is not None and not (pa.types.is_integer(typ) or pa.types.is_floating(typ)):
            return None
        out.append(np.asarray(arr.to_numpy(zero_copy_only=False) if typ is not None else arr))
    if not out:
        return np.zeros(0)
    values = np.concatenate(out)
    return values.astype(np.int64) if np.issubdtype(values.dtype, np.integer) else values.astype(np.float64)


def sensor_columns(facts: LayoutFacts, given: Given) -> dict[str, tuple[str, ...]]:
    """The columns of each sensor, the given names first, then the layout's."""
    out = {}
    for sensor in ("accel", "gyro", "mag", "quat"):
        cols = getattr(given, sensor, None) or facts.columns.get(sensor)
        if cols:
            out[sensor] = tuple(cols)
    return out


KEPT_ERRORS = 20
"""Malformed rows a :class:`LogSource` keeps as examples (all of them are counted)."""


class _SampleFull(Exception):
    """The sample has read as many rows, good or malformed, as it may."""


class LogSource:
    """A log opened once (a :class:`~.read.Reader`): its facts, a memoised sample, its passes.

    ``skipped``: the first :data:`KEPT_ERRORS` malformed rows met (``skipped_count``: all of them).
    """

    def __init__(self, reader: Reader, label: str | None = None):
        self.reader = reader
        self.label = label or reader.label
        self._sample: Sample | None = None
        self.skipped: list = []
        self.skipped_count = 0

    @property
    def names(self) -> list[str]:
        return list(self.reader.names)

    def facts(self, given: Given, require: Sequence[str] = ("accel", "mag")) -> LayoutFacts:
        """What the format (a merged log) or the header says; the given column names checked."""
        named = given.accel is not None and given.mag is not None
        facts = self.reader.facts or header_facts(self.names, self.label, named=named, require=require)
        notes = tuple(info(n) for n in self.reader.notes)
        if notes:
            facts = dataclasses.replace(facts, notes=facts.notes + notes)
        for name in [*(given.accel or ()), *(given.gyro or ()), *(given.mag or ()), *((given.time,) if given.time
                                                                                       else ())]:
            if name not in self.names:
                raise UsageError(f"{self.label}: no column {name!r}; columns found: "
                                 f"{', '.join(repr(n) for n in self.names)}")
        return facts

    def columns_of(self, facts: LayoutFacts, given: Given) -> tuple[list[str], str | None]:
        """(numeric columns: sensors and position, the time column) a log's settling reads."""
        numeric = [c for cols in sensor_columns(facts, given).values() for c in cols]
        numeric += list(facts.position or ())
        time = given.time if given.time is not None else facts.time
        numeric = list(dict.fromkeys(n for n in numeric if n != time))
        return numeric, time

    def sample(self, facts: LayoutFacts, given: Given, limit: int = SAMPLE_ROWS) -> Sample:
        """The first ``limit`` rows of every column the settling reads, read once (memoised).

        Malformed rows are left out (the pass over the whole log reports them); a log whose every
        row is malformed raises the first one."""
        if self._sample is None:
            numeric, time = self.columns_of(facts, given)
            self._sample = self._read(numeric, time, limit, (facts.date_column,) if facts.date_column else ())
        return self._sample

    def _read(self, numeric: list[str], time: str | None, limit: int | None, texts: tuple[str, ...] = ()) -> Sample:
        """Rows up to ``limit``, malformed ones counted in: a log of malformed rows is not read to its end."""
        passthrough = list(dict.fromkeys(([time] if time else []) + [t for t in texts if t in self.names]))
        parts: dict[str, list] = {n: [] for n in numeric + passthrough}
        rows, complete = 0, True
        self.skipped, self.skipped_count = [], 0

        def skip(err) -> None:
            self.skipped_count += 1
            if len(self.skipped) < KEPT_ERRORS:
                self.skipped.append(err)
            if limit is not None and self.skipped_count >= limit:  # the good rows of its block come after
                raise _SampleFull

        try:
            for chunk in self.reader.chunks(numeric, passthrough, on_error="skip", on_skip=skip):
                take = chunk.rows if limit is None else max(0, min(chunk.rows, limit - rows - self.skipped_count))
                for n in parts:
                    parts[n].append(chunk.columns[n][:take])
                rows += take
                if limit is not None and rows + self.skipped_count >= limit:
                    complete = False
                    break
        except _SampleFull:
            complete = False
            if rows == 0:
                raise self.skipped[0].as_error() from None
        except DataError:
            if self.skipped:  # every row was malformed: the first one is the news, not "no data rows"
                raise self.skipped[0].as_error() from None
            raise
        columns = {n: np.concatenate(v) for n, v in parts.items() if n in numeric}
        for name in passthrough:
            if name != time:  # a text column (a date-time), as Python values
                columns[name] = np.asarray([x for p in parts[name] for x in (p.to_pylist() if hasattr(p, "to_pylist")
                                                                             else list(p))], dtype=object)
        if time:
            values = arrow_numbers(parts[time])
            columns[time] = values if values is not None else np.concatenate(
                [np.asarray(p.to_pylist() if hasattr(p, "to_pylist") else p, dtype=object) for p in parts[time]])
        return Sample(columns, rows, complete)

    def read_all(self, facts: LayoutFacts, given: Given) -> Sample:
        """Every row of the columns the settling reads (for :func:`read_log`)."""
        if self._sample is not None and self._sample.complete:
            return self._sample
        numeric, time = self.columns_of(facts, given)
        return self._read(numeric, time, None, (facts.date_column,) if facts.date_column else ())


def read_recording(path: str | os.PathLike, given: Given, delimiter: str | None = None) -> Recording:
    """A log of any layout the command line reads, with what the user stated (``given``, checked by
    :func:`sensorframes.log.given.given_facts`), as a :class:`~sensorframes.Recording`: the facts
    settled once (:func:`~sensorframes.log.conventions.settle_conventions`; what nothing settles is
    refused naming every parameter still needed), every row of the columns they name read.
    :func:`sensorframes.read_log` is this with keywords."""
    with Reader(path, delimiter=delimiter) as reader:
        source = LogSource(reader, str(path))
        facts = source.facts(given, require=("accel",))
        if not sensor_columns(facts, given).get("accel"):
            raise UsageError(f"{path}: no accelerometer columns recognised; columns found: "
                             f"{', '.join(repr(n) for n in source.names)}; name them with accel=, gyro=, mag=")
        sample = source.sample(facts, given)
        conv = settle_conventions(facts, given, sample, label=str(path), fused=True, what="a recording")
        data = source.read_all(facts, given)
    issue(conv.notes)  # a keyword the data contradict: a Python warning too, not only a note
    notes: tuple[Note, ...] = ()
    if source.skipped:
        notes = (info(f"{source.skipped_count} malformed rows left out, the first: {source.skipped[0].as_error()}"),)
    return Recording(conv, dict(data.columns), str(path), notes)
