"""Independent evidence for a magnetometer calibration: each figure on constructed data with a known answer,
the verdict's rule, model="auto" on real and simulated logs, and its serialisation.

Expected figures are computed here from the construction's own geometry (a flat device turning about the
vertical, whose accelerometer is the z axis and whose orientation is known), not by the code under test.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import xio_recording

import sensorframes as sf
from sensorframes.calibration.evidence import (
    CalibrationEvidence,
    EvidenceFigure,
    EvidenceKind,
    Verdict,
    score_calibration,
)
from sensorframes.calibration.magnetometer import MIN_COVERAGE, CalibrationRefused, MagCalibration, RefusalCause

B, DIP = 48.0, 66.0
V = np.array([10.0, -4.0, 3.0])  # hard iron, uT
RATE = 100.0
# WMM2025 at the x-io recording's place (Bristol, 51.45 N, 2.59 W, mid-2025): inclination 66.4 deg, 49.0 uT
XIO_FIELD_MODEL = (66.4, 49.0)


def turning_flat(n=2000, rate_dps=30.0, still=0):
    """A flat device (NED: z down) turning about the vertical at ``rate_dps`` after ``still`` still rows.

    Returns (yaw in degrees, true field in sensor axes, gyro deg/s, accelerometer g gravity-positive).
    """
    steps = np.concatenate([np.zeros(still), np.full(n - still, rate_dps / RATE)])
    yaw = np.cumsum(steps) - steps[0]
    c, s = np.cos(np.radians(yaw)), np.sin(np.radians(yaw))
    h, z = B * np.cos(np.radians(DIP)), B * np.sin(np.radians(DIP))
    field = np.stack([c * h, -s * h, np.full(n, z)], axis=1)  # the NED yaw rotation of (h, 0, z)
    gyro = np.zeros((n, 3))
    gyro[:, 2] = steps * RATE  # the rate from row k-1 to k, read at k
    accel = np.tile([0.0, 0.0, 1.0], (n, 1))
    return yaw, field, gyro, accel


def mad_std(x):
    """The standard deviation estimated from the median absolute deviation (1.4826 MAD), written out here."""
    return 1.4826 * np.median(np.abs(x - np.median(x)))


def robust_distance(x, about):
    """The robust RMS distance the figures use: the median's distance and the MAD scatter, in quadrature."""
    return np.sqrt((np.median(x) - about) ** 2 + mad_std(x) ** 2)


def offset_only(offset=V, units="uT"):
    """A calibration that removes a hard-iron offset only."""
    return MagCalibration(offset, np.eye(3), B, 0.1, 0.5, 4, 1000, units=units)


# -- each figure --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("accel_sign", [1.0, -1.0], ids=["gravity-positive", "acceleration-positive"])
def test_dip_and_field_figures(accel_sign):
    yaw, field, _, accel = turning_flat()
    raw = field + V
    accel = accel * accel_sign
    accel[::10] *= 1.3  # every tenth row accelerating: not at rest (and its neighbours change by 0.3 g)
    ev = score_calibration(offset_only(), raw, accel=accel, field_model=(DIP, B))
    # with the accelerometer along z the dip is the angle of the field above/below the x-y plane
    rest = np.ones(len(raw), bool)
    rest[::10] = False
    rest[1::10] = rest[9::10] = False  # the neighbours of an accelerating row changed by 0.3 g
    raw_dip = np.degrees(np.arcsin(raw[rest, 2] / np.linalg.norm(raw[rest], axis=1)))
    dip = ev.figure(EvidenceKind.DIP_SCATTER)
    assert dip.support == rest.sum()
    assert dip.raw == pytest.approx(mad_std(raw_dip), rel=1e-9) and dip.raw > 0.5
    assert dip.calibrated == pytest.approx(0.0, abs=1e-9)
    assert dip.verdict is Verdict.BETTER
    assert ev.dip_mean == pytest.approx((raw_dip.mean(), DIP), rel=1e-9)
    model = ev.figure(EvidenceKind.DIP_MODEL)
    assert (model.raw, model.calibrated) == pytest.approx((robust_distance(raw_dip, DIP), 0.0), abs=1e-9)
    norms = np.linalg.norm(raw, axis=1)
    scatter = ev.figure(EvidenceKind.FIELD_SCATTER)
    assert scatter.raw == pytest.approx(mad_std(norms) / np.median(norms), rel=1e-9)
    assert scatter.calibrated == pytest.approx(0.0, abs=1e-12) and scatter.support == len(raw)
    fm = ev.figure(EvidenceKind.FIELD_MODEL)
    assert (fm.raw, fm.calibrated) == pytest.approx((robust_distance(norms / B, 1.0), 0.0), abs=1e-12)
    assert ev.field_mean == pytest.approx((norms.mean(), B), rel=1e-12)
    assert ev.figure(EvidenceKind.GYRO_AGREEMENT).verdict is Verdict.UNAVAILABLE
    assert ev.helps and ev.independent and ev.reasons == ()


