"""Filters of orientation streams (axis 0 is time).

:func:`lpf_orientation` is the reference implementation's ``fLPFOrientationQuaternion`` (NOTES,
"What the reference implementation does beyond the note"). The sensor-fusion entry point will
live here too.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from . import _arrays
from .quaternion import quat_conj_multiply, quat_multiply, quat_normalize, rotvec_from_quaternion

_NAN4 = (math.nan,) * 4
_NAN3 = (math.nan,) * 3
_ZERO3 = (0.0, 0.0, 0.0)


def lpf_orientation(
    q: ArrayLike, lpf: float, dt: float, initial: ArrayLike | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Low-pass filter an orientation quaternion stream: ``(q_filtered, omega)``.

    The reference's ``fLPFOrientationQuaternion``, exactly. For each sample n >= 1, with
    ``p = q_filtered[n-1]``:

    1. the step ``d = conj(p) q[n]`` (the rotation from the filtered orientation to the new one),
       with its sign chosen so that d0 >= 0 (the shorter way round, the same rotation);
    2. the gain ``k = min(1, lpf + 0.75 (1 - d0))``: ``lpf`` for small steps, rising linearly in
       ``1 - d0`` to 1 (all pass) for large ones;
    3. the applied step ``d'`` has vector part ``k (d1, d2, d3)`` and scalar part
       ``sqrt(1 - k² |(d1, d2, d3)|²)``, or 0 where rounding makes the square negative;
    4. ``omega[n]`` = rotation vector of ``d'`` (degrees, :func:`rotvec_from_quaternion`) / ``dt``;
    5. ``q_filtered[n] = p d'``, normalised with q0 >= 0.

    One stream ``(N, 4)`` runs a scalar loop (a few microseconds a sample); several streams
    ``(N, S, ..., 4)`` are vectorised across streams. A sample that is zero or not finite gives NaN
    in both outputs and leaves the filter state unchanged; a stream whose state is not set yet
    starts at its first good sample. Empty input gives empty outputs. float32 stays float32
    (computed in float64).

    Parameters
    ----------
    q : array_like, shape (N, ..., 4)
        Global->sensor orientation quaternions, scalar first, any sign and non-zero norm (normalised
        first); axis 0 is time and any further leading axes are independent streams.
    lpf : float
        Filter coefficient, a real number in (0, 1] (1: no filtering).
    dt : float
        Sample interval in seconds, finite and > 0.
    initial : array_like, shape (..., 4), optional
        The last filtered quaternion of an earlier chunk: sample 0 is then filtered from it too, so
        that chunks give the whole stream's result.

    Returns
    -------
    q_filtered : numpy.ndarray, shape (N, ..., 4)
        Filtered unit quaternions, scalar first, q0 >= 0. Without ``initial``, ``q_filtered[0]`` is
        ``q[0]`` normalised.
    omega : numpy.ndarray, shape (N, ..., 3)
        The "virtual gyro" angular rate in deg/s, in the sensor axes of ``p``; ``omega[0]`` is 0
        without ``initial``.

    Raises
    ------
    TypeError
        ``lpf`` or ``dt`` not a real number (a string such as ``"0.5"``, a bool, None); ``q`` or
        ``initial`` masked, complex or not numeric.
    ValueError
        ``q`` not of shape (N, ..., 4), ``lpf`` outside (0, 1] or NaN, or ``dt`` not finite and > 0.
    """
    lpf = _arrays.real_number(lpf, "lpf", low=0.0, low_open=True, high=1.0)
    dt = _arrays.real_number(dt, "dt", low=0.0, low_open=True, unit="s")
    q = _arrays.as_vectors(q, "q", 4)
    if q.ndim < 2:
        raise ValueError(f"q must have shape (N, ..., 4) with time on axis 0, got shape {q.shape}")
    dtype = q.dtype
    qn = quat_normalize(q.astype(np.float64, copy=False))
    state = None
    if initial is not None:
        given = _arrays.as_vectors(initial, "initial", 4).astype(np.float64)
        # an earlier chunk's last output is unit already: renormalising it could move it by an ulp,
        # and a chunked run must equal the whole one bit for bit
        unit = np.abs(np.einsum("...i,...i->...", given, given) - 1.0) <= 1e-14
        state = np.broadcast_to(np.where(unit[..., None], given, quat_normalize(given)), qn.shape[1:])
    if qn.shape[0] == 0:
        out, omega = qn.copy(), np.empty(qn.shape[:-1] + (3,))
    elif qn.ndim == 2:
        out, omega = _lpf_stream(qn, lpf, 1.0 / dt, state)
    else:
        out, omega = _lpf_streams(qn, lpf, 1.0 / dt, state)
    return out.astype(dtype, copy=False), omega.astype(dtype, copy=False)


