"""``python -m benchmarks.accuracy.calibration_coverage``: how much of the sphere each calibration model needs.

Simulated devices (100 Hz, 60 s, a 48 uT field with 66 degrees of dip, magnetometer noise 0.3 uT,
accelerometer noise 0.005 g, gyroscope noise 0.1 deg/s and bias up to 0.3 deg/s) are turned through
partial sets of orientations: tilts within +-T at every heading (hand-held), tilts within +-T over 90 or
180 degrees of heading, the x-io pattern (a roll sweep, a pitch sweep, then turns through every heading),
and a tumble. Each sensor is good (already calibrated: |V| < 1 uT, soft iron within 1%) or carries a known
distortion: hard iron of 10-40 uT with a small full soft iron (1.5%, what a sphere cannot fit), plus
axis-aligned soft iron up to 12%, or a full symmetric soft iron up to about 10%. Half the logs pass 6 s
near iron (an extra 8-20 uT fixed in the world), a disturbance no whole-log calibration removes.

Each model (4, 7, 10) is fitted explicitly on every log; recorded are its coverage, its heading error
(RMS over the samples of the heading of the calibrated noise-free reading in the true orientation: what
the calibration itself costs, the noise aside), and whether the evidence
(:func:`sensorframes.calibration.evidence.score_calibration`) says it helps, with the accelerometer,
gyroscope and field model, and with the magnetometer alone. Printed: per model, disturbance and coverage
band, the share of fits within 1 degree and the worst; then, for candidate coverage floors, the heading
error ``model="auto"`` ends with (the first model determined, covered and helping, else the raw
readings): its mean and median, the share within 1 degree, the logs where it is worse than raw by more
than 0.15 degrees, and the distorted sensors left raw; then those worse-than-raw logs for the floors in
use (:data:`sensorframes.calibration.magnetometer.MIN_COVERAGE`). Cost: about 3 minutes of one core at ``--trials 6``.
"""

from __future__ import annotations

import argparse

import numpy as np

import sensorframes as sf
from sensorframes.calibration.evidence import score_calibration
from sensorframes.calibration.magnetometer import MIN_COVERAGE

RATE = 100.0
FIELD_UT, DIP = 48.0, 66.0
FIELD_NED = FIELD_UT * np.array([np.cos(np.radians(DIP)), 0.0, np.sin(np.radians(DIP))])
BANDS = (0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5, 0.7, 1.01)


def trajectory(kind: str, tilt: float, span: float, seconds: float, rng: np.random.Generator) -> np.ndarray:
    """Global->sensor NED matrices (n, 3, 3) of one pattern of motion."""
    t = np.arange(int(seconds * RATE)) / RATE
    f = rng.uniform(0.8, 1.25, 3)  # a different Lissajous figure each trial
    if kind == "tumble":  # a random walk of the orientation, about 4 revolutions of every kind over 60 s
        q = sf.quat_normalize(np.cumsum(rng.normal(size=(t.size, 4)) * 0.05 * tilt / 90, axis=0)
                              + rng.normal(size=4))
        return sf.matrix_from_quaternion(q)
    if kind == "rings":  # the x-io pattern: roll sweep, pitch sweep, then headings, one after the other
        third = t.size // 3
        s = np.sin(2 * np.pi * 0.1 * f[0] * t)
        roll = np.where(t < t[third], tilt * s, 0.0)
        pitch = np.where((t >= t[third]) & (t < t[2 * third]), tilt * s, 0.0)
        yaw = np.where(t >= t[2 * third], (t - t[2 * third]) / (t[-1] - t[2 * third]) * span, 0.0)
        return sf.NED.matrix(roll, pitch, yaw)
    roll = tilt * np.sin(2 * np.pi * 0.23 * f[0] * t) * np.sin(2 * np.pi * 0.071 * f[1] * t + 0.5)
    pitch = tilt * np.sin(2 * np.pi * 0.17 * f[2] * t + 1.0)
    yaw = 0.5 * span * (1 - np.cos(2 * np.pi * 0.05 * t)) if span < 360 else 360.0 * 6 * t / t[-1]
    return sf.NED.matrix(roll, pitch, yaw)