def test_the_field_model_is_compared_by_magnitude_and_in_microtesla():
    _, field, _, accel = turning_flat()
    raw = (field + V) * 1000.0  # nT
    south = score_calibration(offset_only(V * 1000.0, "nT"), raw, accel=accel, field_model=(-DIP, B), units="nT")
    north = score_calibration(offset_only(), raw / 1000.0, accel=accel, field_model=(DIP, B))
    for kind in (EvidenceKind.DIP_MODEL, EvidenceKind.FIELD_MODEL):
        assert south.figure(kind).raw == pytest.approx(north.figure(kind).raw, rel=1e-9)
    assert south.field_mean == pytest.approx(north.field_mean, rel=1e-12)


def test_gyro_agreement():
    yaw, field, gyro, accel = turning_flat(n=3000, still=1000)
    raw = field + V
    ev = score_calibration(offset_only(), raw, gyro=gyro, rate_hz=RATE)
    fig = ev.figure(EvidenceKind.GYRO_AGREEMENT)
    # windows of 100 rows every 50 rows; those in the still part (no rotation) do not count
    start = np.arange(0, 3000 - 100, 50)
    turning = np.diff(np.stack([yaw[start], yaw[start + 100]]), axis=0)[0] >= 10.0
    start = start[turning]
    # the truth: the readings carried into the earth frame by the true orientation (NED yaw)
    def earth(rows):
        c, s = np.cos(np.radians(yaw[rows])), np.sin(np.radians(yaw[rows]))
        m = raw[rows]
        v = np.stack([c * m[:, 0] - s * m[:, 1], s * m[:, 0] + c * m[:, 1], m[:, 2]], axis=1)
        return v / np.linalg.norm(v, axis=1, keepdims=True)
    angle = np.degrees(np.arccos(np.clip((earth(start) * earth(start + 100)).sum(axis=1), -1, 1)))
    assert fig.support == start.size
    assert fig.raw == pytest.approx(robust_distance(angle, 0.0), rel=1e-6) and fig.raw > 5.0
    assert fig.calibrated == pytest.approx(0.0, abs=1e-6)
    assert fig.verdict is Verdict.BETTER and ev.helps
    # the same in rad/s; a rate without a gyroscope is not needed, a gyroscope without a rate is refused
    rad = score_calibration(offset_only(), raw, gyro=np.radians(gyro), rate_hz=RATE, gyro_units="rad/s")
    assert rad.figure(EvidenceKind.GYRO_AGREEMENT).raw == pytest.approx(fig.raw, rel=1e-9)
    with pytest.raises(ValueError, match="rate_hz"):
        score_calibration(offset_only(), raw, gyro=gyro)
    with pytest.raises(ValueError, match=r"gyro must have shape \(3000, 3\)"):
        score_calibration(offset_only(), raw, gyro=gyro[:10], rate_hz=RATE)


