"""Tools the benchmarks and the kernels are built with: :mod:`.environment` (the processor, NumPy's SIMD
extensions and the libm a figure comes from) and ``python -m benchmarks.tools.fit_atan`` (the
coefficients of :mod:`sensorframes.kernels.fastmath`)."""
