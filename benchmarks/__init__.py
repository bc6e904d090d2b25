"""Side-by-side benchmarks of sensorframes against SciPy, per-sample libraries and the memory bound.

Run ``python -m benchmarks`` from the repository root (``--help`` for the options). Benchmarks
are not tests: nothing here asserts a timing; the table marks each target of issue 5 "met" or
"NOT met" with the measured ratio.
"""