def distortion(cls: int | None, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(inverse soft iron, hard iron in uT) of a sensor whose readings are ``inv(S) u + V``.

    ``None``: a good (already calibrated) sensor, |V| < 1 uT and soft iron within 1%. 4: hard iron
    |V| 10-40 uT and a full soft iron within 1.5% (what a sphere cannot fit). 7: plus axes scaled by up
    to +-12%. 10: hard iron and a full symmetric soft iron of up to about +-10%.
    """
    a = rng.normal(size=(3, 3))
    sym = 0.5 * (a + a.T)
    v = rng.normal(size=3)
    if cls is None:
        return np.eye(3) + 0.004 * sym, v * rng.uniform(0.0, 1.0) / np.linalg.norm(v)
    v *= rng.uniform(10.0, 40.0) / np.linalg.norm(v)
    if cls == 4:
        return np.eye(3) + 0.006 * sym, v
    if cls == 7:
        return np.diag(1.0 + rng.uniform(-0.12, 0.12, 3)) + 0.006 * sym, v
    return np.eye(3) + 0.06 * sym, v


def gyro_of(R: np.ndarray) -> np.ndarray:
    """Angular rate (deg/s, sensor axes) from sample k-1 to k, read at k (k = 0: zero)."""
    # sensor->earth C = R.T; C_k = C_(k-1) Exp(w dt), so Exp(w dt) = R_(k-1) R_k.T, whose rotation vector
    # is that of the global->sensor matrix R_k R_(k-1).T in sensorframes' convention
    step = sf.rotvec_from_matrix(R[1:] @ np.swapaxes(R[:-1], -1, -2))
    return np.concatenate([np.zeros((1, 3)), step * RATE])


def one_trial(R: np.ndarray, cls: int | None, rng: np.random.Generator, disturbed: bool) -> dict:
    """{"raw": raw heading error, 4/7/10: (coverage, heading error, helps with all evidence, helps with the
    magnetometer alone) or None where the fit was refused}."""
    inv_s, v = distortion(cls, rng)
    truth = R @ FIELD_NED
    clean = truth @ inv_s.T + v
    mag = clean + rng.normal(scale=0.3, size=clean.shape)
    if disturbed:  # 6 s near a piece of iron: an extra 8-20 uT fixed in the world
        start = rng.integers(0, len(R) - 600)
        extra = rng.normal(size=3)
        extra *= rng.uniform(8.0, 20.0) / np.linalg.norm(extra)
        mag[start:start + 600] += (R[start:start + 600] @ extra) @ inv_s.T
    accel = R @ np.array([0.0, 0.0, 1.0]) + rng.normal(scale=0.005, size=clean.shape)
    gyro = gyro_of(R) + rng.uniform(-0.3, 0.3, 3) + rng.normal(scale=0.1, size=clean.shape)
    out = {"raw": heading_error(R, clean)}
    for k in (4, 7, 10):
        try:
            cal = sf.calibrate_magnetometer(mag, model=k)
        except ValueError:
            out[k] = None
            continue
        ev = score_calibration(cal, mag, accel=accel, gyro=gyro, rate_hz=RATE, field_model=(DIP, FIELD_UT))
        out[k] = (cal.coverage, heading_error(R, cal.apply(clean)), ev.helps, score_calibration(cal, mag).helps,
                  tuple(f"{f.kind.value} {f.verdict.value}" for f in ev.reasons))
    return out


def heading_error(R: np.ndarray, mag: np.ndarray) -> float:
    """RMS heading error (deg) of readings taken in the true orientations R (magnetic north is +x)."""
    v = np.einsum("nji,nj->ni", R, mag)  # into NED earth axes
    return float(np.sqrt(np.mean(np.degrees(np.arctan2(v[:, 1], v[:, 0])) ** 2)))


PATTERNS = ([("hand", t, 360.0) for t in (5, 10, 15, 20, 30, 45, 60, 90)]
            + [("hand", t, s) for t in (10, 30, 60, 90) for s in (90.0, 180.0)]
            + [("rings", t, 360.0) for t in (20, 45, 90, 180)] + [("tumble", 90, 0)])
CLASSES = (None, 4, 7, 10)


def run(trials: int, seed: int) -> list[dict]:
    """One record per trial: the pattern, the sensor's class, whether disturbed, and :func:`one_trial`'s."""
    rng = np.random.default_rng(seed)
    records = []
    for kind, tilt, span in PATTERNS:
        for trial in range(trials):
            R = trajectory(kind, tilt, span, 60.0, rng)
            for cls in CLASSES:
                disturbed = bool(trial % 2)
                records.append({"pattern": f"{kind} {tilt} {span:g}", "cls": cls, "disturbed": disturbed,
                                **one_trial(R, cls, rng, disturbed)})
    return records


def reliability(records: list[dict]) -> None:
    """Per model, disturbance and coverage band: fits, share within 1 degree, the worst heading error."""
    print("model  disturbed  coverage   fits  within 1 deg  worst (deg)")
    for k in (4, 7, 10):
        for disturbed in (False, True):
            for lo, hi in zip(BANDS[:-1], BANDS[1:]):
                err = np.array([r[k][1] for r in records if r[k] is not None and r["disturbed"] == disturbed
                                and (r["cls"] is None or r["cls"] <= k) and lo <= r[k][0] < hi])
                if err.size:
                    print(f"{k:5d}  {str(disturbed):>9s}  {lo:4.2f}-{min(hi, 1):4.2f}  {err.size:5d}  "
                          f"{np.mean(err <= 1.0):12.0%}  {err.max():11.2f}")


def auto(record: dict, need: dict, evidence: int) -> float:
    """The heading error model="auto" ends with: the first model determined, covered and helping, else raw."""
    for k in (10, 7, 4):
        fit = record[k]
        if fit is not None and fit[0] >= need[k] and fit[evidence]:
            return fit[1]
    return record["raw"]


def auto_table(records: list[dict], candidates: list[dict]) -> None:
    """model="auto" with each candidate MIN_COVERAGE, with all the evidence and with the magnetometer alone."""
    print("MIN_COVERAGE (10, 7, 4)   evidence   mean err  median  within 1 deg  worse than raw  distorted left raw")
    for need in candidates:
        for evidence, label in ((2, "all"), (3, "mag only")):
            err = np.array([auto(r, need, evidence) for r in records])
            raw = np.array([r["raw"] for r in records])
            left = sum(1 for r, e in zip(records, err) if r["cls"] is not None and e == r["raw"])
            print(f"{need[10]:5.2f} {need[7]:5.2f} {need[4]:5.2f}        {label:>8s}  {err.mean():9.2f}  "
                  f"{np.median(err):6.2f}  {np.mean(err <= 1.0):12.0%}  {np.sum(err > raw + 0.15):14d}  {left:18d}")


CANDIDATES = [{10: c10, 7: c7, 4: c4} for c10, c7, c4 in (
    (0.0, 0.0, 0.0), (0.2, 0.2, 0.0), (0.3, 0.3, 0.0), (0.5, 0.5, 0.0), (0.2, 0.2, 0.1), (0.35, 0.35, 0.2))]


def worse_cases(records: list[dict], need: dict) -> None:
    """The trials where model="auto" with all the evidence ends worse than raw (by more than 0.15 degrees)."""
    for r in records:
        err = auto(r, need, 2)
        if err > r["raw"] + 0.15:
            fits = {k: None if r[k] is None else (*(round(float(x), 2) for x in r[k][:2]), r[k][2]) for k in (10, 7, 4)}
            print(f"  {r['pattern']:16s} class {r['cls']} disturbed {r['disturbed']}: raw {r['raw']:.2f}, auto "
                  f"{err:.2f} deg; (coverage, error, helps) per model {fits}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=6, help="logs per pattern and sensor (default 6)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--dump", help="save the records (a NumPy .npy of objects) for a closer look")
    args = parser.parse_args(argv)
    records = run(args.trials, args.seed)
    reliability(records)
    auto_table(records, CANDIDATES)
    print("worse than raw with MIN_COVERAGE", MIN_COVERAGE)
    worse_cases(records, MIN_COVERAGE)
    if args.dump:
        np.save(args.dump, np.array(records, dtype=object), allow_pickle=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
