"""Benchmarks of sensorframes, in three parts: :mod:`.timing` (``python -m benchmarks``: every operation
beside SciPy, per-sample libraries and the memory bound, each against its target), :mod:`.accuracy`
(errors measured, not times) and :mod:`.tools` (where a figure comes from; how the kernels'
coefficients were fitted).

Run from the repository root (``--help`` for the options). Benchmarks are not tests: nothing here
asserts a timing; the table marks each target "met" or "NOT met" with the measured ratio (``--quick``
marks them "N too small": it runs N = 1e3).
"""
