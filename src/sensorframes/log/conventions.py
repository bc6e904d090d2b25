"""What a log means: its columns and each sensor's convention, settled once, with where each came from.

Three inputs meet here: what the caller gives (:class:`Given`: command-line flags or keywords of
:func:`sensorframes.read_log`), what the layout and the log's own metadata say (:class:`LayoutFacts`,
from a reader), and what the data show (an :class:`~sensorframes.inspection.inspect.Inspection` of a sample of
rows). :func:`settle_conventions` applies the rule of :mod:`sensorframes.log.settle` to each fact and
returns :class:`LogConventions`, or raises :class:`~sensorframes.log.settle.Unsettled` naming every
parameter still needed (:func:`~sensorframes.log.settle.spell` names each as the interface does). NumPy only.
"""

from __future__ import annotations

import dataclasses
import datetime
import warnings
from collections.abc import Mapping

import numpy as np

from ..frames import earth_axes
from ..inspection import inspect as inspection
from ..units import ACCELERATION, ANGULAR_RATE, MAGNETIC_FIELD, TIME
from . import fieldcheck
from .fieldcheck import model_field
from .settle import CONTRADICTS, Missing, Note, Origin, Settled, Settler, Told, info, spell, warning

SIGNS = ("gravity", "acceleration")
"""Accelerometer sign conventions, as ``Frame.accelerometer``: gravity-positive (a still sensor reads +1 g
along the axis pointing down) or acceleration-positive (+1 g along the axis pointing up)."""


@dataclasses.dataclass(frozen=True)
class Given:
    """What the caller states about a log (None: not stated). Column names and conventions.

    ``axes`` are the sensor axes' letters (e.g. ``"NWU"``), ``mag_axes`` the signed permutation
    putting the magnetometer in the accelerometer's axes (``"y,x,-z"``), ``location`` (latitude,
    longitude in degrees, altitude in km), ``date`` the day of the recording.
    """

    accel: tuple[str, str, str] | None = None
    gyro: tuple[str, str, str] | None = None
    mag: tuple[str, str, str] | None = None
    time: str | None = None
    axes: str | None = None
    accel_sign: str | None = None
    accel_units: str | None = None
    gyro_units: str | None = None
    mag_units: str | None = None
    mag_axes: str | None = None
    time_units: str | None = None
    location: tuple[float, float, float] | None = None
    date: datetime.date | None = None


@dataclasses.dataclass(frozen=True)
class LayoutFacts:
    """What a log's layout (or format) and its own metadata say about it.

    ``columns`` maps the sensor keys ``accel``, ``gyro``, ``mag`` (and ``quat``: the device's own
    orientation) to column names; ``units`` each sensor's unit as stated (canonical names of
    :mod:`sensorframes.units`; absent: not stated); ``axes``, ``accel_sign`` and ``mag_axes`` the
    convention the layout documents (None: not stated); ``position`` the latitude and longitude
    columns; ``location`` a position the log's metadata give (latitude, longitude in degrees: Sensor
    Logger's Location.csv, a ULog's GPS topic); ``date`` the day of the recording its metadata give
    (UTC), ``date_column`` a text column of date-times whose first value gives it.

    ``from_metadata`` names the facts the log's own metadata state rather than its layout, with
    where it says so (e.g. ``{"accel_sign": "Metadata.csv: platform android"}``: settled with
    :attr:`~sensorframes.log.settle.Origin.METADATA`); ``evidence`` what the format's own data tell
    (e.g. ``{"accel_sign": Told(...)}`` from a device's own orientation column), weighed like the
    evidence of a sample's inspection.
    """

    name: str
    columns: Mapping[str, tuple[str, ...]]
    units: Mapping[str, str] = dataclasses.field(default_factory=dict)
    axes: str | None = None
    accel_sign: str | None = None
    mag_axes: str | None = "x,y,z"
    time: str | None = None
    time_unit: str | None = None
    position: tuple[str, str] | None = None
    location: tuple[float, float] | None = None
    date: datetime.date | None = None
    date_column: str | None = None
    from_metadata: Mapping[str, str] = dataclasses.field(default_factory=dict)
    evidence: Mapping[str, Told] = dataclasses.field(default_factory=dict)
    notes: tuple[Note, ...] = ()


