"""The report's plotly figures, one function each, from a :class:`~sensorframes.report.data.ReportData`.

plotly is imported inside each function (``pip install 'sensorframes[report]'``). Time series are
decimated by :mod:`sensorframes.report.decimate` to ``buckets`` runs; every time figure carries the
page's cursor as its first layout shape (a vertical line the time slider moves).
"""

from __future__ import annotations

import numpy as np

from .angles import heading_axis, unwrapped, wrap_breaks, wrapped
from .data import ReportData
from .decimate import envelope_index, even_index
from .replay import AXIS_LENGTH, FACES, TRIANGLES, axes_in_scene, box_in_scene, earth_labels, screen_face, to_scene
from .versus import SHOWN_RAW

COLOURS = {"device": "#8c6d1f", "compass": "#7b3fa0", "true_heading": "#1b7837", "tilt": "#0f7c8c", "roll": "#1f6fb4",
           "pitch": "#e07b18", "raw": "#9a9a9a", "calibrated": "#1f6fb4", "model": "#222222",
           "disturbed": "#c0392b", "x": "#d62728", "y": "#2ca02c", "z": "#1f4fd6"}
FONT = "system-ui, -apple-system, 'Segoe UI', Roboto, 'Helvetica Neue', Arial, sans-serif"


def plotly_modules():
    """``(plotly.graph_objects, plotly.subplots.make_subplots)``; ImportError naming the extra without plotly."""
    try:
        import plotly.graph_objects as go
        from plotly.subplots import make_subplots
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("the report needs plotly: pip install 'sensorframes[report]'") from exc
    return go, make_subplots


def time_axis(data: ReportData) -> tuple[np.ndarray, str]:
    """The x of every time plot and its title: seconds since the first sample, or the sample number."""
    if data.time is None:
        return (np.arange(data.rows, dtype=np.float64) if data.row is None else data.row.astype(np.float64)), "sample"
    return data.time, "time since the first sample (s)"


def masked(data: ReportData, name: str) -> np.ndarray:
    """An angle column with the invalid rows as NaN (gaps)."""
    return np.where(data.valid, getattr(data, name), np.nan)


def series(x: np.ndarray, y: np.ndarray, buckets: int, wrap: tuple[float, float] | None = None):
    """``(x, y)`` decimated to ``buckets`` runs (:func:`envelope_index`); angles broken where they wrap.

    ``wrap`` is the axis ``(lo, hi)`` of an angle (one period): runs are chosen on the unwrapped angle,
    and :func:`wrap_breaks` cuts the line where it crosses an end. y is float32 for the page.
    """
    pick = envelope_index(unwrapped(y) if wrap else y, buckets)
    xs, ys = x[pick], y[pick]
    if wrap:
        xs, ys = wrap_breaks(xs, ys, *wrap)
    return xs, ys.astype(np.float32)


def cursor(x0: float) -> dict:
    """The time cursor: a vertical line over the whole figure at ``x0`` (layout shape 0 of a time plot)."""
    return dict(type="line", xref="x", yref="paper", x0=x0, x1=x0, y0=0, y1=1,
                line=dict(color="#d6336c", width=1.5))


def base_layout(height: int, **extra) -> dict:
    """The look every figure shares: white, the system font, legend above."""
    layout = dict(template="plotly_white", height=height, margin=dict(l=64, r=24, t=40, b=44),
                  font=dict(family=FONT, size=12), hovermode="x",
                  legend=dict(orientation="h", x=0, y=1.02, yanchor="bottom", xanchor="left"))
    layout.update(extra)
    return layout


