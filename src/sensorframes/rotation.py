"""Is a matrix a rotation, and the nearest rotation to one that is not.

Real orientation matrices drift: float32 rounding, integration error, hand-typed values. These two
functions tell how far a matrix is from SO(3) and repair it; :meth:`Frame.angles` already copes
with small defects (it uses no ``asin``), but a quaternion or rotation vector of a badly
non-orthonormal matrix describes only *a* nearby rotation, not the nearest one.
"""

from __future__ import annotations

import numpy as np

from . import _arrays


def is_rotation(R, tol: float = 1e-6) -> np.ndarray:
    """True where ``R (..., 3, 3)`` is a proper rotation: ``max|R Rᵀ - I| <= tol`` and ``det R > 0``.

    Non-finite samples are not rotations. ``tol`` of 1e-6 accepts float32 rounding; use ~1e-12 for
    float64 matrices that should be exact.
    """
    R = _arrays.as_matrices(R, "R")
    with np.errstate(invalid="ignore", over="ignore"):
        err = np.abs(R @ np.swapaxes(R, -1, -2) - np.eye(3, dtype=R.dtype)).max(axis=(-2, -1))
        det = np.linalg.det(R) if R.size else np.zeros(R.shape[:-2])
    return (err <= tol) & (det > 0) & _arrays.finite_rows(R, 2)


def orthonormalize(R) -> np.ndarray:
    """The rotation nearest ``R (..., 3, 3)`` in the Frobenius norm (polar decomposition).

    ``R = U S Vᵀ`` (SVD) gives ``U Vᵀ``; where that is a reflection (det < 0) the axis of the smallest
    singular value is flipped, which gives the nearest proper rotation. A sample with a NaN or
    infinite element, or an all-zero matrix, gives NaN.
    """
    R = _arrays.as_matrices(R, "R")
    good = _arrays.finite_rows(R, 2) & (np.abs(R).max(axis=(-2, -1), initial=0.0) > 0)
    safe = np.where(good[..., None, None], R, np.eye(3, dtype=R.dtype))
    u, _, vt = np.linalg.svd(safe)
    d = np.sign(np.linalg.det(u @ vt))
    d = np.where(d == 0, 1.0, d)
    u[..., :, 2] *= d[..., None]
    out = (u @ vt).astype(R.dtype, copy=False)
    if not good.all():
        out[~good] = np.nan
    return out
