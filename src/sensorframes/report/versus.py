"""The device's own estimate beside ours on the report page: what :class:`~sensorframes.report.build.ReportBuilder`
keeps of it, chunk by chunk.

Per row, for the page's lines (through the builder's row keeper): the device's compass heading and tilt
in the output frame, the tilt error and the heading error (deg,
:func:`sensorframes.orient.compare.tilt_and_heading_errors`). Every row's errors are kept exactly as
well (three float64 per row), so the figures of the findings are those of ``sensorframes compare`` on
the same rows: :meth:`EstimateTrack.comparison`. NumPy only.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..conversion import convert_matrix
from ..frames import Frame
from ..log.conventions import LogConventions
from ..log.settle import Origin
from ..orient.compare import Comparison, comparison_of_errors, tilt_and_heading_errors
from ..orient.estimate import EstimateConvention, device_quaternions, estimate_convention, heading_offset
from ..quaternion import matrix_from_quaternion, quaternion_from_matrix
from .data import Finding

SERIES = ("device_compass", "device_tilt", "tilt_error", "heading_error")
"""The per-row series the page draws: the device's compass heading and tilt (deg, the output frame), and
the tilt and heading errors (deg)."""
SHOWN_RAW = ("declination", "same north")
"""Offsets the page draws the device's heading with (its own north); otherwise it is drawn less the offset."""


def _stack(block: Mapping[str, object], names) -> np.ndarray:
    return np.stack([np.asarray(block[c], dtype=np.float64) for c in names], axis=-1)


class EstimateTrack:
    """The log's own estimate against our orientation, fed chunk by chunk.

    ``estimate``: its convention, or None to read it from the first chunk
    (:func:`~sensorframes.orient.estimate.estimate_convention`: the layout's documentation, the column
    names, that chunk's data); ``declination`` (deg, east positive) explains the heading offset.
    """

    def __init__(self, conventions: LogConventions, frame: Frame, estimate: EstimateConvention | None = None,
                 declination: float | None = None) -> None:
        self.conventions, self.frame, self.estimate, self.declination = conventions, frame, estimate, declination
        self.refused: str | None = None  # why the estimate could not be read (then nothing is drawn)
        self._parts: list[tuple[np.ndarray, ...]] = []

    def rows(self, block: Mapping[str, object], ours: np.ndarray, seconds: np.ndarray,
             still: np.ndarray | None) -> dict[str, np.ndarray]:
        """The page's series of one chunk (empty when the estimate is not there or cannot be read).
        ``ours`` (n, 4) our quaternions in the output frame; ``seconds`` the rows' times (or numbers)."""
        conv = self.conventions
        if conv.quat is None or self.refused is not None or not all(c in block for c in conv.quat):
            return {}
        quat = _stack(block, conv.quat)
        if self.estimate is None:
            mag = _stack(block, conv.mag.columns) if conv.mag is not None else None
            try:
                self.estimate = estimate_convention(conv, quat, _stack(block, conv.accel.columns), mag)
            except ValueError as exc:  # not told by its layout nor by the data: said on the page, not drawn
                self.refused = str(exc)
                return {}
        device = device_quaternions(quat, self.estimate, conv.axes.value)
        ours_ned = quaternion_from_matrix(convert_matrix(matrix_from_quaternion(ours), self.frame, "NED"))
        tilt, heading = tilt_and_heading_errors(ours_ned, device)
        angles = self.frame.angles(convert_matrix(matrix_from_quaternion(device), "NED", self.frame))
        t = np.asarray(seconds, dtype=np.float64)
        ok = np.isfinite(tilt) & np.isfinite(t)
        self._parts.append((t[ok], tilt[ok], heading[ok], np.zeros(int(ok.sum()), bool) if still is None
                            else np.asarray(still, dtype=bool)[ok], np.full(int(ok.sum()), still is not None)))
        return {"device_compass": np.asarray(angles.compass, dtype=np.float64), "device_tilt": angles.tilt,
                "tilt_error": tilt, "heading_error": heading}

    def comparison(self) -> Comparison | None:
        """The figures of every row fed (None without an estimate read)."""
        if self.estimate is None or not self._parts:
            return None
        t, tilt, heading, still, told = (np.concatenate(p) for p in zip(*self._parts))
        offset = heading_offset(self.estimate, ours_north="magnetic" if self.conventions.mag is not None
                                else "arbitrary", declination=self.declination)
        return comparison_of_errors(t, tilt, heading, still if told.all() and told.size else None,
                                    reference=self.estimate.reference, offset=offset,
                                    convention=self.estimate.to_dict())


def findings(c: Comparison, estimate: EstimateConvention) -> tuple[Finding, ...]:
    """The comparison's figures as the page's findings."""
    def deg(v: float | None) -> str:
        return "n/a" if v is None else f"{v:.2f} deg"

    w = c.whole
    source = Origin.LAYOUT if estimate.why.startswith(("PX4", "Sensor Logger", "SensorLog")) else Origin.DATA
    out = [Finding("device estimate", f"{c.reference} ({estimate.order}, {estimate.direction}, earth "
                   f"{estimate.to_dict()['earth']})", source, None, estimate.why),
           Finding("tilt error", f"RMSE {deg(w.tilt_rmse_deg)}, median {deg(w.tilt_median_deg)}, "
                   f"p95 {deg(w.tilt_p95_deg)}", Origin.DATA, None,
                   f"the angle between our vertical and the device's, over {c.rows_compared:,} rows"),
           Finding("heading error", f"RMSE {deg(w.heading_rmse_after_offset_deg)} after the offset of "
                   f"{deg(c.heading_offset_deg)} ({deg(w.heading_rmse_deg)} raw)", Origin.DATA, None,
                   c.offset.message)]
    for what, window in (("tilt", c.worst_tilt), ("heading", c.worst_heading)):
        if window is not None:
            out.append(Finding(f"worst {window.seconds:.3g} s of {what}", f"from {window.start_s:.2f} s: RMSE "
                               f"{window.rmse_deg:.2f} deg", Origin.DATA, None, "the window with the largest RMS"))
    return tuple(out)
