"""How ``orient`` turns a chunk of readings into orientation: the eCompass (optionally low-pass
filtered) or gyro-aided fusion with VQF, streaming or over the whole file.

Every method receives the readings already in the output frame's sensor axes and accelerometer
sign, the accelerometer in g and the magnetometer in uT (the gyroscope keeps its units), and returns
global->sensor quaternions (scalar first, q0 >= 0) in that frame. State that runs from one chunk to
the next (the fusion filter, the low-pass filter, the continuous angle traces) lives in one
:class:`OrientState` per file, so chunked runs equal whole ones.
"""

from __future__ import annotations

import dataclasses

import numpy as np

import sensorframes as sf

from ..errors import DataError, UsageError

METHODS = ("ecompass", "vqf", "vqf-offline")
"""``--method`` choices: per-sample eCompass, VQF streaming, VQF over the whole file (forward-backward)."""
OFFLINE_MAX_ROWS = 2_000_000
"""``vqf-offline`` holds the whole file in memory; above this many rows it is refused (use ``vqf``)."""
RATE_TOLERANCE = 0.5
"""A time step further than this fraction from the median step is irregular."""
IRREGULAR_SHARE = 0.01
"""More irregular steps than this share of the steps, or any step <= 0, and the rate is not assumed."""
TIME_FACTORS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
RATE_ROWS = 10_000
"""The sample rate is read from the first this many time stamps (whatever the chunk sizes)."""


def seconds(column, units: str = "s") -> np.ndarray:
    """A time column (NumPy or Arrow array) as float64 seconds since its first sample."""
    t = seconds_raw(column)
    if t.size == 0:
        return t.astype(np.float64)
    if t.dtype.kind in "iu":
        t = (t - t[0]).astype(np.float64)  # exact differences first: epoch ns do not fit a float64's 53 bits
    else:
        t = t.astype(np.float64) - float(t[0])
    return t * TIME_FACTORS[units]


def rate_from_time(t: np.ndarray, column: str) -> tuple[float, str]:
    """(rate in Hz, a line for the summary) from time stamps in seconds; refuses irregular or missing time."""
    steps = np.diff(t)
    if steps.size < 2 or not np.isfinite(steps).all():
        raise DataError(f"time column {column!r}: too few or non-finite time stamps to tell the sample rate; "
                        "give --rate HZ")
    median = float(np.median(steps))
    if median <= 0 or (steps <= 0).any():
        raise DataError(f"time column {column!r} is not strictly increasing; the sample rate cannot be read "
                        "from it: give --rate HZ")
    irregular = np.abs(steps / median - 1.0) > RATE_TOLERANCE
    share = float(irregular.mean())
    if share > IRREGULAR_SHARE:
        raise DataError(f"time column {column!r} is irregular: {100 * share:.1f}% of the steps differ from the "
                        f"median step {median:g} s by more than {100 * RATE_TOLERANCE:.0f}%; the filter needs a "
                        "fixed rate: give --rate HZ (or resample the log)")
    jitter = float(np.std(steps) / median)
    return 1.0 / median, (f"{1.0 / median:.3f} Hz from {column!r} (median step {median:g} s, jitter "
                          f"{100 * jitter:.1f}%, {int(irregular.sum())} irregular steps in the first "
                          f"{steps.size})")


@dataclasses.dataclass
class OrientState:
    """What one file's run carries from chunk to chunk, and the facts its summary reports."""

    previous: tuple | None = None  # last valid (roll, pitch, yaw) of a continuous trace
    stream: object | None = None  # the fusion filter (sensorframes.FusionStream)
    lpf_last: np.ndarray | None = None  # last low-pass filtered quaternion
    bias: np.ndarray | None = None  # last gyroscope bias estimate (output frame axes, gyro units)
    disturbed: int = 0
    fused: int = 0
    skipped: int = 0  # rows with a non-finite reading, not fed to the filter
    notes: list = dataclasses.field(default_factory=list)

    def summary_lines(self, spec) -> list[str]:
        lines = list(self.notes)
        if spec.method == "ecompass":
            lines.append("method:          ecompass (accelerometer + magnetometer per sample; no gyroscope)"
                         + (f", low-pass filtered (lpf {spec.lpf:g})" if spec.lpf else ""))
            return lines
        lines.append(f"method:          {spec.method} (VQF gyro-aided fusion, 9-axis; yaw from magnetic north)")
        if self.bias is not None:
            b = ", ".join(f"{v:.4f}" for v in self.bias)
            lines.append(f"gyro bias:       ({b}) {spec.gyro_units}, VQF's estimate at the last sample "
                         f"(frame {spec.frame} axes)")
        if self.fused:
            share = 100 * self.disturbed / self.fused
            lines.append(f"magnetic disturbance: VQF's flag set in {share:.1f}% of the samples (until it has a "
                         "reference field, and where the field departs from it; heading follows the gyroscope there)")
        if self.skipped:
            lines.append(f"not fused:       {self.skipped} rows with a non-finite reading (valid=false)")
        return lines


