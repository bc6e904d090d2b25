"""The ``sensorframes`` command line: everything that needs pyarrow, matplotlib or dask.

Layers, top down: :mod:`.main` (arguments, signals, exit codes) -> :mod:`.commands` (one function
per command) -> :mod:`.orient` / :mod:`.convert` (what a table command reads and computes per
chunk), :mod:`.run` (the pipeline of one file), :mod:`.tables` (the one reader, the one atomic
writer), :mod:`.plots`, :mod:`.dask_engine` -> the NumPy core (:mod:`sensorframes`).
The console entry point is :func:`main`.
"""

from .main import main

__all__ = ["main"]
