"""Synthetic logs in each layout's exact format, written from one known motion.

The truth: a device turning at known body rates through a known orientation, at rest in Zurich on
2024-06-01, in the Earth's field there (IGRF-14, written below as numbers). Each writer puts that
truth in one app's documented format (columns, units, sign, axes, clock, line ends); the files under
``tests/data/layouts/`` are their output (``python tests/layoutmaker.py`` writes them again, and a
test checks that it gives the same bytes). The expected values of the tests come from the truth
(the device's own orientation) or from VQF called directly on the same readings.
"""

from __future__ import annotations

import datetime
import struct
from pathlib import Path

import numpy as np

LAYOUTS = Path(__file__).resolve().parent / "data" / "layouts"
RATE = 50.0  # Hz
N = 400  # rows: 8 s
G0 = 9.80665
PLACE = (47.3769, 8.5417)  # Zurich, degrees
DATE = datetime.date(2024, 6, 1)
T0_NS = 1_717_243_200_000_000_000  # 2024-06-01T12:00:00Z in ns since the epoch
FIELD_NED_UT = np.array([21.548, 1.256, 43.191])
"""IGRF-14 at PLACE, height 0, on DATE (ppigrf 2.1.0): north, east, down in uT (dip 63.4 deg,
declination +3.34 deg, |B| 48.3 uT)."""
NED_FROM_ENU = np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]])


def _rotation(rotvec: np.ndarray) -> np.ndarray:
    """Rodrigues: the rotation matrix of a rotation vector (rad)."""
    angle = float(np.linalg.norm(rotvec))
    if angle == 0.0:
        return np.eye(3)
    k = rotvec / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def motion(n: int = N, rate: float = RATE) -> dict:
    """The truth: times (s), body rates (rad/s, device axes) and the device->earth matrices C (ENU
    earth: v_enu = C @ v_device), starting tilted 20 deg and heading 40 deg east of true north."""
    t = np.arange(n) / rate
    w = np.stack([0.6 * np.sin(0.9 * t), 0.4 * np.cos(0.7 * t), 0.3 + 0.2 * np.sin(0.5 * t)], axis=-1)
    c = np.empty((n, 3, 3))
    yaw, roll = np.radians(-40.0), np.radians(20.0)  # about up (anticlockwise from above), then about x
    c[0] = _rotation(np.array([0, 0, yaw])) @ _rotation(np.array([roll, 0, 0]))
    for k in range(1, n):
        c[k] = c[k - 1] @ _rotation(w[k - 1] / rate)  # body rates: the device turns about its own axes
    return {"t": t, "gyro": w, "C": c}


def readings(truth: dict, earth: str = "ENU", field: np.ndarray | None = None) -> dict:
    """The device's readings in its own axes: specific force (m/s^2, acceleration-positive), field (uT)
    and rates (rad/s). ``earth`` "ENU" (a phone: device axes ENU at rest) or "NED" (a vehicle: FRD)."""
    c = truth["C"] if earth == "ENU" else NED_FROM_ENU @ truth["C"] @ NED_FROM_ENU.T
    up = np.array([0, 0, G0]) if earth == "ENU" else np.array([0, 0, -G0])
    b = FIELD_NED_UT if field is None else field
    b = NED_FROM_ENU.T @ b if earth == "ENU" else b
    gyro = truth["gyro"] if earth == "ENU" else truth["gyro"] @ NED_FROM_ENU.T  # the same turn in FRD axes
    return {"accel": np.einsum("nji,j->ni", c, up), "mag": np.einsum("nji,j->ni", c, b), "gyro": gyro, "C": c}


def quaternion_wxyz(c: np.ndarray) -> np.ndarray:
    """Scalar-first unit quaternions of rotation matrices (w >= 0), by Shepperd's rule via the trace."""
    from scipy.spatial.transform import Rotation

    q = Rotation.from_matrix(c).as_quat()[:, [3, 0, 1, 2]]
    return q * np.where(q[:, :1] < 0, -1.0, 1.0)


