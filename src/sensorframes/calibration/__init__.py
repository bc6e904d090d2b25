"""Magnetometer hard- and soft-iron calibration and the independent evidence it is kept on: the fit,
the checks of a calibration file, and the dip, field-strength, field-model and gyroscope figures
(NumPy only; docs/calibration.md)."""
