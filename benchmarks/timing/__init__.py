"""Timings: ``python -m benchmarks`` (:mod:`.suite`) runs the batch operations beside SciPy, the
per-sample libraries and one ``np.copy`` (the memory bound); :mod:`.logs` the real-log features,
:mod:`.cli` the command line in subprocesses; :mod:`.targets` judges every row against its target."""