def _f(v: float) -> str:
    return repr(float(v))


# -- Sensor Logger (iOS, no magnetometer) ---------------------------------------------------------


def sensor_logger_ios(folder: Path) -> None:
    """An iPhone's Sensor Logger export without Magnetometer.csv: Accelerometer.csv (user acceleration)
    and Gravity.csv in iOS's convention (the inertial force: flat, gravity reads -z), m/s^2;
    Gyroscope.csv (rad/s), Orientation.csv (qx, qy, qz, qw, device -> x-north-z-up), Metadata.csv
    (platform ios, not standardised); ``time`` in ns since the epoch, columns z, y, x as the app writes."""
    truth, folder = motion(), Path(folder)
    r = readings(truth)
    folder.mkdir(parents=True, exist_ok=True)
    ns = T0_NS + np.round(truth["t"] * 1e9).astype(np.int64)
    user = 0.3 * np.stack([np.sin(2.1 * truth["t"]), 0 * truth["t"], np.cos(1.3 * truth["t"])], -1)
    gravity = -(r["accel"] - user)  # iOS: the negative of the applied force, gravity part
    files = {"Accelerometer.csv": -user, "Gravity.csv": gravity, "Gyroscope.csv": r["gyro"]}
    for name, v in files.items():
        lines = ["time,seconds_elapsed,z,y,x"] + [
            f"{ns[k]},{_f(truth['t'][k])},{_f(v[k, 2])},{_f(v[k, 1])},{_f(v[k, 0])}" for k in range(N)]
        (folder / name).write_text("\n".join(lines) + "\n")
    nwu = np.array([[0.0, 1, 0], [-1, 0, 0], [0, 0, 1]]) @ r["C"]  # device -> x north, y west, z up
    q = quaternion_wxyz(nwu)
    lines = ["time,seconds_elapsed,qz,qy,qx,qw,roll,pitch,yaw"] + [
        f"{ns[k]},{_f(truth['t'][k])},{_f(q[k, 3])},{_f(q[k, 2])},{_f(q[k, 1])},{_f(q[k, 0])},0,0,0" for k in range(N)]
    (folder / "Orientation.csv").write_text("\n".join(lines) + "\n")
    (folder / "Metadata.csv").write_text("version,device name,recording epoch time,recording time,recording timezone,"
                                         "platform,appVersion,device id,sensors,sampleRateMs,standardisation\n"
                                         "3,iPhone,1717243200000,2024-06-01_12-00-00,UTC,ios,1.35.0,x,"
                                         "Accelerometer|Gravity|Gyroscope|Orientation,20,false\n")


def upright_pose() -> np.ndarray:
    """The device -> ENU matrix of a phone held upright: x right, y up, z out of the screen (towards the
    holder, who faces 40 deg east of true north), rolled 3 deg about its z."""
    facing = np.radians(40.0)
    return _rotation(np.array([0, 0, -facing])) @ np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]) \
        @ _rotation(np.array([0, 0, np.radians(3.0)]))


