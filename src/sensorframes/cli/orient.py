"""``orient``: which columns to read and how (:class:`OrientSpec`), and one chunk's orientation.

Readings are converted from the input's convention (sensor axes, accelerometer sign, units) into
the output frame with :func:`sensorframes.convert_vector`; :meth:`sensorframes.Frame.ecompass`
gives the global->sensor matrix R and the inclination (deg), :meth:`sensorframes.Frame.angles`
roll, pitch, yaw, compass and tilt (deg), and :func:`sensorframes.quaternion_from_matrix` the
scalar-first quaternion (q0 >= 0).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

import sensorframes as sf

from . import magnetic
from .errors import UsageError
from .layouts import ACCEL_UNITS, MAG_UNITS, AmbiguousColumns, recognise, time_column
from .methods import METHODS, OrientState, ecompass_quaternions, fused_quaternions, needs_rate, read_rate

ORIENT_COLUMNS = ("roll", "pitch", "yaw", "compass", "tilt", "inclination", "q0", "q1", "q2", "q3", "valid")
"""The columns ``orient`` computes, after the pass-through time and gyroscope columns."""


@dataclasses.dataclass(frozen=True)
class OrientSpec:
    """What ``orient`` reads and how: columns, the input's convention, the output frame.

    ``axes`` (e.g. ``"NWU"``) and ``accel_sign`` (``"gravity"`` or ``"acceleration"``) describe the
    input readings; ``frame`` (a name in :data:`sensorframes.FRAMES`) is the output system.
    """

    accel: tuple[str, str, str]
    mag: tuple[str, str, str]
    gyro: tuple[str, ...] = ()
    time: str | None = None
    axes: str = "NED"
    accel_sign: str = "gravity"
    accel_units: str = "g"
    mag_units: str = "uT"
    frame: str = "ned"
    continuous: bool = False
    method: str = "ecompass"
    gyro_units: str = "deg/s"
    rate_hz: float | None = None
    lpf: float | None = None
    mag_cal: object = None  # None, "auto" (fitted by run.process_file before the run) or a MagCalibration
    declination: float | None = None
    location: tuple[float, float, float] | None = None
    date: str | None = None
    position: tuple[str, str] | None = None  # latitude, longitude columns
    layout: str = "columns"

    @property
    def numeric(self) -> tuple[str, ...]:
        fused = tuple(self.gyro) if self.method != "ecompass" else ()
        return tuple(self.accel) + tuple(self.mag) + fused + (tuple(self.position) if self.position else ())

    @property
    def passthrough(self) -> tuple[str, ...]:
        gyro = tuple(self.gyro) if self.method == "ecompass" else ()
        return ((self.time,) if self.time else ()) + gyro

    @property
    def outputs(self) -> tuple[str, ...]:
        """The input columns written back as they are: time and gyroscope."""
        return ((self.time,) if self.time else ()) + tuple(self.gyro)

    @property
    def stateful(self) -> bool:
        """True when each chunk needs the state the one before left (so chunks run in order)."""
        return self.continuous or self.method != "ecompass" or bool(self.lpf)

    @property
    def whole_file(self) -> bool:
        """True when the method needs every row at once (forward-backward fusion)."""
        return self.method == "vqf-offline"

    def describe(self) -> str:
        gyro = f", gyroscope in {self.gyro_units}" if self.gyro and self.method != "ecompass" else ""
        return (f"{self.layout} layout, axes {self.axes}, accelerometer {self.accel_sign}-positive in "
                f"{self.accel_units}, magnetometer in {self.mag_units}{gyro} -> frame {self.frame}")


def split_names(cols: str | Sequence[str] | None, n: int, flag: str) -> tuple[str, ...] | None:
    """``"a,b,c"`` (or a sequence) as ``n`` column names; a :class:`UsageError` naming ``flag`` otherwise."""
    if cols is None:
        return None
    names = tuple(c.strip() for c in cols.split(",")) if isinstance(cols, str) else tuple(cols)
    if len(names) != n:
        raise UsageError(f"{flag} takes {n} comma-separated column names, got {len(names)}: {cols!r}")
    return names


def _one_unit(units: tuple[str, ...], sensor: str, flag: str, label: str) -> str:
    """The unit of a sensor whose axes all carry the same one; mixed units are refused."""
    if len(set(units)) > 1:
        raise UsageError(f"{label}: the {sensor} axes are in different units ({', '.join(units)}); "
                         f"rewrite them in one unit or give {flag}")
    return units[0]


def _found(names: Sequence[str], label: str) -> dict:
    """What the header's layout implies (empty when no layout is recognised)."""
    try:
        hit = recognise(names)
    except AmbiguousColumns as exc:
        raise UsageError(f"{label}: {exc}; name the columns with --accel X,Y,Z --mag X,Y,Z") from None
    if hit is None:
        return {}
    layout, cols = hit
    found = dict(layout=layout.name, axes=layout.axes, accel_sign=layout.accel_sign,
                 accel=cols["accel"][0], mag=cols["mag"][0], gyro=cols["gyro"][0] if "gyro" in cols else (),
                 accel_units=cols["accel"][1], mag_units=cols["mag"][1],
                 gyro_units=cols["gyro"][1] if "gyro" in cols else None)
    return found


