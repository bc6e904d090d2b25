"""Accuracy studies: errors, not times. ``python -m benchmarks.accuracy.gimbal_lock`` (reconstruction at
gimbal lock), ``.fastmath`` (the vectorised atan2 and the kernels on it), ``.calibration_coverage``
(how much of the sphere each magnetometer model needs, simulated) and ``.mag_calibration_broad``
(``--mag-cal auto`` on the BROAD benchmark's optical ground truth), ``.sparse_gyro`` (how sparse a
gyroscope VQF can still integrate)."""
