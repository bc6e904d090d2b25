"""The format registry (readers/formats/): one module per format, the only place its magic is written,
and a new format read everywhere by adding one module."""

from __future__ import annotations

import ast
import importlib
import struct
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import sensorframes as sf
from sensorframes.errors import DataError
from sensorframes.readers import formats
from sensorframes.readers.read import Reader

SRC = Path(__file__).resolve().parents[3] / "src" / "sensorframes"
PACKAGE = SRC / "readers" / "formats"
LAYOUTS = Path(__file__).resolve().parents[2] / "data" / "layouts"


def bytes_literals(path: Path) -> list[bytes]:
    """Every bytes constant in a Python file (however spelled: escapes, octal, implicit joins)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return [node.value for node in ast.walk(tree) if isinstance(node, ast.Constant) and isinstance(node.value, bytes)]


def files_writing(magic: bytes, root: Path = SRC) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*.py") if any(magic in b for b in bytes_literals(p)))


def test_every_module_of_the_package_is_one_registered_format():
    modules = sorted(p.stem for p in PACKAGE.glob("*.py") if p.stem != "__init__")
    found = formats.registered()
    assert len(found) == len(modules)
    assert {"csv", "csv.gz", "parquet", "ulog", "sensor-logger", "sensorlog"} <= {f.name for f in found}
    assert [f.order for f in found] == sorted(f.order for f in found)


def module_of(fmt: formats.Format) -> Path:
    return next(p for p in PACKAGE.glob("*.py") if p.stem != "__init__"
                and importlib.import_module(f"{formats.__name__}.{p.stem}").FORMAT is fmt)


@pytest.mark.parametrize(("fmt", "magic"), [(f, m) for f in formats.registered() for m in f.magics],
                         ids=lambda v: v.name if isinstance(v, formats.Format) else repr(v))
def test_a_magic_is_written_in_its_own_module_only(fmt, magic):
    assert files_writing(magic) == [str(module_of(fmt).relative_to(SRC))]
    assert magic in formats.binary_magic()


def test_the_magic_check_can_fail(tmp_path):
    (tmp_path / "a.py").write_text('HEAD = b"PA" b"R1"\n')  # joined by the parser: still PAR1
    (tmp_path / "b.py").write_text("X = b'\\x50\\x41\\x52\\x31'\n")
    (tmp_path / "c.py").write_text('TEXT = "PAR1"  # text, not bytes\n')
    assert files_writing(b"PAR1", tmp_path) == ["a.py", "b.py"]


@pytest.mark.parametrize(("name", "expected"), [
    ("px4_new.ulg", "ulog"), ("sensorlog_cr.csv", "sensorlog"), ("sensorlog.csv", "csv"),  # no per-sensor clocks
    ("phyphox.csv", "csv"), ("sensor_logger", "sensor-logger")])
def test_the_reader_names_the_format_it_read(name, expected):
    with Reader(LAYOUTS / name) as r:
        assert r.source == expected


def test_content_that_contradicts_the_name_is_bad_data(tmp_path):
    fake = tmp_path / "log.parquet"
    fake.write_bytes(b"ax,ay,az\n1,2,3\n")
    with pytest.raises(DataError, match="not a Parquet file"):
        Reader(fake)
    renamed = tmp_path / "log.csv"
    renamed.write_bytes((LAYOUTS / "px4_old.ulg").read_bytes())
    with pytest.raises(DataError, match="not a text CSV file .its first bytes say ulog"):
        Reader(renamed)
    assert formats.sniff_format(tmp_path / "x.bin", b"ULog\x01\x12\x35\x01") == "ulog"
    assert formats.file_format("OUT.CSV.GZ") == "csv.gz"
    with pytest.raises(ValueError, match="known: "):
        formats.by_name("nonesuch")


TOY = '''
"""A made-up binary format for the test: b"TOY1", then little-endian float64 rows t, ax..az, mx..mz."""
import numpy as np
from sensorframes.log.conventions import LayoutFacts
from sensorframes.readers.formats import Format


def read(path, raw):
    import pyarrow as pa
    data = (raw.read() if raw is not None else open(path, "rb").read())[4:]
    rows = np.frombuffer(data, "<f8").reshape(-1, 7)
    names = ["t", "ax", "ay", "az", "mx", "my", "mz"]
    cols = {n: rows[:, k] for k, n in enumerate(names)}
    facts = LayoutFacts("toy", {"accel": ("ax", "ay", "az"), "mag": ("mx", "my", "mz")},
                        {"accel": "m/s^2", "mag": "uT"}, axes="NED", accel_sign="acceleration",
                        mag_axes="x,y,z", time="t", time_unit="s")
    return pa.table(cols), ["toy: read"], {}, facts


FORMAT = Format("toy", "a toy file", magic=b"TOY1", read=read)
'''


@pytest.fixture
def toy_format(tmp_path, monkeypatch):
    """One more module in the registry's package (a folder added to its path), and nothing else."""
    (tmp_path / "toyformat.py").write_text(textwrap.dedent(TOY))
    monkeypatch.setattr(formats, "__path__", [*formats.__path__, str(tmp_path)])
    formats.registered.cache_clear()
    yield
    formats.registered.cache_clear()
    sys.modules.pop("sensorframes.readers.formats.toyformat", None)


def test_a_new_format_is_one_module(toy_format, tmp_path):
    g = 9.80665
    n = 200
    t = np.arange(n) / 50.0
    rows = np.zeros((n, 7))
    rows[:, 0] = t
    rows[:, 3] = -g  # level, FRD body, specific force: z reads -g (acceleration-positive, z down)
    rows[:, 4], rows[:, 6] = 20.0, 45.0  # north and down: the nose points north
    path = tmp_path / "flight.toy"
    path.write_bytes(b"TOY1" + struct.pack(f"<{rows.size}d", *rows.ravel()))
    assert b"TOY1" in formats.binary_magic()
    with Reader(path) as r:
        assert (r.source, r.format, r.notes) == ("toy", "table", ("toy: read",))
    rec = sf.read_log(path)
    assert rec.accel.shape == (n, 3)
    q = rec.orient(method="ecompass").quaternion
    np.testing.assert_allclose(np.abs(q[:, 0]), 1.0, atol=1e-9)  # level and north: the identity