def sensor_logger_upright(folder: Path) -> None:
    """An older iPhone Sensor Logger export with no Metadata.csv, the phone held still and upright (screen
    towards the holder, who faces 40 deg east of true north; top edge up, 3 deg of roll): Accelerometer.csv
    (user acceleration, a small sway), Gravity.csv (iOS: the inertial force, so upright y reads -9.81),
    Gyroscope.csv (rad/s), Magnetometer.csv (uT, device axes), Orientation.csv (qx, qy, qz, qw,
    device -> x-north-z-up, with roll, pitch, yaw); 2 s at 50 Hz, ``time`` in ns, columns z, y, x."""
    n, folder = 100, Path(folder)
    t = np.arange(n) / RATE
    c = upright_pose()
    folder.mkdir(parents=True, exist_ok=True)
    ns = T0_NS + np.round(t * 1e9).astype(np.int64)
    sway = 0.02 * np.stack([np.sin(3.0 * t), np.cos(2.0 * t), np.sin(1.1 * t)], -1)  # m/s^2: held by hand
    gravity = np.tile(-(c.T @ np.array([0, 0, G0])), (n, 1))  # iOS: minus the applied force's gravity part
    field = np.tile(c.T @ (NED_FROM_ENU.T @ FIELD_NED_UT), (n, 1))
    files = {"Accelerometer.csv": -sway, "Gravity.csv": gravity, "Gyroscope.csv": 0.0 * sway,
             "Magnetometer.csv": field}
    for name, v in files.items():
        lines = ["time,seconds_elapsed,z,y,x"] + [
            f"{ns[k]},{_f(t[k])},{_f(v[k, 2])},{_f(v[k, 1])},{_f(v[k, 0])}" for k in range(n)]
        (folder / name).write_text("\n".join(lines) + "\n")
    q = quaternion_wxyz(np.array([[0.0, 1, 0], [-1, 0, 0], [0, 0, 1]]) @ c[None])[0]
    lines = ["time,seconds_elapsed,qz,qy,qx,qw,roll,pitch,yaw"] + [
        f"{ns[k]},{_f(t[k])},{_f(q[3])},{_f(q[2])},{_f(q[1])},{_f(q[0])},0,0,0" for k in range(n)]
    (folder / "Orientation.csv").write_text("\n".join(lines) + "\n")


# -- SensorLog (iOS): CR line ends, no unit suffixes, per-sensor clocks ---------------------------


GYRO_LEAD_S = 0.03  # the gyroscope's reading in a row was taken 30 ms after the accelerometer's


def sensorlog_cr(path: Path) -> None:
    """SensorLog's CSV as an older app writes it: CR-only line ends, headers without unit suffixes
    (its documented units: g, rad/s, uT), each sensor's own ``..._sinceReboot`` clock; the accelerometer
    gravity-positive (Core Motion: flat, z reads -1 g); motionQuaternion (device -> x-north-z-up)."""
    truth = motion()
    r = readings(truth)
    t_acc = 5000.0 + truth["t"]
    t_gyro = t_acc + GYRO_LEAD_S
    gyro = np.stack([np.interp(truth["t"] + GYRO_LEAD_S, truth["t"], r["gyro"][:, j]) for j in range(3)], -1)
    mag_rows = np.arange(N) // 2 * 2  # the magnetometer at half the rate: each reading in two rows
    q = quaternion_wxyz(np.array([[0.0, 1, 0], [-1, 0, 0], [0, 0, 1]]) @ r["C"])
    head = ["loggingTime(txt)", "accelerometerTimestamp_sinceReboot", "accelerometerAccelerationX",
            "accelerometerAccelerationY", "accelerometerAccelerationZ", "gyroTimestamp_sinceReboot", "gyroRotationX",
            "gyroRotationY", "gyroRotationZ", "magnetometerTimestamp_sinceReboot", "magnetometerX", "magnetometerY",
            "magnetometerZ", "motionTimestamp_sinceReboot", "motionQuaternionW", "motionQuaternionX",
            "motionQuaternionY", "motionQuaternionZ", "locationLatitude(WGS84)", "locationLongitude(WGS84)"]
    lines = [",".join(head)]
    for k in range(N):
        when = datetime.datetime(2024, 6, 1, 12) + datetime.timedelta(seconds=float(truth["t"][k]))
        a = -r["accel"][k] / G0
        m, tm = r["mag"][mag_rows[k]], t_acc[mag_rows[k]]
        lines.append(",".join([when.isoformat(timespec="milliseconds") + "+00:00", _f(t_acc[k]), *map(_f, a),
                               _f(t_gyro[k]), *map(_f, gyro[k]), _f(tm), *map(_f, m), _f(t_acc[k]), *map(_f, q[k]),
                               _f(PLACE[0]), _f(PLACE[1])]))
    Path(path).write_bytes(("\r".join(lines) + "\r").encode())


