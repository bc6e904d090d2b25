"""One bad cell in a short log (issue 28.6) is named by file, line and column, not read as an irregular rate.

Expected values: the line and column where the test writes ``abc`` (the csv module's own numbering:
the header is line 1).
"""

from __future__ import annotations

import csv

import pytest
from logtools import run_cli

from sensorframes.cli import commands


@pytest.mark.parametrize("line, column", [(20, 2), (3, 5), (49, 8)])
def test_the_cell_is_named(tmp_path, capsys, line, column):
    with open(commands.sample_path(), newline="") as fh:
        rows = list(csv.reader(fh))[:49]
    rows[line - 1][column - 1] = "abc"
    path = tmp_path / "short.csv"
    with open(path, "w", newline="") as fh:
        csv.writer(fh).writerows(rows)
    code, _, err = run_cli(["orient", path, "-o", tmp_path / "o.csv"], capsys)
    name = rows[0][column - 1]
    assert code == 1, err
    assert f"short.csv:{line}: column {column} ({name!r}): not a number: 'abc'" in err
    assert "irregular" not in err and not (tmp_path / "o.csv").exists()
