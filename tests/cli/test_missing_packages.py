"""A missing optional package (issue 28.7): exit 3 naming the extra when the run needs it, a note when it
would serve only something not asked for (true north from the log's own place), never "bad usage".

Expected values: the packages are hidden in-process (``sys.modules[name] = None`` makes ``import name``
raise ImportError, as on a machine without it); the exit codes are those ``docs/contract.md`` states.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import pytest
from logtools import run_cli

LAYOUTS = Path(__file__).resolve().parents[1] / "data" / "layouts"


def hide(monkeypatch, *names: str) -> None:
    for name in names:
        monkeypatch.setitem(sys.modules, name, None)


def test_a_ulog_without_pyulog_exits_3_naming_the_extra(tmp_path, capsys, monkeypatch):
    hide(monkeypatch, "pyulog", "pyulog.core")
    code, _, err = run_cli(["orient", LAYOUTS / "px4_new.ulg", "-o", tmp_path / "o.csv"], capsys)
    assert code == 3, err
    assert 'pip install "sensorframes[ulog]"' in err and not (tmp_path / "o.csv").exists()


def test_no_field_model_for_the_logs_own_place_is_a_note(tmp_path, capsys, monkeypatch):
    """AndroSensor's LOCATION columns and date would give true north; without a field model the run goes
    on with magnetic north and says why (the user asked for no true north)."""
    hide(monkeypatch, "ppigrf", "wmm")
    out = tmp_path / "o.csv"
    code, _, err = run_cli(["orient", LAYOUTS / "androsensor.csv", "-o", out], capsys)
    assert code == 0, err
    assert "true_heading:    not computed:" in err and "sensorframes[igrf]" in err  # the log's date is 2024
    with open(out, newline="") as fh:
        header = next(csv.reader(fh))
    assert "true_heading" not in header and "compass" in header


def test_a_place_given_without_a_field_model_exits_3(tmp_path, capsys, monkeypatch):
    hide(monkeypatch, "ppigrf", "wmm")
    code, _, err = run_cli(["orient", LAYOUTS / "androsensor.csv", "--location=48.1,11.6", "--date", "2020-05-01",
                            "-o", tmp_path / "o.csv"], capsys)
    assert code == 3, err
    assert "sensorframes[igrf]" in err and "--declination" in err


@pytest.mark.parametrize("name", ["ppigrf", "wmm"])
def test_the_hidden_package_is_really_unimportable(monkeypatch, name):
    """The rule the tests above rest on: a None entry in sys.modules makes the import fail."""
    hide(monkeypatch, name)
    with pytest.raises(ImportError):
        __import__(name)
