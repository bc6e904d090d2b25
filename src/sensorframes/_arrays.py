"""Input checking shared by every public function.

The contract (README, "Bad input"): a wrong shape raises ``ValueError`` naming the argument, the
shape received and the shape expected; a non-numeric dtype raises ``TypeError``; float32 stays
float32 and every other numeric input is computed in float64. A NumPy masked array raises
``TypeError``: its mask would otherwise be dropped silently by ``np.asarray``, and what a masked
sample means (missing? to be skipped?) is the caller's to say, with ``np.ma.filled(a, np.nan)``.
"""

from __future__ import annotations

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


def as_real(value, name: str, dtype: np.dtype | None = None) -> np.ndarray:
    """``value`` as a real floating array (float32 kept, everything else float64)."""
    refuse_masked(value, name)
    arr = np.asarray(value)
    if arr.dtype.kind not in "iuf":
        raise TypeError(f"{name} must hold real numbers, got dtype {arr.dtype}")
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
