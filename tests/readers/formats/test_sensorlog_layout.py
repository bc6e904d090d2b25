"""SensorLog's two magnetometers (issue 28, item 2): the raw one when both are in a header, else the
calibrated ``motionMagneticField*``, each on its own clock."""

from __future__ import annotations

from sensorframes.readers.formats.sensorlog import LAYOUT, clock_of
from sensorframes.readers.layouts import header_facts

RAW = ["magnetometerX(µT)", "magnetometerY(µT)", "magnetometerZ(µT)"]
CALIBRATED = ["motionMagneticFieldX(µT)", "motionMagneticFieldY(µT)", "motionMagneticFieldZ(µT)"]
ACCEL = ["accelerometerTimestamp_sinceReboot(s)", "accelerometerAccelerationX(G)", "accelerometerAccelerationY(G)",
         "accelerometerAccelerationZ(G)"]


def test_the_raw_magnetometer_is_preferred_and_the_calibrated_one_is_the_fallback():
    both = ACCEL + CALIBRATED + ["motionMagneticFieldCalibrationAccuracy(Int)"] + RAW
    assert LAYOUT.columns(both)["mag"] == (tuple(RAW), ("uT",) * 3)
    facts = header_facts(ACCEL + CALIBRATED + ["motionMagneticFieldCalibrationAccuracy(Int)"])
    assert facts.name == "sensorlog" and facts.columns["mag"] == tuple(CALIBRATED)
    assert facts.axes == "ENU" and facts.mag_axes == "x,y,z"  # the device's axes, as Core Motion documents
    assert clock_of("mag", CALIBRATED) == "motiontimestamp_sincereboot"
    assert clock_of("mag", RAW) == "magnetometertimestamp_sincereboot"


def test_a_header_with_neither_has_no_magnetometer():
    assert "mag" not in LAYOUT.columns(ACCEL + ["motionMagneticFieldCalibrationAccuracy(Int)"])