MOTION_LAG_S = 0.01  # the motion readings in a row were taken 10 ms before the accelerometer's


def sensorlog_motion(path: Path) -> None:
    """A 2016 SensorLog export without the raw magnetometer: '(unit)' suffixed headers, LF line ends,
    Core Motion's calibrated field ``motionMagneticFieldX(µT)``... (device axes, uT) with its
    ``motionMagneticFieldCalibrationAccuracy(Int)`` (2: high) on the motion clock
    ``motionTimestamp_sinceReboot(s)``, 10 ms before the accelerometer's; 25 Hz (every other sample)."""
    truth = motion()
    r = readings(truth)
    rows = np.arange(0, N, 2)
    t_acc = 7000.0 + truth["t"]
    field = np.stack([np.interp(truth["t"] - MOTION_LAG_S, truth["t"], r["mag"][:, j]) for j in range(3)], -1)
    head = ["loggingTime(txt)", "accelerometerTimestamp_sinceReboot(s)", "accelerometerAccelerationX(G)",
            "accelerometerAccelerationY(G)", "accelerometerAccelerationZ(G)", "motionTimestamp_sinceReboot(s)",
            "motionMagneticFieldX(µT)", "motionMagneticFieldY(µT)", "motionMagneticFieldZ(µT)",
            "motionMagneticFieldCalibrationAccuracy(Int)", "locationLatitude(WGS84)", "locationLongitude(WGS84)"]
    lines = [",".join(head)]
    for k in rows:
        when = datetime.datetime(2024, 6, 1, 12) + datetime.timedelta(seconds=float(truth["t"][k]))
        lines.append(",".join([when.isoformat(timespec="milliseconds") + "+00:00", _f(t_acc[k]),
                               *map(_f, -r["accel"][k] / G0), _f(t_acc[k] - MOTION_LAG_S), *map(_f, field[k]), "2",
                               _f(PLACE[0]), _f(PLACE[1])]))
    Path(path).write_bytes(("\n".join(lines) + "\n").encode())


# -- NGIMU (x-io): a session folder, NWU axes, g, deg/s, uT ----------------------------------------


def ngimu(folder: Path) -> None:
    """An NGIMU session folder: sensors.csv ('Time (s)', gyroscope in deg/s, accelerometer in g,
    acceleration-positive: flat, z up, +1 g; magnetometer in uT; barometer in hPa) and quaternion.csv
    ('Time (s),W,X,Y,Z', sensor -> NWU earth of magnetic north, scalar first) at 25 Hz each, on the device's clock in
    seconds; the quaternion stamped 10 ms after the sensors. x-io's axes: NWU when the device is at its identity."""
    truth, folder = motion(), Path(folder)
    r = readings(truth)  # the device's axes: the earth frame's when at the identity (ENU or NWU alike)
    folder.mkdir(parents=True, exist_ok=True)
    rows = np.arange(0, N, 2)
    t = 12.5 + truth["t"]
    lines = ["Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),Accelerometer X (g),"
             "Accelerometer Y (g),Accelerometer Z (g),Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT),"
             "Barometer (hPa)"]
    lines += [",".join(f"{v:.6f}" for v in (t[k], *np.degrees(r["gyro"][k]), *(r["accel"][k] / G0), *r["mag"][k],
                                            1013.25)) for k in rows]
    (folder / "sensors.csv").write_text("\n".join(lines) + "\n")
    # the AHRS's earth: x magnetic north, y west, z up (the truth's C is to true-north ENU: turned by the declination)
    dec = np.arctan2(FIELD_NED_UT[1], FIELD_NED_UT[0])
    to_magnetic = np.array([[np.cos(dec), -np.sin(dec), 0], [np.sin(dec), np.cos(dec), 0], [0, 0, 1]])
    q = quaternion_wxyz(np.array([[0.0, 1, 0], [-1, 0, 0], [0, 0, 1]]) @ to_magnetic @ r["C"])
    lines = ["Time (s),W,X,Y,Z"] + [",".join(f"{v:.6f}" for v in (t[k] + 0.01, *q[k])) for k in rows]
    (folder / "quaternion.csv").write_text("\n".join(lines) + "\n")


