"""``atan2`` from NumPy's vectorised arithmetic, for the block kernels (no scalar libm call).

On a processor without AVX-512, NumPy's ``arctan2`` is a loop over the platform's scalar libm
(about 25-50 ns an element), while its multiply, add, divide, minimum and comparisons run in SIMD
registers (well under 1 ns an element on a block in cache). :func:`atan2_into` computes
``atan2(y, x)`` (times a unit factor, e.g. degrees per radian) from those only:

* octant reduction: ``t = min(|x|, |y|) / max(|x|, |y|)`` in [0, 1], exact to rounding;
* ``atan(t) = t (1 + z g(z))`` with ``z = t²`` and ``g`` a minimax rational function written as
  partial fractions, ``g(z) = sum_i w_i / (z + b_i)`` (poles ``-b_i`` on the negative axis, all
  ``w_i < 0``: no cancellation between the terms). float64 uses 6 terms (maximum relative error
  of the approximation itself 7e-18 over [0, 1]), float32 3 terms (1e-9), computed in float32;
* the octant's sign and offset (0, ±90, ±180 degrees) from the sign bits of x and y and from
  ``|y| > |x|``, as small integers, applied by one multiplication and one subtraction, so that the
  result for ``y = ±0`` keeps the sign of zero exactly as libm does.

Measured against ``np.arctan2`` (glibc 2.36's libm) over 1e7 random pairs of every magnitude
and sign, near the octant boundary and near the axes (``python -m benchmarks.accuracy.fastmath``): at most
2 ulp in float64 and 3 ulp in float32 for the angle in radians; against the exact value (extended
precision) at most 2.4 and 2.5 ulp, where libm itself is within 0.5 and 1.5 ulp. In degrees
(``scale``), as the kernels use it, within 3 ulp of libm's radians times 180/pi. Signed zeros,
±inf and NaN give exactly libm's results: the kernel's NaN cases (``(±0, ±0)``, ``(±inf, ±inf)``,
NaN in) are recomputed by ``np.arctan2`` (:func:`fix_nan`, as :func:`atan2` does); a caller of
:func:`atan2_into` that never passes such pairs may skip that step. ``tests/kernels/test_fastmath.py``
holds these bounds on a smaller sample.

The coefficients come from ``python -m benchmarks.tools.fit_atan`` (Lawson's iteration for the minimax
rational fit, in 150-bit arithmetic, converted to partial fractions).
"""

from __future__ import annotations

import numpy as np

ATAN_TERMS = {
    "d": (
        (1.0445435709726503, -0.05474016657933188),
        (1.2590130313297476, -0.1169707184210705),
        (1.772631627751572, -0.15979583916152623),
        (2.991195328177156, -0.18310493137707104),
        (6.591914033915669, -0.19261052769684484),
        (26.219394833364962, -0.19509532891234935),
    ),
    "f": (
        (1.149696741241106, -0.1674900771648488),
        (2.125441960346847, -0.3067854199914094),
        (8.059765095025382, -0.34908210240673476),
    ),
}
"""By dtype character, ``(b_i, w_i)`` of ``atan(t) = t + t z sum_i w_i / (z + b_i)``, ``z = t²``."""

BLOCK = 16384
"""Samples per block of the kernels built on this module (angles, eCompass). Each NumPy call costs
about a microsecond before it touches an element; 16384-sample blocks (4 x 16384 stacked atan2
arguments) make that a few hundredths of a nanosecond an element, and their scratch (a few MB)
still stays in the last-level cache."""

FLOAT_SCRATCH = 5
"""Rows of float scratch :func:`atan2_into` needs."""
INT_SCRATCH = 4
"""Rows of int8 scratch :func:`atan2_into` needs."""


def atan_core(t: np.ndarray, z: np.ndarray, g: np.ndarray, w: np.ndarray, scale: float) -> np.ndarray:
    """``g = scale * atan(t)`` for ``t`` in [0, 1] (either sign: the result is odd in ``t``).

    ``atan(t) scale = t (scale + z sum_i scale w_i / (z + b_i))``, ``z = t²``; ``z`` and ``w`` are
    scratch. Every array has ``t``'s shape and dtype.
    """
    terms = ATAN_TERMS[t.dtype.char]
    np.multiply(t, t, out=z)
    (b, c), rest = terms[0], terms[1:]
    np.add(z, b, out=g)
    np.divide(c * scale, g, out=g)
    for b, c in rest:
        np.add(z, b, out=w)
        np.divide(c * scale, w, out=w)
        g += w
    g *= z
    g += scale
    g *= t
    return g