def heading_figure(data: ReportData, buckets: int):
    """Heading (compass, and true heading when given) on a wrap-aware axis (:func:`heading_axis`), and tilt."""
    go, make_subplots = plotly_modules()
    x, xtitle = time_axis(data)
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.08, row_heights=[0.6, 0.4])
    label = {"magnetic north": "compass heading (magnetic north)",
             "the first sample": "heading relative to the first sample"}.get(data.heading_from, "heading")
    named = [("compass", label, masked(data, "compass"))]
    if data.true_heading is not None:
        named.append(("true_heading", "true heading (true north)", np.where(data.valid, data.true_heading, np.nan)))
    device = device_heading(data)
    if device is not None:
        named.append(("device", device[0], device[1]))
    axis = heading_axis([y for _, _, y in named], cardinal=data.heading_from == "magnetic north")
    for name, label, y in named:
        xs, ys = series(x, wrapped(y, axis["lo"]), buckets, wrap=(axis["lo"], axis["hi"]))
        fig.add_trace(go.Scatter(x=xs, y=ys, name=label, mode="lines", line=dict(color=COLOURS[name], width=1.4,
                                 dash={"compass": "solid", "device": "dot"}.get(name, "dash"))), row=1, col=1)
    tilts = [("tilt", "tilt", masked(data, "tilt"))]
    if data.device_tilt is not None:
        tilts.append(("device", f"the device's tilt ({data.comparison.reference})", data.device_tilt))
    for name, label, y in tilts:
        xs, ys = series(x, y, buckets)
        fig.add_trace(go.Scatter(x=xs, y=ys, name=label, mode="lines", line=dict(
            color=COLOURS[name], width=1.4, dash="dot" if name == "device" else "solid")), row=2, col=1)
    fig.update_yaxes(title_text="heading (deg)", range=axis["range"], tickvals=axis["tickvals"],
                     ticktext=axis["ticktext"], row=1, col=1)
    fig.update_yaxes(title_text="tilt (deg)", rangemode="tozero", row=2, col=1)
    fig.update_xaxes(title_text=xtitle, row=2, col=1)
    fig.update_layout(**base_layout(430, shapes=[cursor(float(x[0]))]))
    return fig


def device_heading(data: ReportData) -> tuple[str, np.ndarray] | None:
    """(legend, heading in [0, 360)) of the device's own estimate: as it is when its north is known to be
    magnetic or true, else less the comparison's constant offset (its north is arbitrary or not known)."""
    c = data.comparison
    if data.device_compass is None or c is None:
        return None
    if c.offset.cause in SHOWN_RAW or c.heading_offset_deg is None:
        return f"the device's heading ({c.reference})", data.device_compass
    return (f"the device's heading ({c.reference}) less the offset {c.heading_offset_deg:+.1f}\u00b0",
            np.mod(data.device_compass - c.heading_offset_deg, 360.0))


def versus_figure(data: ReportData, buckets: int):
    """Ours against the device's estimate over time: the tilt error and the heading error after the offset,
    each worst window shaded."""
    go, make_subplots = plotly_modules()
    x, xtitle = time_axis(data)
    c = data.comparison
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.08)
    after = np.mod(data.heading_error - (c.heading_offset_deg or 0.0) + 180.0, 360.0) - 180.0
    for row, name, label, y in ((1, "tilt", "tilt error", data.tilt_error),
                                (2, "compass", "heading error after the offset", after)):
        xs, ys = series(x, y, buckets)
        fig.add_trace(go.Scatter(x=xs, y=ys, name=label, mode="lines", line=dict(color=COLOURS[name], width=1.2)),
                      row=row, col=1)
    fig.update_yaxes(title_text="tilt error (deg)", rangemode="tozero", row=1, col=1)
    fig.update_yaxes(title_text="heading error (deg)", row=2, col=1)
    fig.update_xaxes(title_text=xtitle, row=2, col=1)
    shapes = [cursor(float(x[0]))]
    for axis, window in (("y", c.worst_tilt), ("y2", c.worst_heading)):
        if window is not None and data.time is not None:
            shapes.append(dict(type="rect", xref="x", yref=f"{axis} domain", x0=window.start_s,
                               x1=window.start_s + window.seconds, y0=0, y1=1, line=dict(width=0),
                               fillcolor="rgba(214, 51, 108, 0.10)"))
    fig.update_layout(**base_layout(380, shapes=shapes))
    return fig