def orient_layout(names: Sequence[str], *, frame: str = "ned", axes: str | None = None,
                  accel_sign: str | None = None, accel_units: str | None = None, mag_units: str | None = None,
                  accel: str | Sequence[str] | None = None, mag: str | Sequence[str] | None = None,
                  gyro: str | Sequence[str] | None = None, time: str | None = None,
                  continuous: bool = False, label: str = "input", **options) -> OrientSpec:
    """Recognise the input's layout from its header; flags given override what is recognised.

    Known layouts are in :data:`sensorframes.cli.layouts.LAYOUTS`. Any other header needs
    ``accel`` and ``mag`` (three names each), and raises a :class:`UsageError` listing the columns
    found otherwise. ``options`` are the method and magnetometer settings (:func:`method_options`).
    """
    out = sf.frame(frame)
    names = list(names)
    found = _found(names, label)
    accel_cols = split_names(accel, 3, "--accel") or found.get("accel")
    mag_cols = split_names(mag, 3, "--mag") or found.get("mag")
    if accel_cols is None or mag_cols is None:
        raise UsageError(
            f"{label}: unknown column layout; columns found: {', '.join(repr(n) for n in names)}.\n"
            "  Name the columns with --accel X,Y,Z --mag X,Y,Z (optionally --gyro X,Y,Z, --time NAME) and give\n"
            "  their convention with --axes (e.g. NWU) --accel-sign gravity|acceleration --accel-units g|m/s^2\n"
            "  --mag-units uT, or rename them to ax,ay,az,mx,my,mz (plain layout).")
    gyro_cols = split_names(gyro, 3, "--gyro") if gyro is not None else found.get("gyro", ())
    time = time if time is not None else time_column(names)
    for name in (*accel_cols, *mag_cols, *gyro_cols, *((time,) if time else ())):
        if name not in names:
            raise UsageError(f"{label}: no column {name!r}; columns found: {', '.join(repr(n) for n in names)}")
    spec_axes = (axes or found.get("axes") or out.axes).upper()
    try:
        sf.earth_axes(spec_axes)
    except ValueError as exc:  # bad --axes is bad usage (exit 2), not bad data
        raise UsageError(f"--axes: {exc}") from None
    sign = accel_sign or found.get("accel_sign") or out.accelerometer
    if sign not in ("gravity", "acceleration"):
        raise UsageError(f"--accel-sign must be gravity or acceleration, got {sign!r}")
    a_units = accel_units or (_one_unit(found["accel_units"], "accelerometer", "--accel-units", label)
                              if accel is None and "accel_units" in found else "g")
    m_units = mag_units or (_one_unit(found["mag_units"], "magnetometer", "--mag-units", label)
                            if mag is None and "mag_units" in found else "uT")
    if a_units not in ACCEL_UNITS:
        raise UsageError(f"accelerometer units {a_units!r} not known; give --accel-units {'|'.join(ACCEL_UNITS)}")
    if m_units not in MAG_UNITS:
        raise UsageError(f"magnetometer units {m_units!r} not known; give --mag-units {'|'.join(MAG_UNITS)}")
    layout = found.get("layout", "columns") if accel is None and mag is None else "columns"
    extra = method_options(names, tuple(gyro_cols), found, **options)
    return OrientSpec(accel=tuple(accel_cols), mag=tuple(mag_cols), gyro=tuple(gyro_cols), time=time,
                      axes=spec_axes, accel_sign=sign, accel_units=a_units, mag_units=m_units,
                      frame=out.name, continuous=continuous, layout=layout, **extra)


