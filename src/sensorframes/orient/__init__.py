"""Orientation from a log's readings: the plan of a run (method, frame, true north, calibration), the
table of fusion engines, and one block of a log turned into orientation (NumPy only; VQF and
imufusion imported when an engine runs)."""
