"""Report pages made by the command line (``sensorframes report``), for the command and browser tests.

Three logs, as issue 20's "Done when" names them: the bundled sample without a flag, a PX4 ULog (the
committed layout file) and a log that needs its flags (the committed x-io excerpt under generic column
names, every convention given, fused offline in another frame, with a place and date for true north).
"""

from __future__ import annotations

import base64
import csv
import gzip
import json
import re
from pathlib import Path

import numpy as np

from sensorframes import cli

DATA = Path(__file__).resolve().parent / "data"
EXCERPT = DATA / "xio_sensor_data_excerpt.csv"
LAYOUTS = DATA / "layouts"
GENERIC = "time g1 g2 g3 a1 a2 a3 m1 m2 m3".split()
FLAGS = ["--accel", "a1,a2,a3", "--gyro", "g1,g2,g3", "--mag", "m1,m2,m3", "--time", "time", "--axes", "NWU",
         "--accel-sign", "acceleration", "--time-units", "s", "--frame", "android", "--method", "vqf-offline",
         "--location", "51.45,-2.59", "--date", "2026-03-14"]


def generic_log(path: Path) -> Path:
    """The excerpt's rows under names no layout knows (every convention must then come from a flag)."""
    rows = list(csv.reader(open(EXCERPT, newline="")))
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(GENERIC)
        w.writerows(rows[1:])
    return path


def report_args(kind: str, folder: Path) -> tuple[list[str], str]:
    """(the ``report`` arguments before ``-o``, the log's name as the page heads it) of a kind of log."""
    if kind == "sample":
        return [], "bundled sample"
    if kind in ("px4_new", "px4_old"):
        path = LAYOUTS / f"{kind}.ulg"
        return [str(path)], str(path)
    if kind == "flags":
        path = generic_log(folder / "generic.csv")
        return [str(path), *FLAGS], str(path)
    raise ValueError(kind)


def make_page(kind: str, folder: Path) -> tuple[Path, str, int]:
    """(the page ``sensorframes report`` wrote, the log's name, the exit code) for a kind of log."""
    args, name = report_args(kind, folder)
    out = folder / f"{kind}.html"
    code = cli.main(["report", *args, "-o", str(out), "-q", "--overwrite"])
    return out, name, code


def external_references(page: str) -> list[str]:
    """Every ``src``/``href`` of an element that names a resource outside the page, and every
    ``<script src>`` or stylesheet ``<link>`` at all (the page's scripts and style are inline)."""
    tags = re.findall(r"<(?:script|link|img|iframe|source|video|audio|embed|object)\b[^>]*>", page, re.I)
    found = [t for t in tags if re.search(r"\s(?:src|href|data)\s*=", t, re.I)]
    found += re.findall(r"""url\(\s*["']?(?:https?:)?//[^)]*\)""", page[:page.find("<script>")])  # in the style
    return found


def decoded(values) -> np.ndarray:
    """A figure's coordinate array as plotly writes it: a list, or {"dtype", "bdata" (base64)}."""
    if isinstance(values, dict):
        return np.frombuffer(base64.b64decode(values["bdata"]), dtype=values["dtype"])
    return np.asarray([np.nan if v is None else v for v in values], dtype=float)


def unpacked(text: str) -> str:
    """A compressed script's text (``application/gzip;base64``: base64 of gzip, undone with the standard
    library), or a plain one's."""
    return gzip.decompress(base64.b64decode(text)).decode("utf-8")


def page_figures(page: str) -> dict[str, dict]:
    """The figures' JSON embedded in a page (compressed), by the id of their element."""
    found = re.findall(r'<script type="application/gzip;base64" id="([a-z]+)-json">(.*?)</script>', page, re.S)
    return {name: json.loads(unpacked(text)) for name, text in found}