def method_options(names: Sequence[str], gyro: tuple[str, ...], found: dict, *, method: str | None = None,
                   gyro_units: str | None = None, rate_hz: float | None = None, lpf: float | None = None,
                   mag_cal: object = None, declination: float | None = None, location: str | None = None,
                   date: str | None = None) -> dict:
    """The ``OrientSpec`` fields of the method (default: VQF when the log has a gyroscope) and of the
    magnetometer (calibration, declination), checked against each other."""
    if method is None:
        method = "vqf" if gyro else "ecompass"
    if method not in METHODS:
        raise UsageError(f"--method must be one of {', '.join(METHODS)}, got {method!r}")
    if method != "ecompass" and not gyro:
        raise UsageError(f"--method {method} needs gyroscope columns; name them with --gyro X,Y,Z "
                         "(or use --method ecompass)")
    layout_units = found.get("gyro_units")
    if gyro_units is None:
        gyro_units = _one_unit(layout_units, "gyroscope", "--gyro-units", "input") if layout_units else None
    if method != "ecompass" and gyro_units not in ("deg/s", "rad/s"):
        raise UsageError("the gyroscope units are not known from the header: give --gyro-units deg/s|rad/s")
    if lpf is not None:
        if method != "ecompass":
            raise UsageError("--lpf smooths the eCompass output; it does not apply to --method vqf*")
        if not 0.0 < lpf <= 1.0:
            raise UsageError(f"--lpf takes a coefficient in (0, 1], got {lpf:g}")
    if rate_hz is not None and not (np.isfinite(rate_hz) and rate_hz > 0):
        raise UsageError(f"--rate takes a sample rate in Hz > 0, got {rate_hz:g}")
    if declination is not None and location is not None:
        raise UsageError("give either --declination DEG or --location LAT,LON with --date, not both")
    position = magnetic.position_columns(names) if declination is None and location is None else None
    if (location is not None or position) and date is None and declination is None:
        if location is not None:
            raise UsageError("--location needs --date YYYY-MM-DD (the field changes from year to year)")
        position = None  # latitude/longitude columns but no date: no true heading, said in the summary
    if date is not None:
        magnetic.parse_date(date)
    if isinstance(mag_cal, str) and mag_cal != "auto":
        mag_cal = magnetic.load(mag_cal)
    return dict(method=method, gyro_units=gyro_units or "deg/s", rate_hz=rate_hz, lpf=lpf, mag_cal=mag_cal,
                declination=declination, location=magnetic.parse_location(location) if location else None,
                date=date, position=position)


def last_valid(ang, valid: np.ndarray, previous):
    """``previous`` for the next chunk of a continuous trace: the last valid (roll, pitch, yaw)."""
    if valid.any():
        k = np.flatnonzero(valid)[-1]
        return (ang.roll[k], ang.pitch[k], ang.yaw[k])
    return previous