def test_gyro_worst_part_finds_the_part_where_the_hard_iron_was_gone():
    """A magnet on the board for the first 30 s, removed for the last 10 s (as in BROAD's attached-magnet
    trials): removing its offset everywhere helps the log as a whole and spoils the part without it."""
    yaw, field, gyro, _ = turning_flat(n=4000)
    raw = field.copy()
    raw[:3000] += V
    ev = score_calibration(offset_only(), raw, gyro=gyro, rate_hz=RATE)
    assert ev.figure(EvidenceKind.GYRO_AGREEMENT).verdict is Verdict.BETTER  # 3 parts of 4 fixed
    worst = ev.figure(EvidenceKind.GYRO_WORST_PART)
    # parts of 10 s = 1000 rows, by each window's start row; the last part's windows start at 3000..3850
    start = np.arange(3000, 3900, 50)
    def angle(m):  # the field at the window's end against its start, both carried into the earth frame by yaw
        def earth(rows):
            c, s = np.cos(np.radians(yaw[rows])), np.sin(np.radians(yaw[rows]))
            v = np.stack([c * m[rows, 0] - s * m[rows, 1], s * m[rows, 0] + c * m[rows, 1], m[rows, 2]], axis=1)
            return v / np.linalg.norm(v, axis=1, keepdims=True)
        return np.degrees(np.arccos(np.clip((earth(start) * earth(start + 100)).sum(axis=1), -1, 1)))
    assert worst.support == start.size
    assert worst.raw == pytest.approx(0.0, abs=1e-6)
    assert worst.calibrated == pytest.approx(robust_distance(angle(raw - V), 0.0), rel=1e-6)
    assert worst.calibrated > 5.0 and worst.verdict is Verdict.WORSE
    assert not ev.helps and [f.kind for f in ev.reasons] == [EvidenceKind.GYRO_WORST_PART]
    # the same offset on a log that carries it throughout: better in every part, so the worst part too
    steady = score_calibration(offset_only(), field + V, gyro=gyro, rate_hz=RATE)
    assert steady.figure(EvidenceKind.GYRO_WORST_PART).verdict is Verdict.BETTER and steady.helps


def test_a_calibration_that_adds_an_offset_is_worse_on_every_independent_figure():
    _, field, gyro, accel = turning_flat()
    ev = score_calibration(offset_only(-3 * V), field, accel=accel, gyro=gyro, rate_hz=RATE, field_model=(DIP, B))
    kinds = {f.kind for f in ev.reasons}
    assert not ev.helps
    assert kinds == {EvidenceKind.DIP_SCATTER, EvidenceKind.DIP_MODEL, EvidenceKind.FIELD_MODEL,
                     EvidenceKind.GYRO_AGREEMENT, EvidenceKind.GYRO_WORST_PART, EvidenceKind.FIELD_SCATTER}
    assert all(f.verdict is Verdict.WORSE for f in ev.reasons)


# -- the verdict's rule -------------------------------------------------------------------------------------
def evidence(**verdicts):
    """CalibrationEvidence whose figures have the verdicts given (raw 1, calibrated 0.5 / 1 / 2; tolerance 0.1)."""
    value = {"better": 0.5, "same": 1.0, "worse": 2.0}
    figures = []
    for kind in EvidenceKind:
        v = verdicts.get(kind.value, "unavailable")
        figures.append(EvidenceFigure(kind, math.nan, math.nan, 0.1, 0) if v == "unavailable"
                       else EvidenceFigure(kind, 1.0, value[v], 0.1, 1000))
    return CalibrationEvidence(tuple(figures), (math.nan, math.nan), (40.0, 40.0))


def test_verdict_rule():
    ok = evidence(field_scatter="better", dip_scatter="better", gyro_agreement="same")
    assert ok.helps and ok.independent and ok.reasons == ()
    worse = evidence(field_scatter="better", dip_scatter="better", gyro_agreement="worse")
    assert not worse.helps and [f.kind for f in worse.reasons] == [EvidenceKind.GYRO_AGREEMENT]
    # |m| rounder is not enough when independent evidence exists and says nothing changed
    flat = evidence(field_scatter="better", dip_scatter="same", dip_model="same")
    assert not flat.helps
    assert [f.kind for f in flat.reasons] == [EvidenceKind.DIP_SCATTER, EvidenceKind.DIP_MODEL]
    assert all(f.verdict is Verdict.SAME for f in flat.reasons)
    # with the magnetometer alone, |m|'s scatter is the only evidence there is
    alone = evidence(field_scatter="better")
    assert alone.helps and not alone.independent
    alone_same = evidence(field_scatter="same")
    assert not alone_same.helps and [f.kind for f in alone_same.reasons] == [EvidenceKind.FIELD_SCATTER]
    # tolerance: within it is SAME, beyond it WORSE
    assert EvidenceFigure(EvidenceKind.DIP_SCATTER, 2.0, 2.09, 0.1, 100).verdict is Verdict.SAME
    assert EvidenceFigure(EvidenceKind.DIP_SCATTER, 2.0, 2.11, 0.1, 100).verdict is Verdict.WORSE
    assert EvidenceFigure(EvidenceKind.DIP_SCATTER, 2.0, 1.0, 0.1, 49).verdict is Verdict.UNAVAILABLE  # < 50 rows


