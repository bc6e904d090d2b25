"""One self-contained HTML page from a :class:`~sensorframes.report.data.ReportData`.

The page embeds plotly.js, its own script and style and every figure's data: it fetches nothing (no
``src``/``href`` to the network, no web font), so it opens offline with a double click. plotly.js, the
page's script and the figures' data are gzip-compressed and base64-encoded in the page (a small page is
about 2 MB instead of 6), and ``assets/inflate.js`` inflates them with the browser's own
``DecompressionStream`` before they run (a current Chromium, Firefox or Safari). A time slider
turns the 3D device and moves a cursor line on every time plot. plotly is imported only when a page
is rendered (``pip install 'sensorframes[report]'``).
"""

from __future__ import annotations

import base64
import functools
import gzip
import html
import json
import os
import stat
import tempfile
from importlib.resources import files
from pathlib import Path

from .. import __version__
from ..frames import FRAMES
from ..log.settle import spell
from . import figures
from .data import Finding, ReportData
from .decimate import WHOLE_ROWS, bucket_size
from .replay import earth_labels, screen_face

MAX_POINTS = 4000
"""Runs per time series of a log longer than :data:`~sensorframes.report.decimate.WHOLE_ROWS` (each keeps its
minimum, maximum and first gap: at most 3 points per run); a shorter log is drawn whole."""
SPHERE_POINTS = 3000
"""Readings of each magnetometer series on the sphere, for a log longer than ``WHOLE_ROWS`` (else all of them)."""
REPLAY_STEPS = 3000
"""Default steps of the time slider."""


def _asset(name: str) -> str:
    return (files("sensorframes.report") / "assets" / name).read_text(encoding="utf-8")


PACKED = "application/gzip;base64"
"""The type of the page's compressed scripts: gzip, then base64 (``assets/inflate.js`` inflates them)."""


def packed(text: str) -> str:
    """``text`` gzip-compressed (UTF-8, no time stamp: the same page for the same data) and base64-encoded."""
    return base64.b64encode(gzip.compress(text.encode("utf-8"), 9, mtime=0)).decode("ascii")


@functools.lru_cache(maxsize=1)
def _plotly_packed() -> str:
    from plotly.offline import get_plotlyjs

    return packed(get_plotlyjs())


def _script_json(value) -> str:
    """JSON safe inside a ``<script>`` element (no ``</`` that could close it)."""
    text = value if isinstance(value, str) else json.dumps(value, allow_nan=False, separators=(",", ":"))
    return text.replace("</", "<\\/")


def _confidence(c: float | None) -> str:
    if c is None:
        return "<span class=\"muted\">&ndash;</span>"
    weak = " weak" if c < 0.8 else ""
    return (f"<span class=\"confidence{weak}\" title=\"confidence {c:.2f}{' (weak)' if weak else ''}\">"
            f"<span class=\"bar\"><span style=\"width:{100 * c:.0f}%\"></span></span>{c:.2f}</span>")


def findings_table(findings: tuple[Finding, ...]) -> str:
    """The findings as an HTML table: what, value, from (source), confidence, evidence."""
    if not findings:
        return "<p class=\"caption\">No findings were given.</p>"
    rows = "".join(
        f"<tr><td>{html.escape(f.item)}</td><td class=\"value\">{html.escape(f.value)}</td>"
        f"<td><span class=\"source {f.source.value}\">{f.source.value}</span></td><td>{_confidence(f.confidence)}</td>"
        f"<td class=\"evidence\">{html.escape(f.evidence)}</td></tr>"
        for f in findings)
    return ("<table class=\"findings\"><thead><tr><th>what</th><th>value</th><th>from</th><th>confidence</th>"
            f"<th>evidence</th></tr></thead><tbody>{rows}</tbody></table>")


def _duration(data: ReportData) -> str:
    if data.time is None:
        return "no time column (plots against the sample number)"
    return f"over {data.time[-1] - data.time[0]:.6g} s"


