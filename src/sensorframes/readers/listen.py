"""``sensorframes.listen``: a live source's orientation, batch by batch, and the sources by URL.

:func:`open_source` makes the source a URL names; :func:`listen` settles its first rows as a file's
(:func:`~sensorframes.log.conventions.settle_conventions` on :meth:`.live.LiveStream.window`) and
orients every batch with :func:`~sensorframes.orient.block.orient_block`, one
:class:`~sensorframes.orient.block.OrientState` carried across, as a file is oriented block by block:
the same rows as ``orient`` of the same data read from a file.
"""

from __future__ import annotations

import datetime
import time as clock
from collections.abc import Callable, Iterator

import numpy as np

from ..errors import UsageError
from ..log.conventions import settle_conventions
from ..log.given import given_facts
from ..log.recording import OrientationTable, Recording
from ..orient.block import OrientState, orient_block
from .live import LiveStream


def open_source(url: str):
    """The live source a URL names (not started): ``sensor-logger://HOST:PORT`` or ``mavlink://udp:HOST:PORT``."""
    scheme, sep, rest = url.partition("://")
    if not sep:
        raise UsageError(f"{url!r}: a live source is sensor-logger://HOST:PORT or mavlink://udp:HOST:PORT")
    if scheme == "sensor-logger":
        from .live_sensorlogger import PushSource

        host, port = _host_port(rest, url)
        return PushSource(host, port)
    if scheme == "mavlink":
        kind, _, address = rest.partition(":")
        if kind != "udp":
            raise UsageError(f"{url!r}: MAVLink is read over UDP: mavlink://udp:HOST:PORT")
        host, port = _host_port(address, url)
        from .live_mavlink import MavlinkSource

        return MavlinkSource(host, port)
    raise UsageError(f"{url!r}: unknown live source {scheme!r}; sensor-logger://HOST:PORT or mavlink://udp:HOST:PORT")


def _host_port(text: str, url: str) -> tuple[str, int]:
    host, _, port = text.rstrip("/").rpartition(":")
    if not host or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise UsageError(f"{url!r}: give HOST:PORT (e.g. 127.0.0.1:8000; port 0: any free one)")
    return host.strip("[]"), int(port)


def listen(source: str, *, duration: float | None = None, max_rows: int | None = None, frame: str = "ned",
           method: str | None = None, continuous: bool = False, lpf: float | None = None, mag_cal=None,
           declination: float | None = None, linear_acceleration: bool = False, vqf_state: bool = False,
           axes: str | None = None, accel_sign: str | None = None, accel_units: str | None = None,
           gyro_units: str | None = None, mag_units: str | None = None, mag_axes: str | None = None,
           location: tuple[float, ...] | None = None, date: datetime.date | str | None = None,
           on_start: Callable[[object], None] | None = None, stop: Callable[[], bool] | None = None
           ) -> Iterator[OrientationTable]:
    """Orientation batches of a live source as they stream (see the module notes).

    ``source``: ``"sensor-logger://HOST:PORT"`` (an HTTP server for the app's push; port 0: a free one)
    or ``"mavlink://udp:HOST:PORT"``. ``duration`` (s, wall clock) and ``max_rows`` (exactly that many
    rows) end it, as does ``stop()`` returning True; the other keywords are those of
    :meth:`sensorframes.Recording.orient` (the orientation) and :func:`sensorframes.read_log` (what the
    stream's own convention does not say, or overriding it: ``accel_sign="gravity"`` for an iOS phone
    that does not standardise). The first rows wait until the sample rate can be read. ``on_start(source)`` is
    called once it listens (``source.url``: where to send). Each batch is an
    :class:`~sensorframes.log.recording.OrientationTable` with the columns ``orient`` writes.
    """
    if max_rows is not None and max_rows < 1:
        raise ValueError(f"max_rows must be at least 1, got {max_rows}")
    # checked as read_log checks them (one validation), before anything listens
    given = given_facts({"axes": axes, "accel_sign": accel_sign, "accel_units": accel_units,
                         "gyro_units": gyro_units, "mag_units": mag_units, "mag_axes": mag_axes,
                         "location": location, "date": date})
    live = open_source(source)
    end = None if duration is None else clock.monotonic() + duration
    written = [0]  # rows yielded so far

    def stopped() -> bool:
        return ((end is not None and clock.monotonic() >= end) or (stop is not None and stop())
                or (max_rows is not None and written[0] >= max_rows))

    live.start()
    try:
        if on_start is not None:
            on_start(live)
        stream = LiveStream(live)
        win = stream.window(stopped)
        if win is None:
            return
        conv = settle_conventions(win.facts(given), given, win.sample(win.layout, given), label=live.label)
        settings = Recording(conv, win.columns, live.label).orient_settings(
            frame=frame, method=method, continuous=continuous, lpf=lpf, mag_cal=mag_cal, declination=declination,
            linear_acceleration=linear_acceleration, vqf_state=vqf_state)
        passthrough = (conv.time,) + (conv.gyro.columns if conv.gyro else ())
        state = OrientState()
        for batch in stream.batches(stopped):
            if max_rows is not None:  # the rows beyond max_rows are not fused
                batch = {k: v[: max_rows - written[0]] for k, v in batch.items()}
                if not len(batch[conv.time]):
                    continue
            out, state = orient_block(conv, settings, batch, state, passthrough)
            n = len(out[conv.time])
            if n:
                written[0] += n
                yield OrientationTable({k: np.asarray(v) for k, v in out.items()}, settings.frame, settings.method,
                                       settings=settings)
    finally:
        live.close()



__all__ = ["listen", "open_source"]
