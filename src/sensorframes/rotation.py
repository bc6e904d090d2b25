"""Is a matrix a rotation, and the nearest rotation to one that is not.

Real orientation matrices drift: float32 rounding, integration error, hand-typed values. These two
functions tell how far a matrix is from SO(3) and repair it; :meth:`Frame.angles` already copes
with small defects (it uses no ``asin``), but a quaternion or rotation vector of a badly
non-orthonormal matrix describes only *a* nearby rotation, not the nearest one.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from . import _arrays


def is_rotation(R: ArrayLike, tol: float = 1e-6) -> np.ndarray:
    """True where ``R (..., 3, 3)`` is a proper rotation: ``max|R Rᵀ - I| <= tol`` and ``det R > 0``.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Matrices (any direction: R is a rotation exactly when R.T is).
    tol : float
        Largest element of ``|R Rᵀ - I|`` accepted (dimensionless). 1e-6 accepts float32 rounding;
        use ~1e-12 for float64 matrices that should be exact.

    Returns
    -------
    numpy.ndarray of bool, shape (...)
        True for an orthonormal matrix with det > 0 (not a reflection); False for a sample with a
        NaN or infinite element. (:func:`sensorframes.quaternion_from_matrix` reads as a rotation
        exactly the matrices ``is_rotation(R, tol=1e-2)`` accepts.)

    Raises
    ------
    TypeError, ValueError
        ``tol`` is not a finite number >= 0.
    """
    R = _arrays.as_matrices(R, "R")
    tol = _arrays.real_number(tol, "tol", low=0.0)
    return _arrays.near_rotation(R, tol)


def orthonormalize(R: ArrayLike) -> np.ndarray:
    """The rotation nearest ``R (..., 3, 3)`` in the Frobenius norm (polar decomposition).

    ``R = U S Vᵀ`` (SVD) gives ``U Vᵀ``; where that is a reflection (det < 0) the axis of the smallest
    singular value is flipped, which gives the nearest proper rotation.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Nearly orthonormal matrices, e.g. global->sensor orientations that drifted.

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        Proper rotations (det +1), in the same direction as ``R`` (global->sensor stays
        global->sensor); float32 stays float32. A sample with a NaN or infinite element, or an
        all-zero matrix, gives NaN.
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
