"""The magnetometer reaches fusion and ``readings()`` in uT, whatever unit the log holds (issue 35).

The orientation does not depend on the field's scale (VQF and the eCompass read its direction), so
no orientation test can see a skipped unit conversion. These tests measure the field's magnitude
itself: in ``Recording.readings`` and in the arrays the engine (``vqf.VQF``, ``vqf.offlineVQF``) is
handed, against two independent values: the committed ULogs' raw gauss as pyulog reads them, times
100 (1 G = 1e-4 T = 100 uT), and the Earth's field the files were written with (IGRF-14 in Zurich on
2024-06-01, 48.3 uT, ``tests/layoutmaker.py``).
"""

from __future__ import annotations

import numpy as np
import pytest
from layoutmaker import FIELD_NED_UT, LAYOUTS
from logtools import run_cli

import sensorframes as sf

pyulog = pytest.importorskip("pyulog")
vqf = pytest.importorskip("vqf")

MODEL_UT = float(np.linalg.norm(FIELD_NED_UT))  # 48.3 uT
# the topic each committed ULog holds its magnetometer in (px4_new: vehicle_magnetometer, instance 0)
ULOGS = [("px4_old.ulg", "sensor_combined"), ("px4_new.ulg", "vehicle_magnetometer")]


def raw_gauss(name: str, topic: str) -> np.ndarray:
    """|m| of the file's magnetometer in gauss, read with pyulog directly (not the project's reader)."""
    log = pyulog.ULog(str(LAYOUTS / name))
    data = next(d for d in log.data_list if d.name == topic and d.multi_id == 0).data
    return np.linalg.norm(np.stack([data[f"magnetometer_ga[{k}]"] for k in range(3)], -1).astype(float), axis=1)


@pytest.mark.parametrize("name, topic", ULOGS)
def test_readings_are_the_files_gauss_times_100_in_ut(name, topic):
    gauss = raw_gauss(name, topic)
    assert 0.45 < np.median(gauss) < 0.5  # the file is in gauss: 0.483 G
    rec = sf.read_log(LAYOUTS / name)
    r = rec.readings("ned")
    assert r.mag_units == "uT"
    same_as_file(np.linalg.norm(r.mag, axis=1), gauss)


class _Spy:
    """``vqf.VQF`` as it is, keeping the magnetometer arrays it is handed."""

    seen: list = []

    def __init__(self, *args, **kwargs):
        self._real = _REAL_VQF(*args, **kwargs)

    def updateBatch(self, gyr, acc, mag=None):  # noqa: N802 (VQF's own name)
        _Spy.seen.append(None if mag is None else np.array(mag))
        return self._real.updateBatch(gyr, acc, mag)


_REAL_VQF = vqf.VQF


@pytest.fixture
def engine_mag(monkeypatch):
    """Every magnetometer array handed to VQF (online and offline) during the test."""
    seen: list = []
    _Spy.seen = seen
    monkeypatch.setattr(vqf, "VQF", _Spy)
    real_offline = vqf.offlineVQF

    def offline(gyr, acc, mag, ts, params=None):
        seen.append(None if mag is None else np.array(mag))
        return real_offline(gyr, acc, mag, ts, params)

    monkeypatch.setattr(vqf, "offlineVQF", offline)
    return seen


def same_as_file(got: np.ndarray, gauss: np.ndarray) -> None:
    """``got`` (|m| in uT) is the file's gauss times 100, row for row where the magnetometer shares the
    accelerometer's clock (px4_old), else in the median (px4_new's is interpolated onto it, which
    shortens the vector by up to 4e-5 of it); and the Earth's field the file was written with."""
    got = got[np.isfinite(got)]
    if len(got) == len(gauss):
        np.testing.assert_allclose(got, gauss * 100.0, rtol=1e-6)
    np.testing.assert_allclose(np.median(got), np.median(gauss) * 100.0, rtol=1e-4)
    np.testing.assert_allclose(np.median(got), MODEL_UT, rtol=0.01)


def _engine_norms(seen) -> np.ndarray:
    arrays = [m for m in seen if m is not None]
    assert arrays, "the engine was handed no magnetometer"
    return np.linalg.norm(np.concatenate(arrays), axis=1)


@pytest.mark.parametrize("method", ["vqf", "vqf-offline"])
@pytest.mark.parametrize("name, topic", ULOGS)
def test_the_engine_is_handed_ut_by_the_library(engine_mag, name, topic, method):
    sf.read_log(LAYOUTS / name).orient(method=method)
    same_as_file(_engine_norms(engine_mag), raw_gauss(name, topic))


@pytest.mark.parametrize("method", ["vqf", "vqf-offline"])
def test_the_engine_is_handed_ut_by_the_command_line(engine_mag, tmp_path, capsys, method):
    code, _, err = run_cli(["orient", LAYOUTS / "px4_old.ulg", "--method", method, "-o", tmp_path / "o.csv"], capsys)
    assert code == 0, err
    same_as_file(_engine_norms(engine_mag), raw_gauss("px4_old.ulg", "sensor_combined"))


def test_a_ut_log_reaches_the_engine_unscaled(engine_mag):
    """The bundled x-io sample is in uT already: the engine sees its numbers' own magnitude."""
    from importlib.resources import files

    path = files("sensorframes") / "data" / "xio_sample.csv"
    raw = np.loadtxt(path, delimiter=",", skiprows=1)[:, 7:10]
    sf.read_log(path).orient(method="vqf")
    np.testing.assert_allclose(_engine_norms(engine_mag), np.linalg.norm(raw, axis=1), rtol=1e-12)
