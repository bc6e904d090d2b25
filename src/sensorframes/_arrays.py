"""Input checking shared by every public function.

The contract (docs/contract.md): a wrong shape raises ``ValueError`` naming the argument, the
shape received and the shape expected; a non-numeric dtype (strings, objects, complex, bool) raises
``TypeError``; float32 stays float32 and every other numeric input is computed in float64. A NumPy
masked array raises ``TypeError``: its mask would otherwise be dropped silently by ``np.asarray``,
and what a masked sample means (missing? to be skipped?) is the caller's to say, with
``np.ma.filled(a, np.nan)``. A numeric parameter (a coefficient, a threshold, a rate) is one real
number (:func:`real_number`): anything else is a ``TypeError`` and a value outside its range a
``ValueError``, both naming the parameter and the range.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np


def result_dtype(*values) -> np.dtype:
    """float32 when NumPy's promotion of the inputs gives float32, else float64.

    Python scalars are "weak" under NumPy's promotion rules, so ``frame.matrix(roll32, 0.0, 0.0)``
    stays float32.
    """
    for v in values:
        refuse_masked(v, "an input")
    values = [v if isinstance(v, (int, float, np.generic, np.ndarray)) else np.asarray(v) for v in values]
    try:
        common = np.result_type(*values)
    except TypeError as exc:  # e.g. str mixed with numbers
        raise TypeError(f"inputs must be real numbers: {exc}") from None
    return np.dtype(np.float32) if common == np.float32 else np.dtype(np.float64)


def refuse_masked(value, name: str) -> None:
    """``TypeError`` for a ``numpy.ma.MaskedArray``, whose mask ``np.asarray`` would drop silently."""
    if isinstance(value, np.ma.MaskedArray):
        raise TypeError(f"{name} is a masked array (numpy.ma), whose mask would be ignored; pass "
                        "np.ma.filled(array, np.nan) "
                        "to make masked samples NaN (NaN in every output of that sample)")


def checked_array(value, name: str, kinds: str = "iuf") -> np.ndarray:
    """``np.asarray(value)``, refused with ``TypeError`` when masked or of a dtype kind not in ``kinds``.

    ``kinds`` are NumPy dtype kinds: ``"iuf"`` (integers and floats, the default) refuses bool,
    complex (the imaginary part would be dropped), strings and objects; a time column may add
    ``"mM"`` (timedelta64, datetime64).
    """
    refuse_masked(value, name)
    arr = np.asarray(value)
    if arr.dtype.kind not in kinds:
        raise TypeError(f"{name} must hold real numbers, got dtype {arr.dtype}")
    return arr


def as_real(value, name: str, dtype: np.dtype | None = None) -> np.ndarray:
    """``value`` as a real floating array (float32 kept, everything else float64)."""
    arr = checked_array(value, name)
    if dtype is None:
        dtype = np.dtype(np.float32) if arr.dtype == np.float32 else np.dtype(np.float64)
    return arr.astype(dtype, copy=False)


def as_vectors(value, name: str, size: int, dtype: np.dtype | None = None) -> np.ndarray:
    """An array of shape ``(..., size)``."""
    arr = as_real(value, name, dtype)
    if arr.ndim < 1 or arr.shape[-1] != size:
        raise ValueError(f"{name} must have shape (..., {size}), got shape {arr.shape}")
    return arr


def as_matrices(value, name: str, dtype: np.dtype | None = None) -> np.ndarray:
    """An array of shape ``(..., 3, 3)``."""
    arr = as_real(value, name, dtype)
    if arr.ndim < 2 or arr.shape[-2:] != (3, 3):
        raise ValueError(f"{name} must have shape (..., 3, 3), got shape {arr.shape}")
    return arr


def _range_text(low: float | None, high: float | None, low_open: bool, high_open: bool) -> str:
    if low is not None and high is not None:
        return f"in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
    if low is not None:
        return f"{'>' if low_open else '>='} {low:g}"
    if high is not None:
        return f"{'<' if high_open else '<='} {high:g}"
    return ""


def real_number(value: Any, name: str, *, low: float | None = None, high: float | None = None,
                low_open: bool = False, high_open: bool = False, unit: str = "") -> float:
    """A scalar numeric parameter as a finite float, checked against its range.

    Parameters
    ----------
    value
        A real number: a Python ``int`` or ``float``, a NumPy integer or floating scalar, or a 0-d
        array of one. Not a bool (``True`` is no coefficient), a string (``"0.5"``), a complex number,
        ``None`` or an array of several values.
    name : str
        The parameter's name, for the messages.
    low, high : float, optional
        The range's bounds (None: unbounded on that side); ``low_open``/``high_open`` exclude them.
    unit : str
        Named in the messages (e.g. ``"s"``, ``"Hz"``).

    Returns
    -------
    float

    Raises
    ------
    TypeError
        Not a real number.
    ValueError
        NaN, infinite or outside the range; the message names the parameter and the range.
    """
    if isinstance(value, np.ndarray) and value.ndim == 0 and not isinstance(value, np.ma.MaskedArray):
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {short(value)}")
    number = float(value)
    ok = math.isfinite(number)
    if ok and low is not None:
        ok = number > low if low_open else number >= low
    if ok and high is not None:
        ok = number < high if high_open else number <= high
    if not ok:
        bounds = _range_text(low, high, low_open, high_open)
        raise ValueError(f"{name} must be a finite number{' ' + bounds if bounds else ''}"
                         f"{' ' + unit if unit else ''}, got {short(value)}")
    return number


def one_of(value: Any, choices, name: str) -> str:
    """``value`` if it is one of the strings ``choices``, else ``ValueError`` naming ``name`` and the choices."""
    choices = tuple(choices)
    if not (isinstance(value, str) and value in choices):
        raise ValueError(f"{name} must be one of {', '.join(repr(c) for c in choices)}, got {short(value)}")
    return str(value)


def short(value: Any, limit: int = 80) -> str:
    """``repr(value)``, cut to ``limit`` characters (error messages stay one bounded line)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def broadcast_shape(**shapes: tuple[int, ...]) -> tuple[int, ...]:
    """The broadcast of the named leading shapes, or a ``ValueError`` naming them all."""
    try:
        return np.broadcast_shapes(*shapes.values())
    except ValueError:
        listed = ", ".join(f"{name} {shape}" for name, shape in shapes.items())
        raise ValueError(f"leading shapes do not broadcast: {listed}") from None


