"""sensorframes: orientation in the Aerospace (NED), Android and Windows 8 coordinate systems.

The specification is the Freescale technical note "Aerospace, Android and Windows 8 Coordinate
Systems (orientation.c)"; equation numbers in the docstrings are the note's. Orientation matrices
are global->sensor (``v_sensor = R @ v_global``), quaternions are scalar first with q0 >= 0 and
every angle is in degrees.
"""

import datetime
import os
import textwrap
from collections.abc import Sequence

from . import ecompass, errors, geomag, quaternion, units
from .acceleration import LinearAcceleration, linear_acceleration
from .calibration.evidence import CalibrationEvidence, Verdict, score_calibration
from .calibration.magnetometer import CalibrationRefused, MagCalibration, calibrate_magnetometer
from .conventions import android, windows
from .conventions.scipy import from_scipy, to_scipy
from .conversion import convert_matrix, convert_quaternion, convert_vector
from .euler import Angles
from .filters import lpf_orientation
from .frames import ANDROID, FRAMES, NED, WIN8, Frame, earth_axes, frame
from .geomag import declination
from .inspection.inspect import Inspection, inspect_arrays
from .kernels.backends import get_backend, set_backend
from .log.given import keywords_doc
from .log.recording import OrientationTable, Recording
from .log.settle import Origin
from .orient.fusion import FusionResult, FusionStream, fuse
from .quaternion import (
    matrix_from_quaternion,
    quat_conj_multiply,
    quat_multiply,
    quat_normalize,
    quaternion_from_matrix,
    quaternion_from_rotvec,
    rotvec_from_matrix,
    rotvec_from_quaternion,
)
from .rotation import is_rotation, orthonormalize

__version__ = "0.1.0"


def read_log(path: str | os.PathLike, *, accel: str | Sequence[str] | None = None,
             gyro: str | Sequence[str] | None = None, mag: str | Sequence[str] | None = None,
             time: str | None = None, axes: str | None = None, accel_sign: str | None = None,
             accel_units: str | None = None, gyro_units: str | None = None, mag_units: str | None = None,
             mag_axes: str | None = None, time_units: str | None = None,
             location: str | Sequence[float] | None = None, date: str | datetime.date | None = None,
             delimiter: str | None = None) -> Recording:
    """Read a sensor log of any layout the command line reads into a :class:`Recording`.

    Parameters
    ----------
    path : str or os.PathLike
        A CSV (``,``, ``;``, tab), CSV.gz or Parquet file, a Sensor Logger folder or zip, a PX4 ULog.
{given}
    delimiter : {{",", ";", "tab", "|"}}, optional
        The CSV field delimiter (default: sniffed from the header line).

    What neither these, the layout nor the log's metadata say is taken from the data when the
    evidence is strong (:mod:`sensorframes.log.settle`); otherwise
    :class:`~sensorframes.log.settle.Unsettled` names every keyword still needed. A value that
    cannot be meant (a latitude of 95, axes that are not right-handed) is refused, naming its
    keyword, with ValueError. Imports the readers (pyarrow, and pyulog for ULog files) only when called.
    """
    stated = {name: value for name, value in locals().items() if name not in ("path", "delimiter")}
    from .log.given import given_facts
    from .readers.log import read_recording

    return read_recording(path, given_facts(stated), delimiter)


read_log.__doc__ = read_log.__doc__.format(given=textwrap.indent(keywords_doc(), "    "))


def listen(source: str, **keywords):
    """Orientation batches of a live source as it streams, an iterator of :class:`OrientationTable`
    (see :func:`sensorframes.readers.listen.listen` for the keywords): ``"sensor-logger://HOST:PORT"``
    serves Sensor Logger's HTTP push, ``"mavlink://udp:HOST:PORT"`` reads MAVLink. Imports the
    readers (and pymavlink for MAVLink) only when called."""
    from .readers.listen import listen as run

    return run(source, **keywords)


__all__ = [
    "OrientationTable",
    "Recording",
    "errors",
    "read_log",
    "listen",
    "units",
    "Inspection",
    "inspect_arrays",
    "FusionResult",
    "FusionStream",
    "CalibrationEvidence",
    "CalibrationRefused",
    "LinearAcceleration",
    "MagCalibration",
    "calibrate_magnetometer",
    "Verdict",
    "Origin",
    "ecompass",
    "quaternion",
    "linear_acceleration",
    "score_calibration",
    "declination",
    "fuse",
    "get_backend",
    "set_backend",
    "geomag",
    "ANDROID",
    "FRAMES",
    "NED",
    "WIN8",
    "Angles",
    "Frame",
    "android",
    "convert_matrix",
    "convert_quaternion",
    "convert_vector",
    "earth_axes",
    "frame",
    "from_scipy",
    "is_rotation",
    "lpf_orientation",
    "matrix_from_quaternion",
    "orthonormalize",
    "quat_conj_multiply",
    "quat_multiply",
    "quat_normalize",
    "quaternion_from_matrix",
    "quaternion_from_rotvec",
    "rotvec_from_matrix",
    "rotvec_from_quaternion",
    "to_scipy",
    "windows",
]


def __dir__() -> list[str]:
    """The public API (``__all__``), not every submodule the imports above have loaded."""
    return sorted(__all__)