def needs_rate(spec) -> bool:
    return spec.method != "ecompass" or bool(spec.lpf)


def read_rate(spec, reader) -> tuple[float, str]:
    """The sample rate of ``--method vqf*`` and ``--lpf``: ``--rate``, else from the first :data:`RATE_ROWS`
    time stamps of the file (a short first pass, so the rate does not depend on the chunk sizes)."""
    if spec.rate_hz is not None:
        return float(spec.rate_hz), f"{spec.rate_hz:g} Hz (--rate)"
    if spec.time is None:
        raise UsageError(f"--method {spec.method}{' --lpf' if spec.lpf else ''} needs the sample rate and the "
                         "log has no time column; give --rate HZ (or --time NAME)")
    from ..readers.read import Reader

    parts, rows = [], 0
    with Reader(reader.path, block_bytes=reader.block_bytes, batch_rows=reader.batch_rows) as first:
        for chunk in first.chunks([], [spec.time], on_error="skip"):
            parts.append(chunk.columns[spec.time])
            rows += chunk.rows
            if rows >= RATE_ROWS:
                break
    t = np.concatenate([np.asarray(seconds_raw(p)) for p in parts])[:RATE_ROWS]
    return rate_from_time(seconds(t, getattr(spec, "time_units", None) or "s"), spec.time)


def seconds_raw(column) -> np.ndarray:
    """A time column (NumPy or Arrow) as a NumPy array of its own dtype (numbers only)."""
    if hasattr(column, "to_numpy"):
        import pyarrow as pa
        import pyarrow.compute as pc

        if not (pa.types.is_integer(column.type) or pa.types.is_floating(column.type)):
            try:
                column = pc.cast(column, pa.float64())
            except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
                raise DataError(f"the time column holds {column.type}, not numbers; give --rate HZ") from None
        return column.to_numpy(zero_copy_only=False)
    return np.asarray(column)


def ecompass_quaternions(spec, R: np.ndarray, columns: dict, state: OrientState) -> np.ndarray:
    """The eCompass quaternions of ``R``, low-pass filtered across chunks when ``spec.lpf`` is set."""
    q = sf.quaternion_from_matrix(R)
    if not spec.lpf or len(q) == 0:
        return q
    filtered, _ = sf.lpf_orientation(q, spec.lpf, 1.0 / spec.rate_hz, initial=state.lpf_last)
    good = np.isfinite(filtered[:, 0])
    if good.any():
        state.lpf_last = filtered[np.flatnonzero(good)[-1]]
    return filtered


def fused_quaternions(spec, frame: sf.Frame, gyro: np.ndarray, accel: np.ndarray, mag: np.ndarray,
                      columns: dict, state: OrientState) -> tuple[np.ndarray, np.ndarray]:
    """(quaternions, rows fused) of VQF for one chunk; rows with a non-finite reading are not fed."""
    rate = spec.rate_hz
    ok = np.isfinite(gyro).all(axis=1) & np.isfinite(accel).all(axis=1) & np.isfinite(mag).all(axis=1)
    q = np.full((len(gyro), 4), np.nan)
    if spec.method == "vqf-offline":
        if ok.any():
            result = frame.fuse(gyro[ok], accel[ok], mag[ok], rate_hz=rate, gyro_units=spec.gyro_units,
                                accel_units="g", offline=True)
            q[ok] = result.quaternion
            _count(state, result)
    else:
        if state.stream is None:
            state.stream = sf.FusionStream(frame, rate_hz=rate, gyro_units=spec.gyro_units, accel_units="g")
        result = state.stream.update(gyro[ok], accel[ok], mag[ok])
        q[ok] = result.quaternion
        _count(state, result)
    state.skipped += int(np.count_nonzero(~ok))
    return q, ok


def _count(state: OrientState, result) -> None:
    n = len(result.quaternion)
    if n:
        state.fused += n
        if result.mag_disturbance is not None:
            state.disturbed += int(np.count_nonzero(result.mag_disturbance))
        if result.gyro_bias is not None:
            state.bias = np.asarray(result.gyro_bias[-1], dtype=float)