# -- AndroSensor ----------------------------------------------------------------------------------


def androsensor(path: Path) -> None:
    """AndroSensor's CSV: ';'-separated, Android's axes and sign (the applied force: flat, z reads
    +9.81), m/s^2, rad/s, uT (written μT), 'Time since start in ms', the GPS position and a date column."""
    truth = motion()
    r = readings(truth)
    head = ["ACCELEROMETER X (m/s²)", "ACCELEROMETER Y (m/s²)", "ACCELEROMETER Z (m/s²)", "GYROSCOPE X (rad/s)",
            "GYROSCOPE Y (rad/s)", "GYROSCOPE Z (rad/s)", "MAGNETIC FIELD X (μT)", "MAGNETIC FIELD Y (μT)",
            "MAGNETIC FIELD Z (μT)", "LOCATION Latitude : ", "LOCATION Longitude : ", "Time since start in ms ",
            "YYYY-MO-DD HH-MI-SS_SSS"]
    lines = [";".join(head)]
    for k in range(N):
        ms = int(round(truth["t"][k] * 1000))
        stamp = f"2024-06-01 12-00-{ms // 1000:02d}_{ms % 1000:03d}"
        lines.append(";".join([*(f"{v:.6f}" for v in r["accel"][k]), *(f"{v:.6f}" for v in r["gyro"][k]),
                               *(f"{v:.4f}" for v in r["mag"][k]), f"{PLACE[0]}", f"{PLACE[1]}", str(ms), stamp]))
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")


# -- PX4 ULog -------------------------------------------------------------------------------------

_TYPES = {"uint64_t": "Q", "int32_t": "i", "uint8_t": "B", "float": "f", "double": "d", "uint32_t": "I"}


def _message(kind: bytes, payload: bytes) -> bytes:
    return struct.pack("<HB", len(payload), kind[0]) + payload


def ulog_bytes(topics: list[tuple[str, int, list[tuple[str, str]], list[tuple]]]) -> bytes:
    """A ULog file by PX4's format specification: header, flag bits, one format per topic name, one
    subscription per (topic, instance), data messages in time order. ``topics``: (name, instance,
    [(type, field)] with types such as ``"float[3]"``, rows of values in field order, timestamp first)."""
    out = b"ULog\x01\x12\x35" + bytes([1]) + struct.pack("<Q", 0)
    out += _message(b"B", bytes(16) + struct.pack("<3Q", 0, 0, 0))
    formats = {}
    for name, _, fields, _ in topics:
        formats.setdefault(name, fields)
    for name, fields in formats.items():
        out += _message(b"F", (name + ":" + "".join(f"{t} {f};" for t, f in fields)).encode())
    data = []
    for msg_id, (name, instance, fields, rows) in enumerate(topics):
        out += _message(b"A", struct.pack("<BH", instance, msg_id) + name.encode())
        code = "<" + "".join((t.split("[")[1][:-1] if "[" in t else "") + _TYPES[t.split("[")[0]] for t, _ in fields)
        data += [(int(row[0]), msg_id, struct.pack(code, *row)) for row in rows]
    for _, msg_id, payload in sorted(data, key=lambda d: (d[0], d[1])):
        out += _message(b"D", struct.pack("<H", msg_id) + payload)
    return out


