"""Axis letters: the earth directions of a frame's sensor axes, as a signed permutation.

``earth_axes("ENU")`` is the matrix whose row n is the (North, East, Down) direction of sensor axis n
at the identity orientation; :class:`sensorframes.Frame` rows, :mod:`sensorframes.conversion` and the
fusion adapter read every axis set through it. Left-handed sets are refused with the right-handed sets
one change away.
"""

from __future__ import annotations

import numpy as np

_DIRECTIONS = {"N": (0, 1), "S": (0, -1), "E": (1, 1), "W": (1, -1), "D": (2, 1), "U": (2, -1)}


def earth_axes(axes: str) -> np.ndarray:
    """3x3 matrix whose row n is the earth direction of axis n in (North, East, Down) terms.

    Parameters
    ----------
    axes : str
        Three letters from N, S, E, W, U, D (case-insensitive): the earth directions of the x, y, z
        axes, one of north/south, one of east/west and one of up/down, e.g. ``"NED"``, ``"ENU"``,
        ``"NWU"``. The set must be right-handed (x cross y = z, as N x E = D).

    Returns
    -------
    numpy.ndarray, shape (3, 3)
        Signed permutation matrix, float64, determinant always +1; e.g. ``"ENU"`` gives rows
        (0, 1, 0), (1, 0, 0), (0, 0, -1).

    Raises
    ------
    ValueError
        Not three such letters, a direction named twice, or a left-handed set: e.g. ``"ESU"``
        (E x S points down) is no rotation of any frame's axes; the message lists the right-handed
        sets one letter or one swap away.
    """
    if not isinstance(axes, str) or len(axes) != 3 or any(c not in _DIRECTIONS for c in axes.upper()):
        raise ValueError(f"axes must be three letters from N, S, E, W, U, D, got {axes!r}")
    rows = _rows(axes.upper())
    if sorted(np.flatnonzero(rows.any(axis=0))) != [0, 1, 2] or np.count_nonzero(rows) != 3:
        raise ValueError(f"axes {axes!r} must name each of north/south, east/west and up/down once")
    if np.linalg.det(rows) < 0:
        raise ValueError(f"axes {axes!r} are left-handed (x cross y = -z), so no rotation relates them to a "
                         f"frame; right-handed sets: {', '.join(_right_handed_neighbours(axes.upper()))} "
                         "(one axis reversed, or two axes swapped)")
    return rows


_OPPOSITE = {"N": "S", "S": "N", "E": "W", "W": "E", "U": "D", "D": "U"}


def _rows(letters: str) -> np.ndarray:
    rows = np.zeros((3, 3))
    for n, letter in enumerate(letters):
        col, sign = _DIRECTIONS[letter]
        rows[n, col] = sign
    return rows


def _right_handed_neighbours(letters: str) -> list[str]:
    """The axis sets one change from a left-handed ``letters``: each axis reversed, then each pair swapped."""
    flipped = [letters[:n] + _OPPOSITE[letters[n]] + letters[n + 1:] for n in range(3)]
    swapped = []
    for a, b in ((0, 1), (0, 2), (1, 2)):
        s = list(letters)
        s[a], s[b] = s[b], s[a]
        swapped.append("".join(s))
    return flipped + swapped  # each changes the sign of the determinant once: all right-handed