def attitude_figure(data: ReportData, buckets: int):
    """Roll and pitch over time, each on its own axis, broken where it wraps at ±180."""
    go, make_subplots = plotly_modules()
    x, xtitle = time_axis(data)
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.08)
    for row, name in ((1, "roll"), (2, "pitch")):
        xs, ys = series(x, masked(data, name), buckets, wrap=(-180.0, 180.0))
        fig.add_trace(go.Scatter(x=xs, y=ys, name=name, mode="lines", line=dict(color=COLOURS[name], width=1.4)),
                      row=row, col=1)
        fig.update_yaxes(title_text=f"{name} (deg)", row=row, col=1)
    fig.update_xaxes(title_text=xtitle, row=2, col=1)
    fig.update_layout(**base_layout(380, shapes=[cursor(float(x[0]))]))
    return fig


def _norms(v: np.ndarray) -> np.ndarray:
    return np.sqrt(np.einsum("ij,ij->i", v, v))


def disturbance_drawn(data: ReportData) -> bool:
    """Whether VQF's disturbance flag is drawn: given, and clear on some row. A flag set on every row means
    VQF never accepted a reference field in this log, so it tells nothing of a disturbance there."""
    return data.disturbed is not None and not bool(data.disturbed.all())


def has_field(data: ReportData) -> bool:
    """Whether the log has a field to draw over time: magnetometer readings in uT or a finite dip."""
    return (data.mag_raw is not None or data.mag_calibrated is not None
            or bool(np.isfinite(data.inclination[data.valid]).any()))


def field_figure(data: ReportData, buckets: int):
    """|B| (raw, calibrated, the field model's F), the dip against the model's, and VQF's disturbance flag."""
    go, make_subplots = plotly_modules()
    x, xtitle = time_axis(data)
    rows = (["magnitude"] if data.mag_raw is not None or data.mag_calibrated is not None else []) + ["dip"]
    rows += ["disturbed"] if disturbance_drawn(data) else []
    heights = {"magnitude": 0.42, "dip": 0.38, "disturbed": 0.2}
    fig = make_subplots(rows=len(rows), cols=1, shared_xaxes=True, vertical_spacing=0.07,
                        row_heights=[heights[r] for r in rows])
    row = {r: k + 1 for k, r in enumerate(rows)}
    for name, mag in (("raw", data.mag_raw), ("calibrated", data.mag_calibrated)):
        if mag is not None and "magnitude" in row:
            xs, ys = series(x, _norms(mag), buckets)
            fig.add_trace(go.Scatter(x=xs, y=ys, name=f"|B| {name}", mode="lines",
                                     line=dict(color=COLOURS[name], width=1.2)), row=row["magnitude"], col=1)
    xs, ys = series(x, masked(data, "inclination"), buckets)
    fig.add_trace(go.Scatter(x=xs, y=ys, name="dip", mode="lines",
                             line=dict(color=COLOURS["tilt"], width=1.2)), row=row["dip"], col=1)
    span = [float(x[0]), float(x[-1])]
    for name, value, label in (("magnitude", data.field_intensity, "model F {:.1f} uT"),
                               ("dip", data.field_inclination, "model dip {:.1f}\u00b0")):
        if value is not None and name in row:
            fig.add_trace(go.Scatter(x=span, y=[value, value], mode="lines", name=label.format(value),
                                     line=dict(color=COLOURS["model"], width=1.2, dash="dash")), row=row[name], col=1)
    if "disturbed" in row:
        xs, ys = series(x, data.disturbed.astype(np.float64), buckets)
        fig.add_trace(go.Scatter(x=xs, y=ys, name="VQF disturbance", mode="lines", line_shape="hv",
                                 fill="tozeroy", line=dict(color=COLOURS["disturbed"], width=1)),
                      row=row["disturbed"], col=1)
        fig.update_yaxes(title_text="disturbed", range=[-0.05, 1.1], tickvals=[0, 1], ticktext=["no", "yes"],
                         row=row["disturbed"], col=1)
    if "magnitude" in row:
        fig.update_yaxes(title_text="|B| (uT)", row=row["magnitude"], col=1)
    fig.update_yaxes(title_text="dip (deg)", row=row["dip"], col=1)
    fig.update_xaxes(title_text=xtitle, row=len(rows), col=1)
    fig.update_layout(**base_layout(470, shapes=[cursor(float(x[0]))]))
    return fig