@dataclasses.dataclass(frozen=True)
class SensorConvention:
    """One sensor: its columns (x, y, z in the log), units and, for the accelerometer its sign, for
    the magnetometer its arrangement (the signed permutation into the accelerometer's axes)."""

    columns: tuple[str, str, str]
    units: Settled[str] | None  # None: not settled (only an eCompass run's gyroscope, passed through as read)
    sign: Settled[str] | None = None
    arrangement: Settled[str] | None = None


@dataclasses.dataclass(frozen=True)
class LogConventions:
    """Everything a log's numbers mean, settled, each fact with its :class:`~sensorframes.log.settle.Origin`.

    ``axes``: the letters of the sensor axes (every sensor of the log, the magnetometer after its
    arrangement); ``time``: the time column and its unit (``time_unit`` None: not known);
    ``position``: (latitude, longitude, altitude km) when a flag or the metadata give one place,
    ``position_columns`` when the log has per-row GPS columns; ``hemisphere`` the magnetic hemisphere
    the accelerometer sign rests on; ``notes`` what was told from the data or warned about.
    """

    layout: str
    axes: Settled[str] | None
    accel: SensorConvention
    gyro: SensorConvention | None = None
    mag: SensorConvention | None = None
    time: str | None = None
    time_unit: Settled[str] | None = None
    quat: tuple[str, ...] | None = None
    position: Settled[tuple[float, float, float]] | None = None
    position_columns: tuple[str, str] | None = None
    date: Settled[datetime.date] | None = None
    hemisphere: Settled[str] | None = None
    notes: tuple[Note, ...] = ()

    @property
    def warnings(self) -> tuple[Note, ...]:
        return tuple(n for n in self.notes if n.is_warning)

    def field_model(self) -> tuple[float, float, str] | None:
        """The field model where the log was recorded, on its date (today without one): (inclination deg,
        positive down; total intensity uT; the model's name), or None without a place or a model (see
        :func:`sensorframes.log.fieldcheck.model_field`): the reference a magnetometer's evidence compares with."""
        if self.position is None:
            return None
        lat, lon = self.position.value[:2]
        return model_field(lat, lon, self.date.value if self.date is not None else None)

    def to_magnetometer_axes(self, v: np.ndarray) -> np.ndarray:
        """``v`` (..., 3), in the accelerometer's axes, turned into the magnetometer's raw axes (the inverse
        of its arrangement): where a magnetometer calibration lives, with the other sensors beside it."""
        return inspection.remap_axes(v, inspection.inverse_remap(self.mag.arrangement.value))

    def describe(self) -> str:
        """One line: layout, axes, the accelerometer's sign and units, the magnetometer's units."""
        a, m, g = self.accel, self.mag, self.gyro
        mag = ", no magnetometer" if m is None else ", magnetometer in " + (
            "unknown units" if m.units.value == "unknown" else m.units.value)
        gyro = "" if g is None else (f", gyroscope in {g.units.value}" if g.units is not None
                                     else ", gyroscope units not settled (its columns are passed through)")
        axes = self.axes.value if self.axes is not None else "not stated"
        return (f"{self.layout} layout, axes {axes}, accelerometer {a.sign.value}-positive in "
                f"{a.units.value}{mag}{gyro}")


def _told_accel(insp: inspection.Inspection, hemisphere_why: str) -> tuple[Told | None, Told | None]:
    a = insp.accelerometer
    if a is None:
        return None, None
    norm = a.evidence.get("norm_at_rest")
    units = Told(a.units, a.units_confidence, a.evidence.get("reason") or f"|a| at rest {norm:.4g}")
    return units, sign_told(a, hemisphere_why)


def sign_told(found, hemisphere_why: str) -> Told:
    """The accelerometer sign an :class:`~sensorframes.inspection.inspect.AccelFinding` tells, with its evidence."""
    ev = found.evidence.get("sign", {})
    if found.sign is None:
        return Told(None, 0.0, ev.get("reason", "no magnetometer"))
    return Told(found.sign, found.sign_confidence,
                f"median cos(a, m) {ev['median_cos_accel_mag']:.2f}; magnetic hemisphere {hemisphere_why}")


def _told_mag(insp: inspection.Inspection) -> tuple[Told | None, Told | None]:
    m = insp.magnetometer
    if m is None:
        return None, None
    strength = m.evidence.get("units", {}).get("field_strength")
    units = Told(m.units, m.units_confidence, m.evidence.get("units", {}).get("reason") or f"|m| {strength:.4g}")
    rm = m.evidence.get("remap", {})
    arrangement = Told(m.remap, m.remap_confidence, rm.get("reason") or
                       f"dip spread {rm.get('best_dip_spread_deg', float('nan')):.2f} deg vs "
                       f"{rm.get('second_dip_spread_deg', float('nan')):.2f} deg for {rm.get('second')}")
    return units, arrangement