def test_evidence_round_trips_through_json():
    _, field, gyro, accel = turning_flat()
    ev = score_calibration(offset_only(), field + V, accel=accel, gyro=gyro, rate_hz=RATE, field_model=(DIP, B))
    back = CalibrationEvidence.from_dict(json.loads(json.dumps(ev.to_dict())))
    assert back == ev and back.helps == ev.helps
    d = ev.to_dict()
    assert d["helps"] is True and d["reasons"] == [] and d["figures"][0]["kind"] == "dip_scatter"
    # a file written before the worst-part figure existed reads with that figure unavailable
    older = json.loads(json.dumps(d))
    older["figures"] = [f for f in older["figures"] if f["kind"] != "gyro_worst_part"]
    read = CalibrationEvidence.from_dict(older)
    assert read.figure(EvidenceKind.GYRO_WORST_PART).verdict is Verdict.UNAVAILABLE
    assert read.figure(EvidenceKind.GYRO_AGREEMENT) == ev.figure(EvidenceKind.GYRO_AGREEMENT)
    d["figures"] = d["figures"][1:]
    with pytest.raises(ValueError, match="evidence: .*one per kind"):
        CalibrationEvidence.from_dict(d)


# -- model="auto" -------------------------------------------------------------------------------------------
def xio():
    rec = xio_recording()
    d = np.loadtxt(rec.path, delimiter=",", skiprows=1)
    t = d[:, 0]
    return (len(t) - 1) / (t[-1] - t[0]), d[:, 1:4], d[:, 4:7], d[:, 7:10]


def test_xio_the_sphere_fit_is_refused_on_its_evidence():
    """On the x-io recording (14% of the directions) the sphere fit moves the dip away from WMM's 66.4 degrees
    and scatters it: "auto" keeps no calibration, or only one that scatters the dip no more than raw."""
    rate, gyro, accel, mag = xio()
    explicit = sf.calibrate_magnetometer(mag, model=4, accel=accel, gyro=gyro, rate_hz=rate,
                                         field_model=XIO_FIELD_MODEL)
    dip = explicit.evidence.figure(EvidenceKind.DIP_SCATTER)
    assert dip.verdict is Verdict.WORSE and dip.calibrated > 1.3 * dip.raw
    assert explicit.evidence.dip_mean[1] > explicit.evidence.dip_mean[0] + 2.0  # further from 66.4
    assert not explicit.evidence.helps
    try:
        kept = sf.calibrate_magnetometer(mag, accel=accel, gyro=gyro, rate_hz=rate, field_model=XIO_FIELD_MODEL)
    except CalibrationRefused as exc:
        causes = {r.model: r.cause for r in exc.refusals}
        assert [r.model for r in exc.refusals] == [10, 7, 4]
        assert causes[4] in (RefusalCause.EVIDENCE, RefusalCause.COVERAGE)
        assert "model 4" in str(exc) and isinstance(exc, ValueError)
        four = exc.refusals[2].calibration
        assert four is not None and not four.evidence.helps
    else:
        scatter = kept.evidence.figure(EvidenceKind.DIP_SCATTER)
        assert scatter.calibrated <= scatter.raw


def hand_held(rng, seconds=200.0):
    """A careful hand-held recording: tilts within +-60 degrees at every heading (NED, 100 Hz).

    Returns (R global->sensor, gyro deg/s, accel g gravity-positive, true field uT in sensor axes).
    """
    t = np.arange(int(seconds * RATE)) / RATE
    roll = 60 * np.sin(2 * np.pi * 0.05 * t) * np.sin(2 * np.pi * 0.013 * t)
    pitch = 60 * np.sin(2 * np.pi * 0.031 * t + 1)
    R = sf.NED.matrix(roll, pitch, np.mod(7 * t, 360))
    step = sf.rotvec_from_matrix(R[1:] @ np.swapaxes(R[:-1], -1, -2))
    gyro = np.concatenate([np.zeros((1, 3)), step * RATE]) + rng.normal(scale=0.05, size=(t.size, 3))
    accel = R @ np.array([0.0, 0.0, 1.0]) + rng.normal(scale=0.003, size=(t.size, 3))
    field = R @ (B * np.array([np.cos(np.radians(DIP)), 0.0, np.sin(np.radians(DIP))]))
    return R, gyro, accel, field