def _lpf_stream(qn: np.ndarray, lpf: float, inv_dt: float, initial) -> tuple[np.ndarray, np.ndarray]:
    """One stream (N, 4) of unit quaternions (NaN rows for bad samples), with :mod:`math` floats.

    A NumPy call costs about a microsecond, so one stream is a plain loop over Python floats:
    the steps of :func:`lpf_orientation` written out, Hamilton products expanded.
    """
    sqrt, atan2 = math.sqrt, math.atan2
    scale = 2.0 * _arrays.RAD * inv_dt
    p = None
    if initial is not None and np.isfinite(initial).all():
        p = tuple(initial.tolist())
    out, rates = [], []
    put, rate = out.append, rates.append
    for q0, q1, q2, q3 in qn.tolist():
        if q0 != q0:  # quat_normalize made the whole row NaN
            put(_NAN4)
            rate(_NAN3)
            continue
        if p is None:
            p = (q0, q1, q2, q3)
            put(p)
            rate(_ZERO3)
            continue
        p0, p1, p2, p3 = p
        # 1. d = conj(p) q, with d0 >= 0
        d0 = p0 * q0 + p1 * q1 + p2 * q2 + p3 * q3
        d1 = p0 * q1 - p1 * q0 - p2 * q3 + p3 * q2
        d2 = p0 * q2 + p1 * q3 - p2 * q0 - p3 * q1
        d3 = p0 * q3 - p1 * q2 + p2 * q1 - p3 * q0
        if d0 < 0.0:
            d0, d1, d2, d3 = -d0, -d1, -d2, -d3
        # 2. gain, 3. scaled vector part and its scalar part
        k = lpf + 0.75 * (1.0 - d0)
        if k > 1.0:
            k = 1.0
        d1 *= k
        d2 *= k
        d3 *= k
        s2 = d1 * d1 + d2 * d2 + d3 * d3
        c = 1.0 - s2
        d0 = sqrt(c) if c > 0.0 else 0.0
        # 4. rotation vector (degrees) / dt: axis * 2 atan2(|v|, d0)
        s = sqrt(s2)
        f = scale * atan2(s, d0) / s if s > 0.0 else scale
        rate((d1 * f, d2 * f, d3 * f))
        # 5. p d, normalised with q0 >= 0
        n0 = p0 * d0 - p1 * d1 - p2 * d2 - p3 * d3
        n1 = p0 * d1 + p1 * d0 + p2 * d3 - p3 * d2
        n2 = p0 * d2 - p1 * d3 + p2 * d0 + p3 * d1
        n3 = p0 * d3 + p1 * d2 - p2 * d1 + p3 * d0
        r = 1.0 / sqrt(n0 * n0 + n1 * n1 + n2 * n2 + n3 * n3)
        if n0 < 0.0:
            r = -r
        p = (n0 * r, n1 * r, n2 * r, n3 * r)
        put(p)
    return np.array(out, dtype=np.float64), np.array(rates, dtype=np.float64)


def _lpf_streams(qn: np.ndarray, lpf: float, inv_dt: float, initial) -> tuple[np.ndarray, np.ndarray]:
    """Several streams (N, ..., 4), vectorised across the streams (a loop over time)."""
    good = _arrays.finite_rows(qn, 1)
    out = np.full(qn.shape, np.nan)
    omega = np.full(qn.shape[:-1] + (3,), np.nan)
    if initial is None:
        state = qn[0].copy()
        out[0] = state
        omega[0] = np.where(good[0][..., None], 0.0, np.nan)
        start = 1
        have = good[0].copy()  # streams whose state is set
    else:
        state = initial.copy()
        have = _arrays.finite_rows(state, 1)
        start = 0
    for n in range(start, qn.shape[0]):
        sample = qn[n]
        ok = good[n] & have
        d = quat_conj_multiply(state, sample)
        d = np.where(d[..., :1] < 0, -d, d)
        gain = np.minimum(1.0, lpf + 0.75 * (1.0 - d[..., 0]))
        step = np.empty_like(d)
        step[..., 1:] = d[..., 1:] * gain[..., None]
        step[..., 0] = np.sqrt(np.maximum(0.0, 1.0 - np.einsum("...i,...i->...", step[..., 1:], step[..., 1:])))
        new = quat_normalize(quat_multiply(state, step))
        rate = rotvec_from_quaternion(step) * inv_dt
        out[n] = np.where(ok[..., None], new, np.nan)
        omega[n] = np.where(ok[..., None], rate, np.nan)
        # streams that start late take their first good sample as the state
        first = good[n] & ~have
        out[n] = np.where(first[..., None], sample, out[n])
        omega[n] = np.where(first[..., None], 0.0, omega[n])
        state = np.where(ok[..., None], new, np.where(first[..., None], sample, state))
        have = have | good[n]
    return out, omega