def _told_gyro(insp: inspection.Inspection) -> Told | None:
    g = insp.gyroscope
    if g is None:
        return None
    scale = f"{g.scale:.4g} rad/s per unit" if g.scale is not None else "no fit"
    return Told(g.units, g.confidence, g.evidence.get("reason") or f"gravity turns at {scale}")


def check_axes(text: str) -> str:
    """Axis letters in upper case, refused (ValueError) unless a right-handed set (``earth_axes``)."""
    earth_axes(text.upper())
    return text.upper()


def check_arrangement(text: str) -> str:
    """A magnetometer arrangement (``"y,x,-z"``) in its canonical spelling; ValueError when not a
    signed permutation of x, y, z."""
    inspection.remap_matrix(text)
    return ",".join(p.strip().lower().lstrip("+") for p in text.split(","))


def _choice(given: str | None, known, parameter: str) -> str | None:
    if given is not None and given not in known:
        raise ValueError(f"{spell(parameter)}: {given!r} not known; give {spell(parameter)} {'|'.join(known)}")
    return given


@dataclasses.dataclass(frozen=True)
class Sample:
    """The first rows of a log, as NumPy arrays by column name (the time column int64 when exact)."""

    columns: Mapping[str, np.ndarray]
    rows: int
    complete: bool

    def stack(self, names) -> np.ndarray | None:
        return None if not names else np.stack([np.asarray(self.columns[n], dtype=np.float64) for n in names], -1)


def hemisphere_of(location: tuple[float, float] | None, source: str) -> tuple[str | None, str]:
    """("north" | "south" | None, how it was told) for a (lat, lon) in degrees: from the field model's
    inclination there (WMM2025, else IGRF-14; the one installed is named), else the latitude's sign where
    |latitude| >= 30."""
    if location is None:
        return None, f"not given: northern magnetic hemisphere assumed (give {spell('location')} LAT,LON)"
    lat, lon = location
    found = model_field(lat, lon, None)
    if found is None:
        if abs(lat) >= 30:
            return ("north" if lat > 0 else "south"), f"{source} latitude {lat:.4g} (far from the magnetic equator)"
        return None, (f"{source} latitude {lat:.4g} is near the magnetic equator and the geomag extra is not "
                      'installed (pip install "sensorframes[geomag]")')
    incl = found[0]
    if abs(incl) >= 5:  # the inclination's sign moves by years only within a few degrees of the magnetic equator
        where = f"{source} ({lat:.4g}, {lon:.4g})"
        return ("north" if incl > 0 else "south"), f"{where}: {found[2]} inclination {incl:.1f} deg"
    return None, f"{source} ({lat:.4g}, {lon:.4g}) is on the magnetic equator (inclination {incl:.1f} deg)"


def place_of(given: Given, facts: LayoutFacts, sample: Sample | None) -> tuple[Settled | None, tuple | None]:
    """Where the log was recorded: (a settled (lat, lon, alt km) or None, the per-row GPS columns or None)."""
    if given.location is not None:
        return Settled(tuple(given.location), Origin.FLAG, spell("location")), facts.position
    if facts.location is not None:
        lat, lon = facts.location[:2]
        why = facts.from_metadata.get("location", "the log's own location")
        return Settled((lat, lon, 0.0), Origin.METADATA, why), facts.position
    if facts.position is not None and sample is not None:
        lat, lon = (np.asarray(sample.columns[c], dtype=float) for c in facts.position)
        ok = np.isfinite(lat) & np.isfinite(lon) & (np.abs(lat) <= 90) & ~((lat == 0) & (lon == 0))
        if ok.any():  # (0, 0): a logger's placeholder before the first fix
            where = (float(np.median(lat[ok])), float(np.median(lon[ok])), 0.0)
            return Settled(where, Origin.METADATA, "GPS columns " + ",".join(facts.position)), facts.position
    return None, facts.position


