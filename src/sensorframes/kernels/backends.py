"""The registry of kernel backends: the readable NumPy kernels, or the Numba-compiled fused ones.

Like SciPy's ``spatial.transform`` (a Python facade with compiled kernels behind it), the public
functions call this module, and it calls a backend:

* ``"numpy"``: :mod:`sensorframes.kernels.euler`, NumPy only. The specification and the default:
  every compiled kernel is tested against it.
* ``"numba"``: :mod:`sensorframes.kernels.compiled`, one fused loop per call (the ``fast`` extra,
  ``pip install "sensorframes[fast]"``). Same NaN, ±inf, ±0, gimbal-lock and float32 behaviour;
  values within 1e-12 degrees of the NumPy kernels in float64 (in float32 within the NumPy path's
  own float32 rounding).

The choice, :func:`set_backend` or the environment variable ``SENSORFRAMES_BACKEND`` (read at
each call while :func:`set_backend` has not been called, or after ``set_backend(None)``):

* ``"auto"`` (the default): numba for a call of at least :data:`AUTO_MIN_SAMPLES` samples when
  numba can be imported, NumPy otherwise. numba is imported at the first such call, never by
  ``import sensorframes`` or a small call, so a single sample or the bundled sample log never
  waits for numba or a JIT.
* ``"numpy"``: always NumPy.
* ``"numba"``: always numba, whatever the size (an ImportError naming the extra if it is missing).

Which operations have a compiled kernel: matrix -> angles and quaternion -> angles (every frame;
``continuous=True`` unwraps their output in NumPy) and the eCompass. The others run on NumPy
under every setting.
"""

from __future__ import annotations

import os
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from . import euler as _euler

if TYPE_CHECKING:
    from ..frames import Frame

ENVIRONMENT_VARIABLE = "SENSORFRAMES_BACKEND"
"""The environment variable read while :func:`set_backend` has not chosen (values as :data:`CHOICES`)."""

CHOICES = ("auto", "numpy", "numba")

AUTO_MIN_SAMPLES = 1_000_000
"""Samples from which ``"auto"`` takes numba. The first such call of a process pays once for
importing numba and loading the cached machine code of every compiled kernel (measured on the
AMD EPYC of the README: 0.5 s and 0.75 s of CPU time; on the very first use on a machine,
compiling them, about 22 s of CPU), then every call saves about 70% of the NumPy kernels' time
(240 ms of 337 ms for 1e6 matrices -> angles). A process that handles fewer samples than this in
one call is not slowed down by a JIT; one that converts ~1e7 samples in all comes out ahead."""

_chosen: str | None = None
_compiled: ModuleType | None = None
_unavailable: str | None = None  # why numba could not be imported, once "auto" has tried


def set_backend(name: str | None) -> None:
    """Choose the kernels' backend for this process: ``"auto"``, ``"numpy"`` or ``"numba"``.

    ``None`` goes back to the environment variable ``SENSORFRAMES_BACKEND`` (``"auto"`` when it
    is unset). ``"numba"`` imports numba now, so that a missing extra is reported here.
    """
    global _chosen
    if name is not None:
        _check(name, "set_backend")
        if name == "numba":
            compiled()
    _chosen = name


def get_backend() -> str:
    """The setting in force: ``"auto"``, ``"numpy"`` or ``"numba"`` (see :func:`backend_for` for a call)."""
    if _chosen is not None:
        return _chosen
    return _check(os.environ.get(ENVIRONMENT_VARIABLE, "auto").strip().lower() or "auto", ENVIRONMENT_VARIABLE)


def backend_for(samples: int, auto: bool = True) -> str:
    """The backend a call of ``samples`` samples runs on, ``"numpy"`` or ``"numba"``.

    ``auto=False``: the caller's compiled kernel is not the faster one for this input (the
    float32 eCompass, which NumPy computes in float32 at twice the SIMD width), so ``"auto"``
    keeps NumPy; a forced ``"numba"`` still takes it.
    """
    setting = get_backend()
    if setting == "numpy" or samples == 0:
        return "numpy"
    if setting == "numba":
        compiled()
        return "numba"
    if not auto or samples < AUTO_MIN_SAMPLES or not available():
        return "numpy"
    return "numba"


def available() -> bool:
    """Whether numba can be imported (tries once, then remembers; imports it)."""
    global _unavailable
    if _compiled is not None:
        return True
    if _unavailable is not None:
        return False
    try:
        compiled()
    except ImportError as err:
        _unavailable = str(err)
        return False
    return True


