"""Shared pieces of the log inspection (`sensorframes.inspection.inspect`): findings, sampling, permutations.

NumPy only. A finding's ``confidence`` is a margin score in [0, 1], not a probability: 1 when the
evidence sits far from every decision boundary the function uses, 0 when it sits on one (or there is
no evidence). ``STRONG`` is the level at which a fact is turned into a command-line flag.
"""

from __future__ import annotations

import dataclasses
import itertools
from typing import Any

import numpy as np

from .. import _arrays

STRONG = 0.8
MAX_SAMPLES = 50_000  # rows looked at by the per-sample statistics of large logs


@dataclasses.dataclass
class Finding:
    """Base of every finding: a confidence in [0, 1] and a JSON-friendly evidence dict."""

    confidence: float
    evidence: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (floats, strings, lists, None) for JSON output."""
        out = {k: jsonable(v) for k, v in dataclasses.asdict(self).items() if k not in ("confidence", "evidence")}
        out["confidence"] = jsonable(self.confidence)
        out["evidence"] = jsonable(self.evidence)
        return out


def jsonable(value: Any) -> Any:
    """Convert NumPy scalars and arrays (also nested in dicts and lists) to plain Python values."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return float(f"{v:.7g}") if np.isfinite(v) else None  # 7 significant digits; NaN/inf -> null
    return value


def clip01(x: float) -> float:
    """x clipped to [0, 1] (NaN -> 0)."""
    return float(np.clip(x, 0.0, 1.0)) if np.isfinite(x) else 0.0


def vectors(value, name: str) -> np.ndarray:
    """(n, 3) float array of a vector column triple; ValueError naming ``name`` otherwise."""
    arr = _arrays.as_real(value, name, np.dtype(np.float64))  # masked, complex, strings: TypeError
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] < 1:
        raise ValueError(f"{name} must be an (n, 3) array of x, y, z columns, got shape {arr.shape}")
    return arr


def sample_index(n: int, limit: int = MAX_SAMPLES) -> np.ndarray:
    """At most ``limit`` evenly spaced row indices of ``n`` rows (all rows of a small log)."""
    if n <= limit:
        return np.arange(n)
    return np.linspace(0, n - 1, limit).astype(np.int64)


def norms(v: np.ndarray) -> np.ndarray:
    return np.sqrt(np.einsum("ij,ij->i", v, v))


def unit(v: np.ndarray) -> np.ndarray:
    """Row-wise unit vectors; zero rows become NaN."""
    n = norms(v)
    with np.errstate(invalid="ignore", divide="ignore"):
        return v / np.where(n > 0, n, np.nan)[:, None]


def still_rows(accel: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Rows of ``idx`` where the accelerometer changes least (the lower half of the step size).

    Linear acceleration is what spoils gravity as a direction reference; the quietest half of the
    samples carries the least of it. Returns the subset of ``idx`` (all of it for tiny logs).
    """
    nxt = np.minimum(idx + 1, len(accel) - 1)
    step = norms(accel[nxt] - accel[idx])
    ok = np.isfinite(step) & np.isfinite(accel[idx]).all(axis=1)
    if ok.sum() < 8:
        return idx[ok]
    return idx[ok & (step <= np.median(step[ok]))]


def direction_spread_deg(u: np.ndarray) -> float:
    """RMS angle (deg) of unit vectors ``u`` from their mean direction: 0 for a still log.

    RMS rather than median: a log that rests mostly flat and tilts now and then does show its axes.
    """
    u = u[np.isfinite(u).all(axis=1)]
    if len(u) == 0:
        return 0.0
    mean = u.mean(axis=0)
    if np.linalg.norm(mean) < 1e-9:
        return 90.0
    c = np.clip(u @ (mean / np.linalg.norm(mean)), -1, 1)
    return float(np.degrees(np.sqrt(np.mean(np.arccos(c) ** 2))))


def _signed_permutations(proper: bool) -> list[np.ndarray]:
    out = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1, -1), repeat=3):
            p = np.zeros((3, 3))
            p[range(3), perm] = signs
            if not proper or round(np.linalg.det(p)) == 1:
                out.append(p)
    # the identity first, so that ties go to it
    out.sort(key=lambda p: 0 if np.array_equal(p, np.eye(3)) else 1)
    return out


PROPER_PERMUTATIONS = _signed_permutations(True)
ALL_PERMUTATIONS = _signed_permutations(False)


def remap_string(p: np.ndarray) -> str:
    """Signed permutation matrix -> "x,y,z" text: entry i is the input axis that becomes output axis i."""
    parts = []
    for row in np.asarray(p):
        j = int(np.flatnonzero(np.round(row))[0])
        parts.append(("-" if row[j] < 0 else "") + "xyz"[j])
    return ",".join(parts)


def remap_matrix(text: str) -> np.ndarray:
    """Inverse of `remap_string`: "y,x,-z" -> P with (x', y', z') = P @ (x, y, z) = (y, x, -z).

    Parameters
    ----------
    text : str
        Three comma-separated signed axis names (``"x,y,z"``, ``"y,x,-z"``; case and spaces free,
        ``+`` allowed): entry i is the input axis that becomes output axis i.

    Returns
    -------
    numpy.ndarray, shape (3, 3)
        Signed permutation P, float64, of either handedness (det +1 or -1), so ``v' = P @ v``.

    Raises
    ------
    ValueError
        Not three signed axis names, or an axis named twice.
    """
    parts = [s.strip().lower() for s in text.split(",")]
    if len(parts) != 3 or any(s.lstrip("-+") not in ("x", "y", "z") for s in parts):
        raise ValueError(f"an axes remap is three signed axis names like 'y,x,-z', got {text!r}")
    p = np.zeros((3, 3))
    for i, s in enumerate(parts):
        p[i, "xyz".index(s.lstrip("-+"))] = -1.0 if s.startswith("-") else 1.0
    if round(abs(np.linalg.det(p))) != 1:
        raise ValueError(f"axes remap {text!r} names an axis twice")
    return p


def inverse_remap(text: str) -> str:
    """The remap that undoes ``text``: ``remap_axes(remap_axes(v, text), inverse_remap(text)) == v``
    (e.g. the magnetometer's raw axes back from the accelerometer's, for ``"y,x,-z"`` itself; for
    ``"y,z,x"``, ``"z,x,y"``)."""
    return remap_string(remap_matrix(text).T)


def remap_axes(v, text: str) -> np.ndarray:
    """``v`` (..., 3) with its axes rearranged as ``text`` says (``"y,x,-z"``): ``P @ v`` for the
    :func:`remap_matrix` P, computed as a signed choice of columns.

    Exact, and a non-finite component stays in its own axis (a product with P would spread NaN to the
    others through ``inf * 0``, with a RuntimeWarning). float64 out, as ``v @ P.T``.
    """
    p = remap_matrix(text)
    cols = np.abs(p).argmax(axis=1)
    return np.asarray(v)[..., cols] * p[np.arange(3), cols]


def nearest_signed_permutation(m: np.ndarray) -> tuple[np.ndarray, float]:
    """Signed permutation P (any handedness) best matching m, and the scale k with m ~ k P (k > 0)."""
    best = max(ALL_PERMUTATIONS, key=lambda p: float(np.sum(p * m)))
    return best, float(np.sum(best * m) / 3.0)