def _inspect(facts: LayoutFacts, cols: dict, sample: Sample, hemisphere: str | None, time_unit: str | None):
    time = sample.columns.get(cols["time"]) if cols["time"] else None
    if time is not None and (len(time) < 3 or time.dtype.kind not in "iuf"):
        time = None
    with warnings.catch_warnings():  # empty-slice means of samples with nothing finite: reported as undetermined
        warnings.simplefilter("ignore", RuntimeWarning)
        return inspection.inspect_arrays(time, sample.stack(cols["accel"]), sample.stack(cols["gyro"]),
                                         sample.stack(cols["mag"]), hemisphere=hemisphere, time_unit=time_unit)


def _columns(facts: LayoutFacts, given: Given, fused: bool) -> dict:
    gyro = given.gyro if given.gyro is not None else facts.columns.get("gyro")
    return {"accel": given.accel or facts.columns.get("accel"), "mag": given.mag or facts.columns.get("mag"),
            "gyro": tuple(gyro) if gyro and fused else None, "all_gyro": tuple(gyro) if gyro else None,
            "time": given.time if given.time is not None else facts.time}


NOTHING = inspection.Inspection(0, None)
"""The inspection of no data: every fact undetermined."""

AXES_CHOICES = "LETTERS (the device's x, y, z as earth directions when at rest: a phone is ENU, x-io NWU)"
"""What the ``axes`` parameter takes, as refusals name it."""


def _axes(settler: Settler, given: Given, facts: LayoutFacts, needed: bool) -> Settled | None:
    """The sensor axes: a flag, else a layout that states them; never assumed (missing when needed)."""
    if given.axes is not None:
        return Settled(check_axes(given.axes), Origin.FLAG, spell("axes"))
    if facts.axes is not None:
        origin = Origin.METADATA if "axes" in facts.from_metadata else Origin.LAYOUT
        return Settled(facts.axes, origin, facts.from_metadata.get("axes", f"the {facts.name} layout"))
    if needed:
        why = ("the columns are named by flags" if facts.name == "columns"
               else f"the {facts.name} layout names the columns, not the device's axes")
        settler.missing.append(Missing("sensor axes", why, "axes", AXES_CHOICES))
    return None


def _told_sign(settler: Settler, facts: LayoutFacts, dip: Told | None) -> Told | None:
    """The stronger of the dip's evidence and the format's own (``facts.evidence``), warning when the
    other one contradicts it."""
    own = facts.evidence.get("accel_sign")
    told = [t for t in (own, dip) if t is not None and t.value is not None]
    if not told:
        return dip
    best = max(told, key=lambda t: t.confidence)
    for other in told:
        if other.value != best.value and other.confidence >= CONTRADICTS:
            settler.notes.append(warning(f"accelerometer sign: {best.why} says {best.value}, but {other.why} says "
                                         f"{other.value} (confidence {other.confidence:.2f})", "accel_sign"))
    return best


def _with_why(fact: Settled | None, facts: LayoutFacts, key: str) -> Settled | None:
    """A fact the layout or metadata implied, with where it was said."""
    if fact is None or fact.origin not in (Origin.LAYOUT, Origin.METADATA) or fact.why:
        return fact
    return dataclasses.replace(fact, why=facts.from_metadata.get(key, f"the {facts.name} layout"))


def date_of(given: Given, facts: LayoutFacts, sample: Sample | None, time_unit: Settled | None,
            insp: inspection.Inspection) -> Settled | None:
    """The day of the recording: the given ``date``, else the metadata's, else the first value of a date-time
    column, else the first stamp of an epoch time base (UTC)."""
    if given.date is not None:
        return Settled(given.date, Origin.FLAG, spell("date"))
    if facts.date is not None:
        return Settled(facts.date, Origin.METADATA, facts.from_metadata.get("date", "the log's metadata"))
    if sample is not None and facts.date_column in sample.columns:
        found = _first_date(sample.columns[facts.date_column])
        if found is not None:
            return Settled(found, Origin.METADATA, f"the first value of {facts.date_column!r}")
    t = insp.time
    if sample is None or t is None or t.base != "epoch" or time_unit is None:
        return None
    stamps = sample.columns.get(facts.time) if facts.time else None
    if stamps is None or stamps.dtype.kind not in "iuf" or not len(stamps):
        return None
    first = stamps[np.isfinite(stamps)][:1] if stamps.dtype.kind == "f" else stamps[:1]
    if not len(first):
        return None
    ns = int(first[0]) * int(TIME.factor(time_unit.value, "ns")) if stamps.dtype.kind in "iu" else \
        float(first[0]) * TIME.factor(time_unit.value, "ns")
    when = datetime.datetime.fromtimestamp(ns / 1e9, tz=datetime.timezone.utc).date()
    return Settled(when, Origin.METADATA, f"the first time stamp ({time_unit.value} since the Unix epoch, UTC)")