def decimation_note(data: ReportData, max_points: int, sphere_points: int) -> str:
    """One plain sentence on what the page leaves out of a long log (empty when it draws every row)."""
    n = data.rows
    k = bucket_size(n, max_points)
    mags = [m for m in (data.mag_raw, data.mag_calibrated) if m is not None]
    sphere = bool(mags) and n > sphere_points
    if data.decimation is None and k == 1 and not sphere:
        return ""
    # the log's rows per plotted run: the runs cut while the log was read, or the page's own when coarser
    stretch = max(data.decimation.run if data.decimation is not None else 1, -(-data.log_rows // -(-n // k)))
    said = [f"each line shows the lowest and the highest value of every {stretch:,} rows, and every gap, so "
            "peaks stay visible"] if stretch > 1 else []
    if sphere:
        said.append(f"the sphere shows {sphere_points:,} evenly spaced readings")
    return (f"<p class=\"decimated\">This log has {data.log_rows:,} rows, more than the page draws whole: "
            f"{' and '.join(said)}; the summary counts every row.</p>")


def _figure(div_id: str, fig, *, timeplot: bool) -> str:
    attr = " data-timeplot" if timeplot else ""
    return (f"<div id=\"{div_id}\" class=\"figure\" data-figure=\"{div_id}-json\"{attr}></div>"
            f"<script type=\"{PACKED}\" id=\"{div_id}-json\">{packed(fig.to_json())}</script>")


def _header(data: ReportData) -> str:
    f = FRAMES[data.frame]
    invalid = data.log_invalid
    north = {"magnetic north": "headings from magnetic north", "the first sample": "headings relative to the first "
             "sample (no magnetometer)", "nothing": "no heading (no magnetometer)"}[data.heading_from]
    north += ", and true north (true_heading)" if data.true_heading is not None else ""
    return (f"<header class=\"page\"><h1>sensorframes report: <span class=\"log\">{html.escape(data.log)}</span></h1>"
            f"<p>{data.log_rows:,} rows {_duration(data)} &middot; layout <b>{html.escape(data.layout)}</b> &middot; "
            f"frame <b>{html.escape(f.title)}</b> &middot; method <b>{html.escape(data.method)}</b> &middot; "
            f"{invalid:,} invalid row{'' if invalid == 1 else 's'} &middot; {north}</p></header>")


def _notes(data: ReportData) -> str:
    if not data.notes:
        return ""
    items = "".join(f"<li class=\"{n.level.value}\">{html.escape(n.message)}"
                    + (f" (<code>{html.escape(spell(n.parameter))}</code>)" if n.parameter else "") + "</li>"
                    for n in data.notes)
    return f"<ul class=\"notes\">{items}</ul>"


def _magnetometer_row(data: ReportData, max_points: int, sphere_points: int) -> str:
    if not figures.has_field(data):
        return ("<div class=\"row\"><section><h2>Magnetometer</h2><p class=\"caption\">This log has no "
                "magnetometer readings: there is no field to draw.</p></section></div>")
    field = _figure("field", figures.field_figure(data, max_points), timeplot=True)
    field_caption = ("|B| of the readings against the field model's total intensity and the dip (the orientation's "
                     "inclination column) against the model's")
    field_caption += (", and VQF's magnetic disturbance flag." if figures.disturbance_drawn(data) else ".")
    if data.disturbed is not None and not figures.disturbance_drawn(data):
        field_caption += (" VQF flagged every row as magnetically disturbed: it never accepted a reference field "
                          "in this log, so its flag says nothing here and is not drawn.")
    right = f"<section><h2>The field over time</h2><p class=\"caption\">{field_caption}</p>{field}</section>"
    if data.mag_raw is None and data.mag_calibrated is None:
        return f"<div class=\"row\">{right}<section><h2>Magnetometer</h2><p class=\"caption\">No magnetometer " \
               "readings were given.</p></section></div>"
    sphere = _figure("sphere", figures.sphere_figure(data, sphere_points), timeplot=False)
    caption = (f"Readings in uT in the sensor axes of frame {html.escape(data.frame)}: raw ones lie on a sphere "
               "off the origin (hard iron) or an ellipsoid (soft iron), calibrated ones on a sphere about it.")
    return (f"<div class=\"row\"><section><h2>Magnetometer on the sphere</h2><p class=\"caption\">{caption}</p>"
            f"{sphere}</section>{right}</div>")


def _versus(data: ReportData, max_points: int) -> str:
    """The section of ours against the device's own estimate (empty without one)."""
    c = data.comparison
    if c is None or data.tilt_error is None:
        return ""
    fig = _figure("versus", figures.versus_figure(data, max_points), timeplot=True)
    offset = "n/a" if c.heading_offset_deg is None else f"{c.heading_offset_deg:+.2f}&deg;"
    caption = (f"Our orientation against the device's own estimate, {html.escape(c.reference)}, row for row "
               f"({c.rows_compared:,} rows): the tilt error is the angle between the two verticals; the heading "
               f"error is the device's heading minus ours, less their constant offset of {offset} "
               f"({html.escape(c.offset.message)}). Shaded: the worst {c.worst_tilt.seconds:.3g} s of each. "
               "The figures are in the findings above.")
    return f"<section><h2>Ours against the device's estimate</h2><p class=\"caption\">{caption}</p>{fig}</section>"


def _heading_words(data: ReportData) -> str:
    return {"magnetic north": "Heading from magnetic north", "the first sample": "Heading relative to the first "
            "sample (no magnetometer: 6-axis fusion)", "nothing": "No heading (no magnetometer): tilt only"}[
        data.heading_from]


def _time_control(data: ReportData, frames_json: dict) -> str:
    last = len(frames_json["t"]) - 1
    return ("<div class=\"controls\"><button id=\"play\" type=\"button\">Play</button>"
            f"<input id=\"time-slider\" type=\"range\" min=\"0\" max=\"{last}\" step=\"1\" value=\"0\" "
            "aria-label=\"time\"><output id=\"time-readout\" for=\"time-slider\"></output></div>")


def render(data: ReportData, *, max_points: int | None = None, sphere_points: int | None = None,
           replay_steps: int = REPLAY_STEPS) -> str:
    """The report page of ``data`` as one HTML string (UTF-8 text, plotly.js embedded).

    Parameters
    ----------
    data : ReportData
    max_points : runs per time series; each keeps at most 3 rows (minimum, maximum, first gap), so a
        line has at most ``3 * max_points`` points (a log of up to ``max_points`` rows is drawn whole).
        Default: every row up to ``WHOLE_ROWS`` rows, else :data:`MAX_POINTS`.
    sphere_points : readings of each magnetometer series on the 3D sphere (evenly spaced). Default: every
        reading up to ``WHOLE_ROWS`` rows, else :data:`SPHERE_POINTS`.
    replay_steps : steps of the time slider (evenly spaced rows, first and last included).

    Returns
    -------
    str: the page. Its figures: heading and tilt, roll and pitch, the field over time, the magnetometer
    sphere (when readings are given) and the 3D replay. Headings are drawn on one turn centred on
    their mean direction with ticks modulo 360, the line broken where it crosses the opposite
    direction (``figures.heading_axis``), never drawn across the plot.
    """
    whole = data.log_rows <= WHOLE_ROWS
    max_points = max_points or (max(data.rows, 1) if whole else MAX_POINTS)
    sphere_points = sphere_points or (max(data.rows, 1) if whole else SPHERE_POINTS)
    rows = figures.replay_steps(data, replay_steps)
    frames_json = figures.replay_frames(data, rows)
    frames_json.update(time_label="t =" if data.time is not None else "sample", time_unit=" s" if data.time
                       is not None else "", time_digits=3 if data.time is not None else 0)
    heading = _figure("heading", figures.heading_figure(data, max_points), timeplot=True)
    attitude = _figure("attitude", figures.attitude_figure(data, max_points), timeplot=True)
    replay = _figure("replay", figures.replay_figure(data, int(rows[0])), timeplot=False)
    summary = "\n".join(data.summary) or "(no summary given)"
    replay_caption = (f"The device at the slider's time: a phone-shaped box, dark face its screen "
                      f"({screen_face(data.frame)}; up, top edge north, at the identity), with frame "
                      f"{html.escape(data.frame)}'s earth axes ({', '.join(earth_labels(data.frame))}).")
    if len(rows) < data.rows:
        replay_caption += f" The slider steps through {len(rows):,} evenly spaced rows."
    body = f"""{_header(data)}
{_time_control(data, frames_json)}
<main>
{decimation_note(data, max_points, sphere_points)}
<div class="row"><section><h2>What was read and inferred</h2>{findings_table(data.findings)}{_notes(data)}</section>
<section><h2>3D replay</h2><p class="caption">{replay_caption}</p>{replay}</section></div>
<section><h2>Heading and tilt</h2><p class="caption">{_heading_words(data)} on one turn centred on the log's
mean direction (rounded to a multiple of 90&deg;), ticks labelled modulo 360&deg;: the line breaks where the
heading crosses the opposite direction, never across the plot. Invalid rows are gaps. Click a plot to move the
slider there.</p>{heading}</section>
{_versus(data, max_points)}
<section><h2>Roll and pitch</h2><p class="caption">In frame {html.escape(data.frame)}'s ranges; a wrap at
&plusmn;180&deg; breaks the line.</p>{attitude}</section>
{_magnetometer_row(data, max_points, sphere_points)}
<section><h2>Summary</h2><pre class="summary">{html.escape(summary)}</pre></section>
</main>
<footer>Made by sensorframes {__version__}. Self-contained: this file fetches nothing and opens offline.</footer>"""
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><meta name="viewport" content="width=device-width, initial-scale=1">
<title>sensorframes report: {html.escape(data.log)}</title>
<style>{_asset("report.css")}</style>
</head><body>
{body}
<script type="{PACKED}" id="replay-frames">{packed(_script_json(frames_json))}</script>
<script type="{PACKED}" id="plotly-js" data-code>{_plotly_packed()}</script>
<script type="{PACKED}" id="report-js" data-code>{packed(_asset("report.js"))}</script>
<script>{_asset("inflate.js")}</script>
</body></html>
"""


def write(data: ReportData, path: str | os.PathLike, **options) -> Path:
    """Render ``data`` (:func:`render`, ``options`` passed on) and write it to ``path`` atomically.

    The page goes to a temporary file beside ``path`` that is renamed into place, so a failed
    render never leaves a partial file; a FIFO or a device at ``path`` is written into, never
    replaced. Returns the path written.
    """
    return _write_text(render(data, **options), Path(path))


def _write_text(text: str, path: Path) -> Path:
    try:
        mode = os.stat(path).st_mode
    except (OSError, ValueError):
        mode = None
    if mode is not None and not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
        # a FIFO or a device (/dev/null) is written into: renaming over it would replace the node
        with open(path, "ab") as fh:
            fh.write(text.encode("utf-8"))
        return path
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # a new file's permissions, not mkstemp's 0600
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


class Report:
    """A log's report page: :attr:`html`, :meth:`save`, and shown inline by Jupyter.

    Made by :func:`sensorframes.report.page` (and by ``sensorframes report``, from the same
    :class:`~sensorframes.report.build.ReportBuilder`). The page is rendered once, when first asked for.
    ``options`` go to :func:`render` (``max_points``, ``sphere_points``, ``replay_steps``).
    """

    def __init__(self, data: ReportData, **options) -> None:
        self.data = data
        self._options = options
        self._html: str | None = None

    @property
    def html(self) -> str:
        """The self-contained page (plotly.js embedded), as one string."""
        if self._html is None:
            self._html = render(self.data, **self._options)
        return self._html

    def save(self, path: str | os.PathLike) -> Path:
        """Write the page to ``path`` (replacing a file there, atomically; a FIFO or a device is written
        into, never replaced); returns the path."""
        return _write_text(self.html, Path(path))

    def _repr_html_(self) -> str:
        """The page in an ``<iframe srcdoc>``: its scripts and style run apart from the notebook's."""
        return (f"<iframe srcdoc=\"{html.escape(self.html, quote=True)}\" title=\"sensorframes report: "
                f"{html.escape(self.data.log, quote=True)}\" style=\"width:100%;height:900px;border:0\" "
                "sandbox=\"allow-scripts\"></iframe>")

    def __repr__(self) -> str:
        return f"<sensorframes Report of {self.data.log!r}: {self.data.log_rows:,} rows, frame {self.data.frame}>"
