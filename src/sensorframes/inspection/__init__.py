"""A log's units and conventions told from its data: time, accelerometer, gyroscope, magnetometer and
the device's own orientation, each a finding with its evidence and a margin score (NumPy only)."""