def atan2_into(y, x, out, f, k, scale: float) -> None:
    """``out = scale * atan2(y, x)``, in [-180, 180] degrees for ``scale`` = degrees per radian.

    ``y``, ``x`` and ``out`` have one shape and float dtype; ``f`` is float scratch of shape
    ``(FLOAT_SCRATCH,) + y.shape``, ``k`` int8 scratch ``(INT_SCRATCH,) + y.shape``; ``out`` may
    not share memory with them or with ``y`` and ``x``. Exact to the bound of the module docstring
    for finite ``(y, x)`` not both zero; NaN for ``(±0, ±0)`` and ``(±inf, ±inf)`` (see :func:`atan2`).
    """
    ax, ay, t, g, w = f
    xn, yn, sw, c = (k[0].view(bool), k[1].view(bool), k[2].view(bool), k[3])
    np.abs(x, out=ax)
    np.abs(y, out=ay)
    np.greater(ay, ax, out=sw)  # |y| > |x|: atan2 = ±90 ∓ atan(|x| / |y|)
    np.minimum(ax, ay, out=t)
    np.maximum(ax, ay, out=ax)
    np.divide(t, ax, out=t)
    np.signbit(x, out=xn)
    np.signbit(y, out=yn)
    atan_core(t, ax, g, w, scale)  # g = scale atan(t) >= 0
    # with A = atan(t): atan2 = s A + o, s = -1 if sw ^ xn ^ yn else +1, o = 90 sign(y) m, m = xn + (xn ^ sw)
    cb = c.view(bool)
    np.logical_xor(sw, xn, out=cb)
    np.logical_xor(cb, yn, out=cb)
    np.multiply(c, -2, out=c)
    c += 1
    np.copyto(ay, c)
    g *= ay
    np.logical_xor(xn, sw, out=sw)
    np.add(xn.view(np.int8), sw.view(np.int8), out=c)  # m in {0, 1, 2}
    xi = xn.view(np.int8)
    np.multiply(yn.view(np.int8), 2, out=xi)
    xi -= 1
    np.multiply(c, xi, out=c)  # -o in units of 90 degrees
    np.copyto(ay, c)
    ay *= scale * (np.pi / 2)
    # out = g + o = g - ay; ay is +0.0 where o = 0, so that -0.0 stays -0.0
    np.subtract(g, ay, out=out)


def atan2(y, x, degrees: bool = False) -> np.ndarray:
    """``np.arctan2(y, x)`` (radians, or degrees) by :func:`atan2_into`, block by block.

    For the tests and the accuracy benchmark: broadcasts like ``np.arctan2``, float32 stays
    float32 (everything else float64), and the pairs the kernel gives NaN for are recomputed by
    ``np.arctan2`` so that every special value matches libm.
    """
    y, x = np.broadcast_arrays(np.asarray(y), np.asarray(x))
    dtype = np.float32 if np.result_type(y, x) == np.float32 else np.float64
    yf, xf = (np.ascontiguousarray(v, dtype=dtype).reshape(-1) for v in (y, x))
    out = np.empty(yf.shape, dtype=dtype)
    scale = 180.0 / np.pi if degrees else 1.0
    block = 16384
    size = min(block, yf.size)
    f = np.empty((FLOAT_SCRATCH, size), dtype=dtype)
    k = np.empty((INT_SCRATCH, size), dtype=np.int8)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore", under="ignore"):
        for lo in range(0, yf.size, block):
            hi = min(yf.size, lo + block)
            m = hi - lo
            atan2_into(yf[lo:hi], xf[lo:hi], out[lo:hi], f[:, :m], k[:, :m], scale)
        fix_nan(yf, xf, out, scale)
    return out.reshape(y.shape)


def fix_nan(y: np.ndarray, x: np.ndarray, out: np.ndarray, scale: float) -> None:
    """Where ``out`` is NaN, ``out = scale * np.arctan2(y, x)`` (libm for the special pairs)."""
    if np.isnan(out.min()) if out.size else False:
        bad = np.isnan(out)
        out[bad] = np.arctan2(y[bad], x[bad]) * out.dtype.type(scale)
