"""Side-by-side benchmarks of sensorframes against SciPy, per-sample libraries and the memory bound.

Run ``python -m benchmarks`` from the repository root (``--help`` for the options). Benchmarks
are not tests: nothing here asserts a timing; the table marks each target "met" or "NOT met" with
the measured ratio (``--quick`` marks them "N too small": it runs N = 1e3). ``suite`` runs the
batch operations, ``logs`` the real-log features, ``cli`` the command line, ``targets`` judges
them and ``environment`` says where the figures come from; ``accuracy`` and ``fastmath`` measure
errors, not times.
"""