def _first_date(values) -> datetime.date | None:
    for v in np.asarray(values, dtype=object)[:10]:
        text = str(v).strip()[:10]
        try:
            return datetime.date.fromisoformat(text)
        except ValueError:
            continue
    return None


def settle_conventions(facts: LayoutFacts, given: Given, sample: Sample | None, *, label: str = "input",
                       fused: bool = True, mag_units_needed: bool = False, axes_needed: bool = True,
                       what: str = "orient") -> LogConventions:
    """The settled conventions of a log (see the module notes), or :class:`~sensorframes.log.settle.Unsettled`.

    Parameters
    ----------
    facts, given : what the layout and metadata say, what the caller states.
    sample : the first rows, for the data's evidence (None: the flags and the layout alone).
    fused : the gyroscope is read (its units are then settled too).
    mag_units_needed : the magnetometer's units matter (a calibration is applied); otherwise units
        nothing tells are ``"unknown"`` (the orientation reads only the field's direction).
    axes_needed : the sensor axes matter (they always do for an orientation); they come from a flag
        or a layout that states them, never from a default.
    """
    for value, known, parameter in ((given.accel_units, ACCELERATION.units, "accel_units"),
                                    (given.mag_units, MAGNETIC_FIELD.units, "mag_units"),
                                    (given.gyro_units, ANGULAR_RATE.units, "gyro_units"),
                                    (given.accel_sign, SIGNS, "accel_sign")):
        _choice(value, known, parameter)
    cols = _columns(facts, given, fused)
    settler = Settler(facts.notes)
    axes = _axes(settler, given, facts, axes_needed)
    given_arrangement = check_arrangement(given.mag_axes) if given.mag_axes is not None else None
    implied_arrangement = None if given.accel is not None or given.mag is not None else facts.mag_axes
    arrangement_hint = given_arrangement or implied_arrangement
    place, position_columns = place_of(given, facts, sample)
    hemisphere, hemisphere_why = hemisphere_of(place.value[:2] if place else None,
                                              place.why if place else "")
    insp = _inspect(facts, cols, sample, hemisphere, given.time_units or facts.time_unit) if sample else NOTHING
    told_a_units, told_sign = _told_accel(insp, hemisphere_why)
    if arrangement_hint is not None and insp.accelerometer is not None and cols["mag"]:
        raw = inspection.remap_axes(sample.stack(cols["mag"]), arrangement_hint)
        told_sign = sign_told(inspection.infer_accelerometer(sample.stack(cols["accel"]), raw,
                                                             hemisphere=hemisphere), hemisphere_why)
    told_sign = _told_sign(settler, facts, told_sign)
    header = {s: u for s, u in facts.units.items() if getattr(given, s, None) is None}
    a_units = settler.settle("accelerometer units", "accel_units", "|".join(ACCELERATION.units),
                             given=given.accel_units, implied=header.get("accel"), told=told_a_units)
    m_units = arrangement = None
    if cols["mag"]:
        told_m_units, told_arrangement = _told_mag(insp)
        m_units = _mag_units(settler, given, header, told_m_units, mag_units_needed)
        arrangement = _arrangement(settler, given, given_arrangement, implied_arrangement, told_arrangement)
    meta_sign = "accel_sign" in facts.from_metadata
    sign = settler.settle("accelerometer sign", "accel_sign", "|".join(SIGNS), given=given.accel_sign,
                          implied=facts.accel_sign if given.axes is None or meta_sign else None,
                          implied_origin=Origin.METADATA if meta_sign else Origin.LAYOUT, told=told_sign)
    g_units = None
    if cols["all_gyro"]:  # read by fusion: required; else (the eCompass does not read it) settled by a flag or
        # the layout, never guessed, for what else reads it (a magnetometer calibration's gyroscope evidence)
        fused_gyro = bool(cols["gyro"])
        g_units = settler.settle("gyroscope units", "gyro_units", "|".join(ANGULAR_RATE.units),
                                 given=given.gyro_units, implied=header.get("gyro"),
                                 told=_told_gyro(insp) if fused_gyro else None, required=fused_gyro)
    t = insp.time
    t_unit = settler.settle("time units", "time_units", "s|ms|us|ns", given=given.time_units,
                            implied=facts.time_unit,
                            told=Told(t.unit, t.confidence, t.evidence.get("reason", "")) if t is not None else None,
                            required=False) if cols["time"] else None
    settler.refuse(label, what)
    gyro_cols = cols["gyro"] or cols["all_gyro"]
    date = date_of(given, facts, sample, t_unit, insp)
    if place is not None and sample is not None and cols["mag"] and sign is not None and arrangement is not None:
        settler.notes += field_notes(sample, cols, sign.value, arrangement.value, m_units.value, place, date)
    return LogConventions(
        layout=facts.name if given.accel is None and given.mag is None else "columns", axes=axes,
        accel=SensorConvention(tuple(cols["accel"]), _with_why(a_units, facts, "units"),
                               sign=_with_why(sign, facts, "accel_sign")),
        gyro=SensorConvention(tuple(gyro_cols), g_units) if gyro_cols else None,
        mag=SensorConvention(tuple(cols["mag"]), m_units, arrangement=arrangement) if cols["mag"] else None,
        time=cols["time"], time_unit=t_unit, quat=facts.columns.get("quat"), position=place,
        position_columns=position_columns, date=date,
        hemisphere=Settled(hemisphere, place.origin if place else Origin.RULE, hemisphere_why) if hemisphere
        else None, notes=tuple(settler.notes))


