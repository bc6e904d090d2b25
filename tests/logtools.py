"""Helpers the command-line tests share: the x-io header, small CSV writers and an in-process runner."""

from __future__ import annotations

import csv

import numpy as np

XIO_HEADER = ["Time (s)", "Gyroscope X (deg/s)", "Gyroscope Y (deg/s)", "Gyroscope Z (deg/s)",
              "Accelerometer X (g)", "Accelerometer Y (g)", "Accelerometer Z (g)",
              "Magnetometer X (uT)", "Magnetometer Y (uT)", "Magnetometer Z (uT)"]


def write_csv(path, header, rows, newline="\n"):
    """A CSV file written by the standard library's ``csv`` module (the reference the reader must match)."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh, lineterminator=newline)
        w.writerow(header)
        w.writerows(rows)


def random_rows(n, seed=0):
    """``n`` rows of six random numbers as their shortest exact text."""
    rng = np.random.default_rng(seed)
    data = rng.normal(size=(n, 6))
    return [[f"{v:.17g}" for v in row] for row in data]


def read_all(reader, numeric, **kw):
    """Every chunk of ``reader``: the ``numeric`` columns concatenated, and the chunks."""
    chunks = list(reader.chunks(numeric, **kw))
    return {c: np.concatenate([ch.columns[c] for ch in chunks]) for c in numeric}, chunks


def run_cli(args, capsys, ecompass: bool = False):
    """``sensorframes ARGS`` in-process: (exit code, stdout, stderr). ``ecompass``: an ``orient`` without
    ``--method`` runs the eCompass (for tests of files and layouts, which need no sample rate)."""
    from sensorframes import cli

    args = [str(a) for a in args]
    if ecompass and args[:1] == ["orient"] and "--method" not in args:
        args += ["--method", "ecompass"]
    code = cli.main(args)
    out, err = capsys.readouterr()
    return code, out, err