def _circles(radius: float, count: int = 6, points: int = 73) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Meridians and parallels of a sphere of ``radius`` as one polyline, NaN between the circles."""
    s = np.linspace(0.0, 2 * np.pi, points)
    parts = []
    for lon in np.linspace(0.0, np.pi, count, endpoint=False):
        parts.append(np.stack([np.cos(lon) * np.cos(s), np.sin(lon) * np.cos(s), np.sin(s)], axis=1))
    for lat in np.linspace(-np.pi / 3, np.pi / 3, 5):
        parts.append(np.stack([np.cos(lat) * np.cos(s), np.cos(lat) * np.sin(s), np.full(points, np.sin(lat))], 1))
    gap = np.full((1, 3), np.nan)
    line = np.concatenate([p for part in parts for p in (part, gap)]) * radius
    return line[:, 0], line[:, 1], line[:, 2]


def sphere_figure(data: ReportData, points: int):
    """The magnetometer's raw and calibrated readings (at most ``points`` of each) in 3D, and a sphere of the
    field model's F (or of the calibrated readings' median |B|) about the origin."""
    go, _ = plotly_modules()
    fig = go.Figure()
    radius, label = data.field_intensity, "field model F"
    for name, mag in (("raw", data.mag_raw), ("calibrated", data.mag_calibrated)):
        if mag is None:
            continue
        m = mag[even_index(mag.shape[0], points)]
        m = m[np.isfinite(m).all(axis=1)].astype(np.float32)
        fig.add_trace(go.Scatter3d(x=m[:, 0], y=m[:, 1], z=m[:, 2], mode="markers", name=f"{name} ({len(m)} points)",
                                   marker=dict(size=2, color=COLOURS[name], opacity=0.75)))
        if radius is None and len(m):
            radius, label = float(np.median(_norms(m.astype(np.float64)))), f"median |B| {name}"
    if radius is not None:
        sx, sy, sz = _circles(radius)
        fig.add_trace(go.Scatter3d(x=sx, y=sy, z=sz, mode="lines", name=f"sphere: {label} {radius:.1f} uT",
                                   line=dict(color="#bbbbbb", width=1), hoverinfo="skip"))
    axis = {a: dict(title=dict(text=f"{a} (uT)")) for a in "xyz"}
    legend = dict(orientation="h", x=0, y=0, yanchor="top", xanchor="left")
    fig.update_layout(**base_layout(470, hovermode="closest", margin=dict(l=0, r=0, t=10, b=40), legend=legend),
                      scene=dict(aspectmode="data", xaxis=axis["x"], yaxis=axis["y"], zaxis=axis["z"]))
    return fig


def replay_steps(data: ReportData, steps: int) -> np.ndarray:
    """The rows the replay's slider steps through: at most ``steps``, evenly spaced."""
    return even_index(data.rows, steps)


