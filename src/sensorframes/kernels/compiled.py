"""Numba-compiled fused kernels: matrix -> angles, quaternion -> angles and the eCompass, one pass over memory.

Imported only by :mod:`sensorframes.kernels.backends`, and only when the ``numba`` backend is
chosen (the ``fast`` extra installed and a call large enough, or forced); ``import sensorframes``
never reaches this module. The readable NumPy kernels of :mod:`sensorframes.kernels.euler` stay
the specification: every step below is the step of ``natural_block``, ``ranges_in_place`` and
``compass_in_place`` (or of ``sensorframes.ecompass._ecompass_block``) of the same name, written
per sample so that one loop reads each matrix (quaternion, pair of readings) once and writes its
results once, where the NumPy kernels make one pass over a block per operation.

``atan2`` is the polynomial of :mod:`sensorframes.kernels.fastmath` with its six partial
fractions summed into one fraction ``N(z) / D(z)`` (one division instead of six): every ``w_i`` is
negative and every ``b_i`` positive, so all coefficients of ``N`` are negative and all of ``D``
positive, and Horner's rule on ``z = t²`` in [0, 1] adds terms of one sign only (no
cancellation). The coefficients are formed in exact rational arithmetic from the float64 terms and
rounded once. The results agree with the NumPy kernels to 1e-12 degrees in float64 (a few ulp of
the angle; ``tests/kernels/test_compiled_kernels.py`` holds it). Signed zeros, the ``(±0, ±0)``
and ``(±inf, ±inf)`` pairs and NaN give libm's values, which the NumPy path gets from
``fix_nan``.

float32 input is computed in float64 and each result is rounded to float32 before the range rule
reads it, so that a restricted angle that rounds up to 90 takes the other solution as in the
NumPy path; the values agree with the NumPy float32 path to its own float32 rounding (it computes
in float32), and are closer to the float64 angles.

The kernels are compiled for C-contiguous float64 and float32 arrays when this module is imported
(:mod:`sensorframes.kernels.backends` copies other layouts chunk by chunk), with ``cache=True`` so
that later processes load the machine code from numba's cache instead of compiling again.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numba
import numpy as np

from .fastmath import ATAN_TERMS


def _fraction_coefficients(terms) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """``sum_i w_i / (z + b_i) = N(z) / D(z)``: coefficients of N and D, highest power first.

    Exact in rationals, rounded to float64 once; ``D`` is monic of degree len(terms).
    """
    def times_linear(p, b):  # p(z) (z + b), highest power first
        return [*(u + b * v for u, v in zip(p + [Fraction(0)], [Fraction(0)] + p))]

    den = [Fraction(1)]
    for b, _ in terms:
        den = times_linear(den, Fraction(b))
    num = [Fraction(0)] * len(terms)
    for n, (_, w) in enumerate(terms):
        others = [Fraction(1)]
        for m, (b, _) in enumerate(terms):
            if m != n:
                others = times_linear(others, Fraction(b))
        num = [u + Fraction(w) * v for u, v in zip(num, others)]
    return tuple(float(c) for c in num), tuple(float(c) for c in den)


_RAD = 180.0 / math.pi
_NUM, _DEN = _fraction_coefficients(ATAN_TERMS["d"])
_N = tuple(c * _RAD for c in _NUM)  # the unit factor folded into N, as atan_core folds it into w_i
N0, N1, N2, N3, N4, N5 = _N
D0, D1, D2, D3, D4, D5, D6 = _DEN
QUARTER = _RAD * (math.pi / 2)  # the NumPy kernel's offset unit, scale * (pi / 2)
TINY = 1e-140  # below this the squares of h may underflow (float64 arithmetic throughout)
SAFE_SMALL, SAFE_BIG = 1e-290, 1e290  # |q|² range with exact squares (kernels.quaternion.SAFE_SQUARED)

_JIT = {"nogil": True, "cache": True, "error_model": "numpy"}


BLOCK = 1024
"""Samples per block: the nine elements of a block of matrices are first copied into contiguous
rows (the gather, with the frame's axes as run-time row numbers), then one branch-free loop over
those rows computes the angles, which the compiler vectorises; 9 x 1024 float64 stay in L1/L2."""


@numba.njit(inline="always", **_JIT)
def atan2d(y, x):
    """``atan2(y, x)`` in degrees, [-180, 180], with libm's signed zeros, infinities and NaN."""
    ax = abs(x)
    ay = abs(y)
    sw = ay > ax  # |y| > |x|: atan2 = ±90 ∓ atan(|x| / |y|); False for NaN
    mn = ax if sw else ay
    mx = ay if sw else ax
    t = mn / (mx if mx != 0.0 else 1.0)  # (±0, ±0): t = 0 and the octant rule gives libm's ±0 or ±180
    t = 1.0 if (mn == math.inf) & (mx == math.inf) else t  # (±inf, ±inf): libm's ±45 or ±135
    z = t * t
    num = ((((N0 * z + N1) * z + N2) * z + N3) * z + N4) * z + N5
    den = (((((z + D1) * z + D2) * z + D3) * z + D4) * z + D5) * z + D6
    a = t * (_RAD + z * (num / den))  # atan(t) in degrees, >= 0
    xn = math.copysign(1.0, x) < 0.0
    yn = math.copysign(1.0, y) < 0.0
    flip = (sw ^ xn) ^ yn
    m = np.int64(xn) + np.int64(xn ^ sw)  # the octant offset in quarter turns, times the sign of y
    k = m * (2 * np.int64(yn) - 1)
    a = -a if flip else a
    return a - k * QUARTER  # k = 0 subtracts +0.0: a -0.0 stays -0.0


@numba.njit(inline="always", **_JIT)
def column(e, restricted, rjk, rkk):
    """``_column_arguments`` for one sample: ``(x, y, sg)``, the z column reflected into x > 0 for a
    restricted outer angle (``sg`` = ±1, the reflection); +0.0 turns -0 into +0."""
    x = rkk + 0.0
    y = e * rjk + 0.0
    sg = math.copysign(1.0, x)
    sg = -1.0 if (x == 0.0) & (y > 0.0) else sg
    sg = sg if restricted else 1.0
    return x * sg, y * sg, sg


@numba.njit(inline="always", **_JIT)
def angles(e, s, x, y, h, ym, yt, rkk, rki, rji, rjj, rkj):
    """(outer, middle, yaw, tilt), degrees, natural solution: the four atan2 of ``natural_block``.

    ``(x, y)`` = h (cos a, sin a) of the outer angle, ``h`` times the reflection sign, ``ym`` the
    middle angle's first argument, ``yt`` tilt's first argument; yaw from
    ``h M[j, :] = x R[j, :] - e y R[k, :]``. Every choice by ``e`` and ``s`` is a select between
    values computed for both, so that the loop stays branch-free.
    """
    a = y * rki
    w = x * rji
    p = a - w
    q = w - a
    r = a + w
    yy = (p if s > 0 else q) if e > 0 else (r if s > 0 else -r)
    xa = x * rjj
    xb = y * rkj
    xy = xa - xb if e > 0 else xa + xb
    y0 = -y if s < 0 else y
    return atan2d(y0, x), atan2d(ym, h), atan2d(yy, xy), atan2d(yt, rkk)


@numba.njit(**_JIT)
def careful(E, n, i, j, e, s, restricted):
    """Sample ``n`` of the block ``E`` where ``h`` < TINY: hypot, and (x, y) normalised (1, 0 at h = 0)."""
    k = 2
    rjk, rik, rkk = E[3 * j + k, n], E[3 * i + k, n], E[3 * k + k, n]
    x, y, sg = column(e, restricted, rjk, rkk)
    ym = rik * (-e * s)
    h = math.hypot(x, y)
    yt = math.hypot(ym, y)
    d = 1.0 if h == 0.0 else h
    x = 1.0 if h == 0.0 else x / d
    y /= d
    return angles(e, s, x, y, h * sg, ym, yt, rkk, E[3 * k + i, n], E[3 * j + i, n], E[3 * j + j, n],
                  E[3 * k + j, n])


@numba.njit(inline="always", **_JIT)
def ranges(out, c, restricted, compass):
    """``ranges_in_place`` and ``compass_in_place`` for column ``c`` of ``out`` (outer, middle, yaw, tilt, compass).

    Each step stores its value and reads it back, so that the next sees it rounded to the output
    dtype, as the NumPy kernels (which compute in that dtype) do; every store is unconditional.
    """
    v = out[2, c]
    out[2, c] = v + (360.0 if v < 0.0 else 0.0)  # yaw into [0, 360); -0.0 + 0.0 = +0.0
    v = out[2, c]
    out[2, c] = v - 360.0 if v >= 360.0 else v
    o = out[0, c]
    mid = out[1, c]
    mid = mid - 360.0 if (mid >= 180.0) & restricted else mid
    out[1, c] = mid
    other = (o >= 90.0) & restricted  # other_solution_below_90
    out[0, c] = o - 180.0 if other else (o - 360.0 if (o >= 180.0) & (not restricted) else o)
    out[1, c] = 180.0 - out[1, c] if other else out[1, c]
    mid = out[1, c]
    out[1, c] = mid - 360.0 if other & (mid >= 180.0) else mid
    out[2, c] = out[2, c] + 180.0 if other else out[2, c]
    v = out[2, c]
    out[2, c] = v - 360.0 if other & (v >= 360.0) else v
    out[4, c] = 360.0 - out[2, c] if compass < 0 else out[2, c]
    v = out[4, c]
    out[4, c] = v - 360.0 if v >= 360.0 else v


@numba.njit(**_JIT)
def block_angles(E, bad, m, out, lo, i, j, e, s, restricted, compass):
    """Angles of the ``m`` samples of block ``E`` (9, BLOCK; row 3 r + c is element (r, c), any positive
    multiple of the matrix) into ``out[:, lo:lo + m]``; NaN in all five for a sample with a NaN or
    infinite element. ``bad`` is scratch (BLOCK,)."""
    k = 2
    rj, ri, rk = 3 * j, 3 * i, 3 * k
    ei = np.float64(e)
    mes = np.float64(-e * s)
    tiny = False
    nonfinite = False
    base = np.uint64(lo)  # unsigned column numbers: no negative-index wraparound, which stops the vectoriser
    for n in range(m):
        rkk = E[rk + k, n]
        x, y, sg = column(ei, restricted, E[rj + k, n], rkk)
        h = math.sqrt(x * x + y * y)
        ym = E[ri + k, n] * mes
        yt = math.sqrt(y * y + ym * ym)
        tiny |= h < TINY
        a = angles(e, s, x, y, h * sg, ym, yt, rkk, E[rk + i, n], E[rj + i, n], E[rj + j, n], E[rk + j, n])
        c = base + np.uint64(n)
        out[0, c], out[1, c], out[2, c], out[3, c] = a
        ranges(out, c, restricted, compass)
        # a non-finite element makes the sum of the elements times 0 NaN (inf * 0 is NaN); 0 otherwise
        bad[n] = ((E[0, n] * 0.0 + E[1, n] * 0.0) + (E[2, n] * 0.0 + E[3, n] * 0.0)
                  + ((E[4, n] * 0.0 + E[5, n] * 0.0) + (E[6, n] * 0.0 + E[7, n] * 0.0)) + E[8, n] * 0.0)
        nonfinite |= bad[n] != 0.0
    if not (tiny or nonfinite):
        return
    for n in range(m):  # the rare samples, one by one
        c = lo + n
        if tiny:
            rkk, rjk = E[rk + k, n], E[rj + k, n]
            x, y, sg = column(ei, restricted, rjk, rkk)
            if math.sqrt(x * x + y * y) < TINY:
                out[0, c], out[1, c], out[2, c], out[3, c] = careful(E, n, i, j, e, s, restricted)
                ranges(out, c, restricted, compass)
        if bad[n] != 0.0:
            for row in range(5):
                out[row, c] = math.nan


def _signatures(rank: int) -> list:
    # C-contiguous input, typed read-only (writable arrays convert to it): a gather with run-time
    # strides (layout "A") took twice as long; the caller makes other layouts contiguous in chunks
    return [numba.void(numba.types.Array(t, rank, "C", readonly=True), numba.types.Array(t, 2, "C"),
                       *(numba.int64,) * 6)
            for t in (numba.float64, numba.float32)]


@numba.njit(_signatures(3), **_JIT)
def matrix_angles(R, out, i, j, e, s, restricted, compass):
    """``out[:, n]`` = (outer, middle, yaw, tilt, compass) in degrees of the matrices ``R`` (n, 3, 3).

    NaN in all five for a matrix with a NaN or infinite element. ``i``, ``j``: the frame's outer
    and middle axes, ``e`` its parity, ``s`` its rotation sign, ``restricted`` 1 where the outer
    angle is the range-restricted one, ``compass`` its compass sign.
    """
    E = np.empty((9, BLOCK))
    bad = np.empty(BLOCK)
    for lo in range(0, R.shape[0], BLOCK):
        m = min(BLOCK, R.shape[0] - lo)
        for n in range(m):
            r = np.uint64(lo) + np.uint64(n)  # unsigned: no negative-index wraparound
            for a in range(3):
                for b in range(3):
                    E[3 * a + b, n] = R[r, a, b]
        block_angles(E, bad, m, out, lo, i, j, e, s, restricted == 1, compass)


@numba.njit(_signatures(2), **_JIT)
def quaternion_angles(q, out, i, j, e, s, restricted, compass):
    """:func:`matrix_angles` of the quaternions ``q`` (n, 4), scalar first, any non-zero norm.

    From ``|q|² R / 2`` (the formula of ``kernels.euler.quaternion_elements``, no square root); a
    row whose ``|q|²`` is outside the range of exact squares is divided by its largest component
    first, and a zero or non-finite row gives NaN in all five.
    """
    E = np.empty((9, BLOCK))
    bad = np.empty(BLOCK)
    for lo in range(0, q.shape[0], BLOCK):
        m = min(BLOCK, q.shape[0] - lo)
        for n in range(m):
            r = np.uint64(lo) + np.uint64(n)  # unsigned: no negative-index wraparound
            q0, q1, q2, q3 = np.float64(q[r, 0]), np.float64(q[r, 1]), np.float64(q[r, 2]), np.float64(q[r, 3])
            u = q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3
            odd = not ((u > SAFE_SMALL) & (u < SAFE_BIG))  # NaN fails both
            big = max(max(abs(q0), abs(q1)), max(abs(q2), abs(q3)))
            d = 1.0 / big if odd else 1.0  # a zero row becomes inf * 0 = NaN here, an inf row inf * 0 too
            q0, q1, q2, q3 = q0 * d, q1 * d, q2 * d, q3 * d
            a, b, c, f = q0 * q0, q1 * q1, q2 * q2, q3 * q3
            E[0, n] = ((a + b) - (c + f)) * 0.5
            E[4, n] = ((a - b) + (c - f)) * 0.5
            E[8, n] = ((a - b) - (c - f)) * 0.5
            # OFF_DIAGONAL of kernels.quaternion: |q|² R[m, n] / 2 = q_u q_v + sign q0 q_w
            E[1, n] = q1 * q2 + q0 * q3
            E[3, n] = q1 * q2 - q0 * q3
            E[2, n] = q1 * q3 - q0 * q2
            E[6, n] = q1 * q3 + q0 * q2
            E[5, n] = q2 * q3 + q0 * q1
            E[7, n] = q2 * q3 - q0 * q1
        block_angles(E, bad, m, out, lo, i, j, e, s, restricted == 1, compass)


@numba.njit(inline="always", **_JIT)
def cross(u0, u1, u2, v0, v1, v2):
    return u1 * v2 - u2 * v1, u2 * v0 - u0 * v2, u0 * v1 - u1 * v0


_ECOMPASS = [numba.void(numba.types.Array(t, 2, "C", readonly=True), numba.types.Array(t, 2, "C", readonly=True),
                        numba.types.Array(t, 3, "C"), numba.types.Array(t, 1, "C"), *(numba.int64,) * 3,
                        *(numba.float64,) * 6)
             for t in (numba.float64, numba.float32)]


@numba.njit(**_JIT)
def ecompass_block(a, m, W, inclination, lo, k, cn, ce, cd, sn, se, sd, sign, threshold, min_horizontal):
    """Samples ``lo`` to ``lo + k`` of :func:`ecompass` into the rows of ``W`` (9, BLOCK) and ``inclination``."""
    scale = 2.0 * sd * _RAD
    both = sn * se * sd > 0.0
    base = np.uint64(lo)  # unsigned: no negative-index wraparound, which stops the vectoriser
    for n in range(k):
        r = base + np.uint64(n)
        ax, ay, az = np.float64(a[r, 0]), np.float64(a[r, 1]), np.float64(a[r, 2])
        mx, my, mz = np.float64(m[r, 0]), np.float64(m[r, 1]), np.float64(m[r, 2])
        norm_a = math.sqrt(ax * ax + ay * ay + az * az)
        w = sd * sign / norm_a
        d0, d1, d2 = ax * w, ay * w, az * w
        e0, e1, e2 = cross(d0, d1, d2, mx, my, mz)
        c2 = e0 * e0 + e1 * e1 + e2 * e2
        norm_c = math.sqrt(c2)
        m_down = mx * d0 + my * d1 + mz * d2
        field = m_down * m_down + c2
        t = m_down / (math.sqrt(field) + norm_c)
        z = t * t
        num = ((((N0 * z + N1) * z + N2) * z + N3) * z + N4) * z + N5
        den = (((((z + D1) * z + D2) * z + D3) * z + D4) * z + D5) * z + D6
        inc = t * (scale + z * ((num / den) * (scale / _RAD)))
        inc = 90.0 if inc > 90.0 else inc
        inc = -90.0 if inc < -90.0 else inc
        w = se * sd / norm_c
        e0, e1, e2 = e0 * w, e1 * w, e2 * w
        p0, p1, p2 = cross(e0, e1, e2, d0, d1, d2)
        q0, q1, q2 = cross(d0, d1, d2, e0, e1, e2)  # not -p: the NumPy kernel's rounding of the zeros
        n0, n1, n2 = (p0 if both else q0), (p1 if both else q1), (p2 if both else q2)
        ok = (c2 - field * (min_horizontal * min_horizontal) > 0.0) & (norm_a >= threshold)
        bad = 0.0 if ok else math.nan  # added to every output: NaN where the sample is degenerate
        W[cn, n], W[3 + cn, n], W[6 + cn, n] = n0 + bad, n1 + bad, n2 + bad
        W[ce, n], W[3 + ce, n], W[6 + ce, n] = e0 + bad, e1 + bad, e2 + bad
        W[cd, n], W[3 + cd, n], W[6 + cd, n] = d0 + bad, d1 + bad, d2 + bad
        inclination[r] = inc + bad


@numba.njit(_ECOMPASS, **_JIT)
def ecompass(a, m, R, inclination, cn, ce, cd, sn, se, sd, sign, threshold, min_horizontal):
    """``sensorframes.ecompass._ecompass_block`` per sample: ``R`` (n, 3, 3) and ``inclination`` (n,) in degrees.

    ``a`` and ``m`` (n, 3) are the readings; ``(cn, sn)``, ``(ce, se)``, ``(cd, sd)`` the column and
    sign of N, E and D in R (``_basis_columns``), ``sign`` the frame's accelerometer sign,
    ``threshold`` = free_fall g. The steps and their order are those of the NumPy kernel:
    ``D' = sD sign a / |a|``, ``E' ∝ D' x m``, ``N' = ±(E' x D')``, the inclination as the half
    angle ``2 atan((m.D) / (|m| + |D x m|))``; NaN in both outputs of a degenerate sample. Each
    block is computed into contiguous rows (element (r, c) in row 3 r + c), which the compiler
    vectorises, then copied into R sample by sample.
    """
    W = np.empty((9, BLOCK))
    for lo in range(0, a.shape[0], BLOCK):
        k = min(BLOCK, a.shape[0] - lo)
        ecompass_block(a, m, W, inclination, lo, k, cn, ce, cd, sn, se, sd, sign, threshold, min_horizontal)
        for n in range(k):
            r = np.uint64(lo) + np.uint64(n)  # unsigned: no negative-index wraparound
            for row in range(3):
                for col in range(3):
                    R[r, row, col] = W[3 * row + col, n]