def readings(spec: OrientSpec, columns: dict[str, object], frame: sf.Frame):
    """(gyro or None, accel in g, mag in uT) of one chunk in ``frame``'s axes and accelerometer sign."""
    accel = np.stack([columns[c] for c in spec.accel], axis=-1)
    mag = np.stack([columns[c] for c in spec.mag], axis=-1)
    if spec.mag_cal is not None:
        mag = spec.mag_cal.apply(mag)  # in the log's own axes and units, as it was fitted
    if spec.accel_units != "g":
        accel = accel * ACCEL_UNITS[spec.accel_units]
    if spec.mag_units != "uT":
        mag = mag * MAG_UNITS[spec.mag_units]
    a = sf.convert_vector(accel, spec.axes, frame, "accelerometer", src_sign=spec.accel_sign)
    m = sf.convert_vector(mag, spec.axes, frame, "magnetometer")
    g = None
    if spec.method != "ecompass":
        g = sf.convert_vector(np.stack([columns[c] for c in spec.gyro], axis=-1), spec.axes, frame, "gyroscope")
    return g, a, m


def orient_chunk(spec: OrientSpec, columns: dict[str, object], state: OrientState | None = None):
    """Orientation of one chunk: (output columns dict, the state for the next chunk).

    ``valid`` is False on degenerate samples (all outputs NaN there): a degenerate eCompass sample,
    or for fusion a row with a non-finite reading. ``inclination`` is always the per-sample dip of
    the eCompass. ``state`` (an :class:`~sensorframes.cli.methods.OrientState`) carries the fusion
    and low-pass filters and the continuous traces from one chunk to the next.
    """
    state = state or OrientState()
    out_frame = sf.frame(spec.frame)
    g, a, m = readings(spec, columns, out_frame)
    R, inclination = out_frame.ecompass(a, m)
    if spec.method == "ecompass":
        q = ecompass_quaternions(spec, R, columns, state)
        valid = np.isfinite(inclination)  # ecompass makes every output of a degenerate sample NaN
        if spec.lpf:
            R = sf.matrix_from_quaternion(q)
    else:
        q, valid = fused_quaternions(spec, out_frame, g, a, m, columns, state)
        R = sf.matrix_from_quaternion(q)
    ang = out_frame.angles(R, continuous=spec.continuous, previous=state.previous)
    out: dict[str, object] = {name: columns[name] for name in spec.outputs}
    for name, v in zip(("roll", "pitch", "yaw", "compass", "tilt"), ang):
        out[name] = v
    out["inclination"] = np.asarray(inclination, dtype=np.float64)
    for k in range(4):
        out[f"q{k}"] = q[:, k]
    if spec.declination is not None or spec.position:
        d = spec.declination if spec.declination is not None else magnetic.wmm(
            columns[spec.position[0]], columns[spec.position[1]], 0.0, magnetic.parse_date(spec.date))
        out["declination"] = np.broadcast_to(np.asarray(d, dtype=np.float64), (len(q),)).copy()
        out["true_heading"] = magnetic.true_heading(ang.compass, out["declination"])
    out["valid"] = valid
    if spec.continuous:
        state.previous = last_valid(ang, valid, state.previous)
    return out, state


def prepare(spec: OrientSpec, reader) -> tuple[OrientSpec, list[str]]:
    """What must be known before the first chunk: ``--mag-cal auto`` fitted on a first pass over the
    file, a ``--location`` turned into its WMM2025 declination; and the summary lines saying so."""
    notes: list[str] = []
    if isinstance(spec.mag_cal, str):
        cal, notes = magnetic.auto(reader, spec)
        spec = dataclasses.replace(spec, mag_cal=cal)
    elif spec.mag_cal is not None:
        c = spec.mag_cal
        notes.append(f"magnetometer:    calibrated (--mag-cal FILE: model {c.model}, field {c.field:.2f} "
                     f"{c.units}, fit error {c.fit_error:.2f}%)")
    if needs_rate(spec):
        rate, line = read_rate(spec, reader)
        spec = dataclasses.replace(spec, rate_hz=rate)
        notes.append(f"sample rate:     {line}")
    declination, line = magnetic.resolve_declination(spec)
    if declination is not None:
        spec = dataclasses.replace(spec, declination=declination, location=None)
    notes.append("compass:         magnetic north (the horizontal field's direction)")
    if line:
        notes.append(line)
    elif spec.position:
        notes.append(f"true_heading:    compass + WMM2025 declination at the log's {spec.position[0]!r}, "
                     f"{spec.position[1]!r} on {spec.date}: true north")
    return spec, notes