def finite_rows(arr: np.ndarray, trailing: int) -> np.ndarray:
    """True where every element of the last ``trailing`` axes is finite."""
    ok = np.isfinite(arr)
    return ok.all(axis=tuple(range(-trailing, 0))) if trailing else ok


def reduce_degrees(angle: np.ndarray) -> np.ndarray:
    """Angles in degrees reduced exactly into (-360, 360): ``np.fmod(angle, 360)``, exact in floating point.

    Reducing in degrees before the conversion to radians makes the matrix of a huge angle that of its
    remainder (``1e20`` degrees is exactly ``280 (mod 360)``; in radians ``1e20 * pi/180`` has lost every
    digit of the turn). Angles already inside (-360, 360) are returned as they are (``fmod`` would leave
    them unchanged); NaN and infinities become NaN.
    """
    with np.errstate(invalid="ignore"):
        if angle.size == 0 or np.abs(angle).max() < 360:  # NaN fails the comparison: reduced (to NaN)
            return angle
        return np.fmod(angle, angle.dtype.type(360))


ROTATION_TOL = 1e-2
"""Largest element of ``|R Rᵀ - I|`` of a matrix still read as a rotation (:func:`near_rotation`).

Float32 rounding (1e-7) and the contract's slightly non-orthonormal matrices (elements up to 1e-3
off, which move ``R Rᵀ`` by at most ``2 sqrt(3) 1e-3``) are well inside it; a zero, singular,
scaled or arbitrary matrix is far outside."""


def near_rotation(R: np.ndarray, tol: float) -> np.ndarray:
    """True where ``R (..., 3, 3)`` is within ``tol`` of a proper rotation: ``max|R Rᵀ - I| <= tol``, ``det R > 0``.

    False for a sample with a NaN or infinite element, or whose products overflow. Computed block by
    block in the dtype of ``R``, on contiguous rows of the nine elements (no ``(n, 3, 3)``
    temporaries).
    """
    lead = R.shape[:-2]
    flat = R.reshape(-1, 9)
    n = flat.shape[0]
    ok = np.empty(n, dtype=bool)
    size = min(n, BLOCK)
    e = np.empty((9, size), dtype=R.dtype)  # row 3r + c: element (r, c) of each matrix of the block
    t = np.empty((4, size), dtype=R.dtype)
    with np.errstate(invalid="ignore", over="ignore"):
        for lo in range(0, n, BLOCK):
            k = min(n, lo + BLOCK) - lo
            ek, tk = (e, t) if k == size else (e[:, :k], t[:, :k])
            np.copyto(ek, flat[lo:lo + k].T)
            _near_rotation_block(ek, tk, tol, ok[lo:lo + k])
    return ok.reshape(lead)


_GRAM = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


def _near_rotation_block(e: np.ndarray, t: np.ndarray, tol: float, out: np.ndarray) -> None:
    """:func:`near_rotation` of the element rows ``e`` (9, k) of a block into ``out``; ``t`` (4, k) is scratch.

    Every element of ``R Rᵀ - I`` (row r times row s, less 1 on the diagonal) and the determinant (row 0
    dotted with row 1 cross row 2), computed in place on whole rows.
    """
    err, g, p, det = t
    err.fill(0)
    for r, c in _GRAM:
        u, v = e[3 * r:3 * r + 3], e[3 * c:3 * c + 3]
        np.multiply(u[0], v[0], out=g)
        for m in (1, 2):
            np.multiply(u[m], v[m], out=p)
            g += p
        if r == c:
            g -= 1
        np.abs(g, out=g)
        np.maximum(err, g, out=err)
    a, b, c, d, f, h, i, j, w = e
    np.multiply(f, w, out=g)
    np.multiply(h, j, out=p)
    g -= p
    np.multiply(a, g, out=det)
    np.multiply(h, i, out=g)
    np.multiply(d, w, out=p)
    g -= p
    g *= b
    det += g
    np.multiply(d, j, out=g)
    np.multiply(f, i, out=p)
    g -= p
    g *= c
    det += g
    np.less_equal(err, tol, out=out)
    out &= det > 0


# Block size of the batch kernels: one block of input and its temporaries (a few hundred kB) stays
# in the CPU cache, so each sample is read from memory once, and the temporaries cost a few blocks
# instead of a few full-length arrays. The Python loops are over blocks, not samples.
BLOCK = 4096

DEG = np.pi / 180.0
"""Radians per degree."""
RAD = 180.0 / np.pi
"""Degrees per radian."""


def norm(v: np.ndarray) -> np.ndarray:
    """Euclidean norm over the last axis (no BLAS: its threads fight over busy cores)."""
    return np.sqrt(np.einsum("...i,...i->...", v, v))