def compiled() -> ModuleType:
    """The compiled kernels' module, imported (and numba with it) at the first call."""
    global _compiled
    if _compiled is None:
        try:
            from . import compiled as module
        except ImportError as err:
            raise ImportError(f"the numba backend needs numba: pip install \"sensorframes[fast]\" ({err})") from err
        _compiled = module
    return _compiled


def _check(name: str, where: str) -> str:
    if name not in CHOICES:
        raise ValueError(f"{where}: unknown backend {name!r}; choose one of {', '.join(CHOICES)}")
    return name


def _frame_arguments(frame: Frame) -> tuple[int, ...]:
    return (frame.outer_axis, frame.middle_axis, frame.parity, frame.rotation, int(frame.restricts_outer),
            frame.compass)


def _split(out: np.ndarray, lead: tuple[int, ...]):
    outer, middle, yaw, tilt, compass = (v.reshape(lead) for v in out)
    return outer, middle, yaw, compass, tilt


CHUNK = 65536
"""Samples per contiguous copy of a non-contiguous input for the compiled kernels (4.5 MB of float64
matrices): the copies stay small, and their cost is a fraction of the kernel's."""


def _run_compiled(kernel, frame: Frame, flat: np.ndarray, lead: tuple[int, ...]):
    """``kernel`` over the samples of ``flat`` (n, ...), C-contiguous chunk by chunk if it is not already."""
    n = flat.shape[0]
    out = np.empty((5, n), dtype=flat.dtype)
    args = _frame_arguments(frame)
    if flat.flags.c_contiguous:
        kernel(flat, out, *args)
    else:
        part = np.empty((5, min(n, CHUNK)), dtype=flat.dtype)
        for lo in range(0, n, CHUNK):
            hi = min(n, lo + CHUNK)
            buf = part if hi - lo == part.shape[1] else np.empty((5, hi - lo), dtype=flat.dtype)  # C-contiguous
            kernel(np.ascontiguousarray(flat[lo:hi]), buf, *args)
            out[:, lo:hi] = buf
    return _split(out, lead)


def matrix_angles(frame: Frame, R: np.ndarray):
    """``(outer, middle, yaw, compass, tilt)`` in degrees of float64 or float32 matrices ``R`` (..., 3, 3).

    The natural solution in the frame's ranges; the backend :func:`backend_for` picks.
    """
    lead = R.shape[:-2]
    n = int(np.prod(lead, dtype=np.int64))
    if backend_for(n) == "numpy":
        return _euler.angles_batch(frame, lead, R.dtype, _euler.matrix_elements(R))
    return _run_compiled(compiled().matrix_angles, frame, R.reshape(n, 3, 3), lead)


def quaternion_angles(frame: Frame, q: np.ndarray):
    """:func:`matrix_angles` of float64 or float32 quaternions ``q`` (..., 4), scalar first, any norm."""
    lead = q.shape[:-1]
    n = int(np.prod(lead, dtype=np.int64))
    if backend_for(n) == "numpy":
        return _euler.angles_batch(frame, lead, q.dtype, _euler.quaternion_elements(frame, q))
    return _run_compiled(compiled().quaternion_angles, frame, q.reshape(n, 4), lead)


def ecompass(columns, sign: float, a: np.ndarray, m: np.ndarray, R: np.ndarray, inclination: np.ndarray,
             threshold: float, min_horizontal: float) -> None:
    """The compiled eCompass: ``R`` (n, 3, 3) and ``inclination`` (n,), C-contiguous, from ``a`` and ``m`` (n, 3).

    For :func:`sensorframes.ecompass.ecompass` when :func:`backend_for` says ``"numba"``;
    ``columns`` are its ``(column, sign)`` of N, E and D, ``sign`` the accelerometer sign.
    """
    (cn, sn), (ce, se), (cd, sd) = columns
    args = (cn, ce, cd, float(sn), float(se), float(sd), float(sign), float(threshold), float(min_horizontal))
    kernel = compiled().ecompass
    if a.flags.c_contiguous and m.flags.c_contiguous:
        kernel(a, m, R, inclination, *args)
        return
    for lo in range(0, a.shape[0], CHUNK):  # e.g. one reading broadcast against many: contiguous chunks
        hi = min(a.shape[0], lo + CHUNK)
        kernel(np.ascontiguousarray(a[lo:hi]), np.ascontiguousarray(m[lo:hi]), R[lo:hi], inclination[lo:hi], *args)
