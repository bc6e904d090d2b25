"""ReportData of the bundled sample, built from the library directly (no command line).

The bundled sample is an x-io recording excerpt: NWU axes, acceleration-positive accelerometer in g,
magnetometer in uT, gyroscope in deg/s, time in s. Its readings are put in the note's NED
(``sf.convert_vector``), fused with VQF (``sf.NED.fuse``) and inspected (``sf.inspect_arrays``); the
magnetometer calibration is fitted on the committed excerpt of the whole recording.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

import numpy as np

import sensorframes as sf
from sensorframes.log.settle import info
from sensorframes.report import Finding, ReportData

SAMPLE = files("sensorframes") / "data" / "xio_sample.csv"
EXCERPT = Path(__file__).resolve().parents[1] / "data" / "xio_sensor_data_excerpt.csv"
PLACE = (51.45, -2.59)  # Bristol, where x-io is: the hemisphere and the field model's place
DATE = 2026.2


def _inspected_findings(t, accel, gyro, mag) -> list[Finding]:
    insp = sf.inspect_arrays(t, accel, gyro, mag, hemisphere="north")
    a, m, g, tf = insp.accelerometer, insp.magnetometer, insp.gyroscope, insp.time
    sign, field = a.evidence["sign"], m.evidence["units"]["field_strength"]
    return [
        Finding("accelerometer sign", f"{a.sign}-positive", "data", a.sign_confidence,
                f"median cos(a, m) {sign['median_cos_accel_mag']:.3f}, dip "
                f"{sign['inclination_deg_if_acceleration']:.1f} deg if acceleration-positive; northern hemisphere; "
                "magnetometer axes assumed the accelerometer's"),
        Finding("accelerometer units", a.units, "data", a.units_confidence,
                f"|a| at rest {a.evidence['norm_at_rest']:.4f} over {a.evidence['still_samples']} still samples"),
        Finding("magnetometer units", m.units, "data", m.units_confidence, f"field {field:.2f} in file units"),
        Finding("magnetometer axes", "x,y,z (the accelerometer's)", "layout", None,
                "as the x-io layout documents them; the data leave them undetermined"),
        Finding("gyroscope units", g.units, "data", g.confidence, "gyro integration against the accelerometer"),
        Finding("time", f"{tf.unit}, {tf.base}; {tf.rate_hz:.2f} Hz", "data", tf.confidence,
                f"jitter {100 * tf.jitter:.1f} %, {tf.gaps['count']} gaps"),
        Finding("sensor axes", "NWU (x-io)", "layout", None, "the x-io layout's documented axes"),
        Finding("heading", "magnetic north; true north with WMM2025 declination", "flag", None,
                "--location 51.45,-2.59 --date 2026-03-14"),
    ]


def sample_report_data() -> ReportData:
    log = np.loadtxt(SAMPLE, delimiter=",", skiprows=1)
    t, gyro_raw, accel_raw, mag_raw = log[:, 0], log[:, 1:4], log[:, 4:7], log[:, 7:10]
    accel = sf.convert_vector(accel_raw, "NWU", sf.NED, "accelerometer", src_sign="acceleration")
    mag = sf.convert_vector(mag_raw, "NWU", sf.NED, "magnetometer")
    gyro = sf.convert_vector(gyro_raw, "NWU", sf.NED, "gyroscope")
    rate = 1.0 / np.median(np.diff(t))
    fused = sf.NED.fuse(gyro, accel, mag, rate_hz=rate, gyro_units="deg/s", accel_units="g")
    ang = sf.NED.angles_from_quaternion(fused.quaternion)
    _, inclination = sf.NED.ecompass(accel, mag)
    # the sample turns about one axis only: the calibration is fitted on the whole recording's excerpt,
    # as the README's `calibrate` then `orient --mag-cal` does
    whole = np.loadtxt(EXCERPT, delimiter=",", skiprows=1)[:, 7:10]
    cal = sf.calibrate_magnetometer(sf.convert_vector(whole, "NWU", sf.NED, "magnetometer"), model=4)
    model = sf.geomag.field(*PLACE, 0.0, DATE)
    declination = float(model.declination)
    columns = dict(roll=ang.roll, pitch=ang.pitch, yaw=ang.yaw, compass=ang.compass, tilt=ang.tilt,
                   inclination=inclination, valid=np.isfinite(fused.quaternion).all(axis=1),
                   true_heading=(ang.compass + declination) % 360.0, declination=np.full(len(t), declination),
                   **{f"q{k}": fused.quaternion[:, k] for k in range(4)})
    summary = (f"rows:            {len(t)}",
               f"time:            0 .. {t[-1] - t[0]:.6g}",
               f"sample rate:     {rate:.3f} Hz",
               f"magnetic disturbance: VQF's flag set in {100 * fused.mag_disturbance.mean():.1f}% of the samples",
               f"tilt:            max {np.nanmax(ang.tilt):.1f} deg",
               f"declination:     {declination:.2f} deg (WMM2025 at {PLACE[0]}, {PLACE[1]}, {DATE})")
    return ReportData.from_columns(
        columns, log="xio_sample.csv", layout="x-io", frame="ned", method="vqf", time=t - t[0],
        mag_raw=mag, mag_calibrated=cal.apply(mag), field_intensity=float(model.total) / 1000.0,
        field_inclination=float(model.inclination), disturbed=fused.mag_disturbance,
        findings=_inspected_findings(t, accel_raw, gyro_raw, mag_raw), summary=summary,
        notes=[info("the bundled sample: the first 3000 rows of the x-io recording (MIT licence)")])