def field_notes(sample: Sample, cols: dict, sign: str, arrangement: str, units: str, place: Settled,
                date: Settled | None) -> list[Note]:
    """The magnetometer against the field model where the log was recorded
    (:func:`sensorframes.log.fieldcheck.check`): a warning when they disagree grossly, else an info line."""

    mag = inspection.remap_axes(sample.stack(cols["mag"]), arrangement)
    to_ut = MAGNETIC_FIELD.factor(units, "uT") if units in MAGNETIC_FIELD.units else None
    found = fieldcheck.check(sample.stack(cols["accel"]), mag, sign, to_ut, *place.value[:2],
                             date.value if date else None)
    if found is None:
        return []
    where = f"at ({place.value[0]:.4g}, {place.value[1]:.4g}; {place.why})"
    if found.suspect:
        return [warning(f"magnetometer: {found.describe()} {where}: {found.why}; the heading rests on a disturbed, "
                        f"uncalibrated or misarranged magnetometer ({spell('mag_cal')} auto, {spell('mag_axes')})",
                        "mag_cal")]
    return [info(f"magnetometer: {found.describe()} {where}: consistent with the Earth's field")]


def _arrangement(settler: Settler, given: Given, given_arrangement, implied_arrangement,
                 told: Told | None) -> Settled | None:
    """The magnetometer's axes arrangement: a flag, the layout, strong evidence; with ``axes`` (which
    labels every sensor) the accelerometer's own unless the data say otherwise."""
    if given_arrangement is None and implied_arrangement is None and given.axes is not None and not (
            told and told.value is not None and told.confidence >= inspection.STRONG):
        every = f"{spell('axes')} labels every sensor; {spell('mag_axes')} for one that is not aligned"
        settler.notes.append(info(f"magnetometer axes: the accelerometer's ({every})", "mag_axes"))
        return Settled("x,y,z", Origin.FLAG, every)
    return settler.settle("magnetometer axes", "mag_axes", "x,y,z (aligned) or e.g. y,x,-z",
                          given=given_arrangement, implied=implied_arrangement, told=told)


def _mag_units(settler: Settler, given: Given, header: dict, told: Told | None, needed: bool) -> Settled:
    """The magnetometer's units; when nothing tells them and nothing needs them, ``"unknown"``."""
    trial = Settler()
    units = trial.settle("magnetometer units", "mag_units", "|".join(MAGNETIC_FIELD.units), given=given.mag_units,
                         implied=header.get("mag"), told=told)
    settler.notes += trial.notes
    if units is not None:
        return units
    if needed:
        settler.missing += trial.missing
        return Settled("unknown", Origin.RULE)
    settler.notes.append(info("magnetometer units: not known from the header or the data; the orientation does "
                              f"not depend on them ({spell('mag_units')} to state them)", "mag_units"))
    return Settled("unknown", Origin.RULE, "the orientation reads only the field's direction")