def orientation_error(R, accel, mag):
    """Median eCompass orientation error (degrees) against the true orientations R."""
    Re, _ = sf.NED.ecompass(accel, mag)
    cos = (np.einsum("nij,nij->n", Re, R) - 1) / 2
    return float(np.median(np.degrees(np.arccos(np.clip(cos, -1, 1)))))


@pytest.mark.parametrize("with_evidence", [True, False], ids=["evidence", "magnetometer-alone"])
def test_auto_applies_a_calibration_that_removes_a_known_distortion(with_evidence):
    rng = np.random.default_rng(3)
    R, gyro, accel, field = hand_held(rng)
    soft = np.array([[1.08, 0.04, -0.02], [0.04, 0.93, 0.03], [-0.02, 0.03, 1.0]])
    good = field + rng.normal(scale=0.3, size=field.shape)
    distorted = good @ np.linalg.inv(soft).T + V
    extra = {"accel": accel, "gyro": gyro, "rate_hz": RATE, "field_model": (DIP, B)} if with_evidence else {}
    cal = sf.calibrate_magnetometer(distorted, **extra)
    assert cal.model == 10 and cal.evidence.helps and cal.evidence.independent == with_evidence
    assert cal.coverage >= MIN_COVERAGE[10]
    before, after, undistorted = (orientation_error(R, accel, m) for m in (distorted, cal.apply(distorted), good))
    assert before > 5.0
    assert after < undistorted + 0.1, (before, after, undistorted)
    # the same sensor without a distortion: a calibration is not needed, and the evidence does not ask for one
    if with_evidence:
        with pytest.raises(CalibrationRefused):
            sf.calibrate_magnetometer(good + rng.normal(scale=0.01, size=good.shape), **extra)


def test_auto_refusal_names_each_model_and_keeps_the_fits():
    rng = np.random.default_rng(8)
    phi = rng.uniform(0, 2 * np.pi, 2000)
    ring = np.stack([np.cos(phi) * 20, np.sin(phi) * 20, np.full_like(phi, -44.0)], axis=1) + V
    with pytest.raises(CalibrationRefused) as info:
        sf.calibrate_magnetometer(ring)
    assert [(r.model, r.cause) for r in info.value.refusals] == [(m, RefusalCause.NOT_DETERMINED) for m in (10, 7, 4)]
    assert all(r.calibration is None for r in info.value.refusals)
    assert "close to a plane" in str(info.value)


def test_bad_evidence_inputs_are_refused_before_any_fit():
    _, field, gyro, accel = turning_flat()
    for kwargs, message in (({"accel": accel[:5]}, r"accel must have shape \(2000, 3\)"),
                            ({"gyro": gyro}, "rate_hz"),
                            ({"gyro": gyro, "rate_hz": 0.0}, "rate_hz must be a finite number > 0"),
                            ({"accel": accel, "accel_units": "G"}, "accel_units"),
                            ({"field_model": (95.0, 48.0)}, "inclination must be in"),
                            ({"field_model": (60.0, -1.0)}, "intensity must be a positive")):
        with pytest.raises(ValueError, match=message) as info:
            sf.calibrate_magnetometer(field + V, **kwargs)  # a flat ring: no model is determined
        assert not isinstance(info.value, CalibrationRefused)


def test_a_log_prepared_once_scores_like_score_calibration():
    from sensorframes.calibration.evidence import LogEvidence

    _, field, gyro, accel = turning_flat()
    log = LogEvidence(field + V, accel=accel, gyro=gyro, rate_hz=RATE, field_model=(DIP, B))
    for cal in (offset_only(), offset_only(2 * V)):
        assert log.score(cal) == score_calibration(cal, field + V, accel=accel, gyro=gyro, rate_hz=RATE,
                                                   field_model=(DIP, B))
