"""A magnetometer calibration in the forms its peers read: MATLAB ``magcal``, x-io Fusion, Magneto.

The project's :class:`~sensorframes.MagCalibration` corrects a column-vector reading ``m`` (the
magnetometer's own axes) as ``c = W @ (m - V)``. Each peer writes the same correction its own way:

==========  ===========================================  =====================================  ==========
peer        its formula                                  its parameters from ours               units
==========  ===========================================  =====================================  ==========
``matlab``  MATLAB ``magcal``: ``C = (D - b) * A``,      ``A = W.T``, ``b = V``, ``expmfs = B``  uT
            ``D`` readings as rows (N-by-3)
``fusion``  x-io Fusion ``FusionCalibrationMagnetic``:   ``softIronMatrix = W`` (row-major),     the log's
            ``softIronMatrix * (raw - hardIronOffset)``  ``hardIronOffset = V``                  own
``magneto`` Magneto: ``A^-1 * (raw - b)``                ``b = V``, ``A^-1 = W``                 the log's
                                                                                                own
==========  ===========================================  =====================================  ==========

MATLAB's Sensor Fusion and Tracking Toolbox reports magnetic field in microtesla, so its export is in uT;
Fusion and Magneto take readings in any unit and the parameters must be in the unit of the readings they
correct, so theirs are in the units the calibration was fitted in (each file names its unit). The readings
must be in the magnetometer's own raw axes, as the calibration was fitted: no axis remapping is in it.
Fusion's ``softIron * (raw - hardIron)`` is not ``softIron * raw - hardIron`` (older Fusion releases applied
the latter; only the former is this calibration). Numbers are written with 17 significant digits, so
the text reads back to the same float64. NumPy only.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .magnetometer import MagCalibration

MATLAB_UNITS = "uT"
"""The unit of MATLAB's magnetometer readings (the toolbox's ``magnetometer`` outputs are microtesla)."""


@dataclasses.dataclass(frozen=True)
class PeerCalibration:
    """A calibration in one peer's parameters and the text file that holds them.

    ``peer``: ``"matlab"``, ``"fusion"`` or ``"magneto"``; ``matrix`` (3, 3) and ``offset`` (3,) in the peer's
    formula (module table), ``offset`` in ``units``; ``field``: the expected field strength in ``units``.
    """

    peer: str
    matrix: np.ndarray
    offset: np.ndarray
    units: str
    field: float

    def apply(self, raw) -> np.ndarray:
        """The peer's own formula on readings ``raw`` (N, 3) in :attr:`units` (for checks)."""
        raw = np.asarray(raw, dtype=np.float64)
        if self.peer == "matlab":
            return (raw - self.offset) @ self.matrix
        return (raw - self.offset) @ self.matrix.T  # column vectors: M @ (raw - offset), row by row


def _number(x: float) -> str:
    return f"{float(x):.17g}"


def _row(v, sep: str = " ") -> str:
    return sep.join(_number(x) for x in v)


def matlab_text(p: PeerCalibration) -> str:
    """A MATLAB script defining ``A``, ``b`` and ``expmfs`` as ``magcal`` returns them."""
    rows = "; ".join(_row(r) for r in p.matrix)
    return ("% sensorframes magnetometer calibration in MATLAB magcal's convention (row vectors):\n"
            f"%   C = (D - b) * A, with D the N-by-3 raw readings in {p.units}, in the magnetometer's own axes\n"
            f"A = [{rows}];\n"
            f"b = [{_row(p.offset)}];  % hard-iron offset, {p.units}\n"
            f"expmfs = {_number(p.field)};  % expected magnetic field strength, {p.units}\n")


def fusion_text(p: PeerCalibration) -> str:
    """C declarations of x-io Fusion's ``softIronMatrix`` (row-major) and ``hardIronOffset``."""
    matrix = ", ".join(f"{_number(x)}f" for x in p.matrix.ravel())
    offset = ", ".join(f"{_number(x)}f" for x in p.offset)
    return ("/* sensorframes magnetometer calibration for x-io Fusion:\n"
            " *   calibrated = FusionCalibrationMagnetic(raw, softIronMatrix, hardIronOffset)\n"
            " *              = softIronMatrix * (raw - hardIronOffset)\n"
            f" * raw in {p.units}, in the magnetometer's own axes; expected field strength "
            f"{_number(p.field)} {p.units}. */\n"
            f"const FusionMatrix softIronMatrix = {{{matrix}}};\n"
            f"const FusionVector hardIronOffset = {{{offset}}}; /* {p.units} */\n")


def magneto_text(p: PeerCalibration) -> str:
    """Magneto's result block: the combined bias ``b`` and the correction matrix ``A^-1``."""
    rows = "".join(f"{_row(r)}\n" for r in p.matrix)
    return ("sensorframes magnetometer calibration in Magneto's form: corrected = A-1 * (raw - b)\n"
            f"units: {p.units} (raw readings in the magnetometer's own axes)\n"
            f"norm of the field: {_number(p.field)}\n"
            "Combined bias (b):\n"
            f"{_row(p.offset)}\n"
            "Correction for combined scale factors, misalignments and soft iron (A-1):\n"
            f"{rows}")


def peer_calibration(cal: MagCalibration, peer: str) -> PeerCalibration:
    """``cal`` in ``peer``'s parameters and units (module table); ValueError naming the peers otherwise."""
    if peer == "matlab":
        cal = cal.to_units(MATLAB_UNITS)
        A, b = cal.as_magcal()
        return PeerCalibration(peer, A, b, cal.units, cal.field)
    if peer == "fusion":
        S, h = cal.as_fusion()
        return PeerCalibration(peer, S, h, cal.units, cal.field)
    if peer == "magneto":
        b, a_inv = cal.as_nxp()  # NXP's and Magneto's forms are the same: inverse soft iron after the bias
        return PeerCalibration(peer, a_inv, b, cal.units, cal.field)
    raise ValueError(f"unknown calibration peer {peer!r}; expected one of {', '.join(PEERS)}")


PEERS = {"matlab": matlab_text, "fusion": fusion_text, "magneto": magneto_text}
"""Each peer's name and the function writing its text."""


def export_text(cal: MagCalibration, peer: str) -> str:
    """The text file of ``cal`` for ``peer`` (``"matlab"``: a ``.m`` script, ``"fusion"``: C declarations,
    ``"magneto"``: Magneto's result block)."""
    p = peer_calibration(cal, peer)  # refuses an unknown peer
    return PEERS[peer](p)


__all__ = ["MATLAB_UNITS", "PEERS", "PeerCalibration", "export_text", "fusion_text", "magneto_text",
           "matlab_text", "peer_calibration"]