def replay_figure(data: ReportData, step: int):
    """The device at row ``step``: a phone-shaped box with its x, y, z axes, and the frame's earth axes.

    Drawn in scene coordinates (east, north, up: :func:`~sensorframes.report.replay.to_scene`).
    Traces: 0 the box (mesh), 1-3 the device's x, y, z axes (origin to tip, labelled at the tip),
    then the frame's global axes (fixed). The page's slider rewrites traces 0-3 (see ``replay_frames``).
    """
    go, _ = plotly_modules()
    corners = box_in_scene(data.frame, data.quaternion[step])
    axes = axes_in_scene(data.frame, data.quaternion[step]) * AXIS_LENGTH
    screen = screen_face(data.frame)
    colours = [c for face in FACES for c in ("#1d2b4f" if face == screen else "#9aa5b8",) * 2]
    fig = go.Figure(go.Mesh3d(x=corners[:, 0], y=corners[:, 1], z=corners[:, 2], i=TRIANGLES[:, 0],
                              j=TRIANGLES[:, 1], k=TRIANGLES[:, 2], facecolor=colours, flatshading=True,
                              name="device", hoverinfo="skip", lighting=dict(ambient=0.75, diffuse=0.45)))
    for k, a in enumerate("xyz"):
        fig.add_trace(go.Scatter3d(x=[0, axes[k, 0]], y=[0, axes[k, 1]], z=[0, axes[k, 2]], mode="lines+text",
                                   text=["", f"device {a}"], textfont=dict(color=COLOURS[a], size=13),
                                   textposition="top center",
                                   line=dict(color=COLOURS[a], width=7), name=f"device {a}", hoverinfo="skip"))
    reach = 1.2
    earth = to_scene(data.frame) * 0.95 * reach  # the frame's axes, labelled inside the scene's box
    for k, title in enumerate(earth_labels(data.frame)):
        axis, direction = title.split(": ")
        line = np.outer([-1.0, 0.0, 0.75, 1.0], earth[:, k])  # labelled three quarters out: text is not clipped
        fig.add_trace(go.Scatter3d(x=line[:, 0], y=line[:, 1], z=line[:, 2], mode="lines+text",
                                   text=["", "", f"{direction} ({axis})", ""], textfont=dict(color="#555555", size=12),
                                   textposition="bottom center",
                                   line=dict(color="#888888", width=2, dash="dash"), name=title,
                                   showlegend=False, hoverinfo="skip"))
    ranges = dict(range=[-reach, reach], showbackground=True, backgroundcolor="#f6f7f9", zeroline=False,
                  showticklabels=False, ticks="", showspikes=False)
    fig.update_layout(**base_layout(470, hovermode=False, showlegend=False, margin=dict(l=0, r=0, t=10, b=0)),
                      scene=dict(aspectmode="cube", xaxis=dict(title=dict(text="east"), **ranges),
                                 yaxis=dict(title=dict(text="north"), **ranges),
                                 zaxis=dict(title=dict(text="up"), **ranges),
                                 camera=dict(eye=dict(x=-0.8, y=-1.3, z=0.9))),
                      uirevision="replay")
    return fig


def replay_frames(data: ReportData, rows: np.ndarray) -> dict:
    """What the slider steps through, as JSON-ready lists: per step its row and time, the box's corners
    (8 x 3) and the device's axis tips (3 x 3) in scene coordinates (east, north, up; None for an
    invalid row), and the angles the page reads out."""
    x, _ = time_axis(data)
    corners = np.round(box_in_scene(data.frame, data.quaternion[rows]), 4)
    tips = np.round(axes_in_scene(data.frame, data.quaternion[rows]) * AXIS_LENGTH, 4)
    ok = data.valid[rows] & np.isfinite(corners).all(axis=(1, 2))
    readout = {name: np.round(masked(data, name)[rows], 2) for name in ("compass", "tilt", "roll", "pitch")}
    if data.true_heading is not None:
        readout["true_heading"] = np.round(np.where(data.valid, data.true_heading, np.nan)[rows], 2)

    def listed(a: np.ndarray) -> list:
        return [v.tolist() if good else None for v, good in zip(a, ok)]

    logged = rows if data.row is None else data.row[rows]  # the rows' numbers in the log
    return {"row": logged.tolist(), "t": np.round(x[rows], 6).tolist(), "corners": listed(corners),
            "tips": listed(tips),
            "readout": {k: [None if not np.isfinite(v) else float(v) for v in a] for k, a in readout.items()}}