def px4_rows(field: np.ndarray | None = None) -> dict:
    """The truth as a PX4 vehicle records it: FRD body axes, NED earth, specific force (m/s^2), rad/s,
    gauss; ``timestamp`` us since boot; the attitude quaternion (body -> NED, scalar first)."""
    truth = motion()
    r = readings(truth, "NED", field)
    t_us = 20_000_000 + np.round(truth["t"] * 1e6).astype(np.int64)
    q = quaternion_wxyz(r["C"])
    return {"t": t_us, "gyro": r["gyro"], "accel": r["accel"], "mag_ga": r["mag"] / 100.0, "q": q}


def px4_old(path: Path) -> None:
    """An older PX4 log: the magnetometer in sensor_combined (no vehicle_magnetometer), the GPS in
    vehicle_gps_position (lat/lon in 1e-7 deg, time_utc_usec), the attitude in vehicle_attitude."""
    p = px4_rows()
    sc = [("uint64_t", "timestamp"), ("float[3]", "gyro_rad"), ("float[3]", "accelerometer_m_s2"),
          ("float[3]", "magnetometer_ga")]
    gps = [("uint64_t", "timestamp"), ("uint64_t", "time_utc_usec"), ("int32_t", "lat"), ("int32_t", "lon"),
           ("uint8_t", "fix_type")]
    att = [("uint64_t", "timestamp"), ("float[4]", "q")]
    utc0 = T0_NS // 1000 - 20_000_000
    topics = [
        ("sensor_combined", 0, sc, [(t, *g, *a, *m) for t, g, a, m in zip(p["t"], p["gyro"], p["accel"], p["mag_ga"])]),
        ("vehicle_gps_position", 0, gps, [(t, utc0 + t, round(PLACE[0] * 1e7), round(PLACE[1] * 1e7), 3)
                                          for t in p["t"][::50]]),
        ("vehicle_attitude", 0, att, [(t, *q) for t, q in zip(p["t"], p["q"])]),
    ]
    Path(path).write_bytes(ulog_bytes(topics))


def px4_new(path: Path, field: np.ndarray | None = None) -> None:
    """A newer PX4 log: two vehicle_magnetometer instances (the primary, 0, at half the rate; a second
    reading nonsense), sensor_gps in degrees (latitude_deg, longitude_deg), no attitude."""
    p = px4_rows(field)
    sc = [("uint64_t", "timestamp"), ("float[3]", "gyro_rad"), ("float[3]", "accelerometer_m_s2")]
    mag = [("uint64_t", "timestamp"), ("float[3]", "magnetometer_ga")]
    gps = [("uint64_t", "timestamp"), ("double", "latitude_deg"), ("double", "longitude_deg"),
           ("uint64_t", "time_utc_usec"), ("uint8_t", "fix_type")]
    utc0 = T0_NS // 1000 - 20_000_000
    topics = [
        ("sensor_combined", 0, sc, [(t, *g, *a) for t, g, a in zip(p["t"], p["gyro"], p["accel"])]),
        ("vehicle_magnetometer", 0, mag, [(t, *m) for t, m in zip(p["t"][::2], p["mag_ga"][::2])]),
        ("vehicle_magnetometer", 1, mag, [(t + 7, 5.0, -5.0, 0.0) for t in p["t"][::2]]),
        ("sensor_gps", 0, gps, [(t, PLACE[0], PLACE[1], utc0 + t, 3) for t in p["t"][::50]]),
    ]
    Path(path).write_bytes(ulog_bytes(topics))


WRITERS = {"sensor_logger_ios": sensor_logger_ios, "sensor_logger_upright": sensor_logger_upright,
           "sensorlog_cr.csv": sensorlog_cr, "sensorlog_motion.csv": sensorlog_motion, "ngimu": ngimu,
           "androsensor.csv": androsensor, "px4_old.ulg": px4_old, "px4_new.ulg": px4_new}
"""Each committed file (or folder) under tests/data/layouts/ and the writer that makes it."""


if __name__ == "__main__":
    for name, write in WRITERS.items():
        write(LAYOUTS / name)
        print(LAYOUTS / name)
