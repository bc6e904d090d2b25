"""``orient``: which columns to read and how (:class:`OrientSpec`), and one chunk's orientation.

Readings are converted from the input's convention (sensor axes, accelerometer sign, units) into
the output frame with :func:`sensorframes.convert_vector`; :meth:`sensorframes.Frame.ecompass`
gives the global->sensor matrix R and the inclination (deg), :meth:`sensorframes.Frame.angles`
roll, pitch, yaw, compass and tilt (deg), and :func:`sensorframes.quaternion_from_matrix` the
scalar-first quaternion (q0 >= 0).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np

import sensorframes as sf

from ..errors import DataError, UsageError
from ..readers.layouts import ACCEL_UNITS, MAG_UNITS, AmbiguousColumns, recognise, time_column, time_unit
from . import magnetic
from .methods import METHODS, OrientState, ecompass_quaternions, fused_quaternions, needs_rate, read_rate

ORIENT_COLUMNS = ("roll", "pitch", "yaw", "compass", "tilt", "inclination", "q0", "q1", "q2", "q3", "valid")
"""The columns ``orient`` computes, after the pass-through time and gyroscope columns."""


@dataclasses.dataclass(frozen=True)
class OrientSpec:
    """What ``orient`` reads and how: columns, the input's convention, the output frame.

    ``axes`` (e.g. ``"NWU"``) and ``accel_sign`` (``"gravity"`` or ``"acceleration"``) describe the
    input readings; ``frame`` (a name in :data:`sensorframes.FRAMES`) is the output system.
    ``mag_axes`` is the signed permutation putting the magnetometer in the accelerometer's axes
    (``"y,x,-z"``: mx', my', mz' = my, mx, -mz; see :func:`apply_mag_axes`), ``time_units`` the time
    column's unit when known, ``notes`` what was told from the data, merged or warned about.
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
    mag_axes: str = "x,y,z"
    time_units: str | None = None
    notes: tuple[str, ...] = ()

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
        mag = "unknown units" if self.mag_units == "unknown" else self.mag_units
        return (f"{self.layout} layout, axes {self.axes}, accelerometer {self.accel_sign}-positive in "
                f"{self.accel_units}, magnetometer in {mag}{gyro} -> frame {self.frame}")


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


def _found(names: Sequence[str], label: str, named: bool = False) -> dict:
    """What the header's layout implies (empty when no layout is recognised); ``named``: the flags
    name the accelerometer and magnetometer columns, so an ambiguous layout does not matter."""
    try:
        hit = recognise(names)
    except AmbiguousColumns as exc:
        if named:
            return {}
        raise UsageError(f"{label}: {exc}; name the columns with --accel X,Y,Z --mag X,Y,Z") from None
    if hit is None:
        return {}
    layout, cols = hit
    found = dict(layout=layout.name, axes=layout.axes, accel_sign=layout.accel_sign, mag_axes=layout.mag_axes,
                 accel=cols["accel"][0], mag=cols["mag"][0], gyro=cols["gyro"][0] if "gyro" in cols else (),
                 accel_units=cols["accel"][1], mag_units=cols["mag"][1],
                 gyro_units=cols["gyro"][1] if "gyro" in cols else None)
    return found


def apply_mag_axes(mag: np.ndarray, spec: OrientSpec) -> np.ndarray:
    """(n, 3) magnetometer rows in the accelerometer's axes: ``spec.mag_axes`` "y,x,-z" gives
    (my, mx, -mz); "x,y,z" returns ``mag`` itself."""
    if spec.mag_axes.replace(" ", "") == "x,y,z":
        return mag
    return mag @ sf.inspection.remap_matrix(spec.mag_axes).T


def _check_mag_axes(text: str) -> str:
    try:
        sf.inspection.remap_matrix(text)
    except ValueError as exc:
        raise UsageError(f"--mag-axes: {exc}") from None
    return ",".join(p.strip().lower().lstrip("+") for p in text.split(","))


def _header_unit(found: dict, key: str, sensor: str, flag: str, label: str, named_by_flag: bool) -> str | None:
    """The unit the header states for a sensor (None: it states none, or the columns came from flags)."""
    if named_by_flag or key not in found or not any(found[key]):
        return None
    if not all(found[key]):
        raise UsageError(f"{label}: only some {sensor} columns name a unit ({', '.join(found[key])}); give {flag}")
    return _one_unit(found[key], sensor, flag, label)


def _settle(what: str, given, implied, told: tuple, flag: str, choices: str, state: dict):
    """One convention: the flag, else what the layout implies, else the data's finding when strong.

    ``told`` is (value, confidence, why) from the data, or None without evidence. A flag or an implied
    value that the data contradicts gets a warning; what nothing settles goes to ``state["unknown"]``.
    """
    value, conf, why = told if told is not None else (None, 0.0, "")
    if given is None and implied is not None and value is not None and value != implied \
            and conf >= sf.inspection.STRONG:  # the header or layout is wrong about this file: not ours to pick
        state["unknown"].append(f"{what}: the layout or header says {implied}, the data say {value} ({why}; "
                                f"confidence {conf:.2f}): give {flag} {choices}")
        return None
    if given is not None or implied is not None:
        chosen = given if given is not None else implied
        if value is not None and value != chosen and conf >= 0.5:
            source = f"{flag} {chosen}" if given is not None else f"the layout's {chosen}"
            state["warnings"].append(f"{what}: {source}, but the data suggest {value} ({why}; confidence {conf:.2f})")
        return chosen
    if value is not None and conf >= sf.inspection.STRONG:
        state["notes"].append(f"{what} told from the data: {value} ({why}; confidence {conf:.2f})")
        return value
    state["unknown"].append(f"{what} ({why or 'no evidence read'}): give {flag} {choices}")
    return None


def orient_layout(names: Sequence[str], *, frame: str = "ned", axes: str | None = None,
                  accel_sign: str | None = None, accel_units: str | None = None, mag_units: str | None = None,
                  accel: str | Sequence[str] | None = None, mag: str | Sequence[str] | None = None,
                  gyro: str | Sequence[str] | None = None, time: str | None = None,
                  continuous: bool = False, label: str = "input", mag_axes: str | None = None,
                  time_units: str | None = None, evidence: Callable | None = None,
                  notes: Sequence[str] = (), gyro_units: str | None = None, **options) -> OrientSpec:
    """Recognise the input's layout from its header; flags given override what is recognised.

    Known layouts are in :data:`sensorframes.readers.layouts.LAYOUTS`. Any other header needs
    ``accel`` and ``mag`` (three names each), and raises a :class:`UsageError` listing the columns
    found otherwise. ``options`` are the method and magnetometer settings (:func:`method_options`).
    Conventions neither given nor implied by the layout (units, accelerometer sign,
    magnetometer axes) are taken from ``evidence(accel, mag, gyro, time, mag_axes)`` (a
    :class:`~sensorframes.cli.inspect.Evidence`, from the log's data) when it is strong, and named in
    ``notes``; otherwise a :class:`DataError` names each one and the flag that settles it. Without
    ``axes`` the sensor axes are the output frame's own (a labelling, not a guess).
    """
    out = sf.frame(frame)
    names = list(names)
    found = _found(names, label, named=accel is not None and mag is not None)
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
    except ValueError as exc:  # a bad --axes is bad usage (exit 2), not bad data
        raise UsageError(f"--axes: {exc}") from None
    if accel_sign is not None and accel_sign not in ("gravity", "acceleration"):
        raise UsageError(f"--accel-sign must be gravity or acceleration, got {accel_sign!r}")
    for given, known, flag in ((accel_units, ACCEL_UNITS, "--accel-units"), (mag_units, MAG_UNITS, "--mag-units")):
        if given is not None and given not in known:
            raise UsageError(f"{flag}: {given!r} not known; give {flag} {'|'.join(known)}")
    header_a = _header_unit(found, "accel_units", "accelerometer", "--accel-units", label, accel is not None)
    header_m = _header_unit(found, "mag_units", "magnetometer", "--mag-units", label, mag is not None)
    for unit, known, flag in ((header_a, ACCEL_UNITS, "--accel-units"), (header_m, MAG_UNITS, "--mag-units")):
        if unit is not None and unit not in known:
            raise UsageError(f"{label}: units {unit!r} not known; give {flag} {'|'.join(known)}")
    given_axes = _check_mag_axes(mag_axes) if mag_axes is not None else None
    implied_axes = None if accel is not None or mag is not None else found.get("mag_axes")
    method = options.pop("method", None) or ("vqf" if gyro_cols else "ecompass")
    ev = None
    if evidence is not None:  # the gyroscope's units matter to fusion only (and cost most of the inspection)
        fused_gyro = tuple(gyro_cols) if method != "ecompass" else ()
        ev = evidence(tuple(accel_cols), tuple(mag_cols), fused_gyro, time, given_axes or implied_axes)
    state: dict = {"notes": list(notes), "warnings": [], "unknown": []}
    a_units = _settle("accelerometer units", accel_units, header_a, ev and ev.accel_units, "--accel-units",
                      "|".join(ACCEL_UNITS), state)
    unit_state: dict = {"notes": state["notes"], "warnings": state["warnings"], "unknown": []}
    m_units = _settle("magnetometer units", mag_units, header_m, ev and ev.mag_units, "--mag-units",
                      "|".join(MAG_UNITS), unit_state)
    if unit_state["unknown"] and options.get("mag_cal") is None:
        # the orientation reads only the field's direction: its units cannot change the answer
        m_units = "unknown"
        state["notes"].append("magnetometer units: not known from the header or the data; the orientation "
                              "does not depend on them (--mag-units to state them)")
    else:
        state["unknown"] += unit_state["unknown"]
    told_axes = ev and ev.mag_axes
    if given_axes is None and implied_axes is None and axes is not None and not (
            told_axes and told_axes[0] is not None and told_axes[1] >= sf.inspection.STRONG):
        # --axes labels the log's sensors; what the data cannot tell about the magnetometer follows it
        m_axes = "x,y,z"
        state["notes"].append("magnetometer axes: the accelerometer's (--axes labels every sensor; "
                              "--mag-axes for one that is not aligned)")
    else:
        m_axes = _settle("magnetometer axes", given_axes, implied_axes, told_axes, "--mag-axes",
                         "x,y,z (aligned) or e.g. y,x,-z", state)
    implied_sign = found.get("accel_sign") if axes is None else None
    sign = _settle("accelerometer sign", accel_sign, implied_sign, ev and ev.accel_sign, "--accel-sign",
                   "gravity|acceleration", state)
    if method != "ecompass" and gyro_cols:  # fusion needs the gyroscope's units: never assumed
        header_g = _header_unit(found, "gyro_units", "gyroscope", "--gyro-units", label, gyro is not None)
        gyro_units = _settle("gyroscope units", gyro_units, header_g, ev and ev.gyro_units, "--gyro-units",
                             "deg/s|rad/s", state)
    if state["unknown"]:
        raise DataError(f"{label}: cannot tell from the data (or the layout) what orient needs:\n  "
                        + "\n  ".join(state["unknown"]))
    t_units = time_units or (ev.time_units if ev is not None else None) or time_unit(time)
    layout = found.get("layout", "columns") if accel is None and mag is None else "columns"
    extra = method_options(names, tuple(gyro_cols), method=method, gyro_units=gyro_units, **options)
    return OrientSpec(accel=tuple(accel_cols), mag=tuple(mag_cols), gyro=tuple(gyro_cols), time=time,
                      axes=spec_axes, accel_sign=sign, accel_units=a_units, mag_units=m_units,
                      frame=out.name, continuous=continuous, layout=layout, mag_axes=m_axes, time_units=t_units,
                      notes=tuple(state["notes"]) + tuple(f"warning: {w}" for w in state["warnings"]), **extra)


def method_options(names: Sequence[str], gyro: tuple[str, ...], *, method: str | None = None,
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
    if method != "ecompass" and gyro_units not in ("deg/s", "rad/s"):
        raise UsageError("the gyroscope units are not known from the header: give --gyro-units deg/s|rad/s")
    if lpf is not None:
        if method != "ecompass":
            raise UsageError("--lpf smooths the eCompass output; it does not apply to --method vqf*")
        if not 0.0 < lpf <= 1.0:
            raise UsageError(f"--lpf takes a coefficient in (0, 1], got {lpf:g}")
    if rate_hz is not None and not (np.isfinite(rate_hz) and rate_hz > 0):
        raise UsageError(f"--rate takes a sample rate in Hz > 0, got {rate_hz:g}")
    # --location also tells the magnetic hemisphere (the accelerometer's sign); a given --declination wins
    position = magnetic.position_columns(names) if declination is None and location is None else None
    if position and date is None:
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
    if spec.mag_units not in ("uT", "unknown"):  # unknown units: the direction is all the eCompass and VQF read
        mag = mag * MAG_UNITS[spec.mag_units]
    mag = apply_mag_axes(mag, spec)  # --mag-axes: the magnetometer in the accelerometer's axes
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
