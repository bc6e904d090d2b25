"""Is a gyroscope sampled densely enough to integrate? The rotation between samples, from its own readings.

Fusion integrates the gyroscope from one sample to the next as if the rate held still in between. That
holds when the device turns little per sample; a phone logged at 2 Hz while walking turns about 48
degrees between rows, and an integrated orientation then means nothing (tilt reaching 175 degrees on a
walking phone). The rotation per sample is ``|omega| / rate`` (degrees), read from the gyroscope itself.

The bound, :data:`MAX_ROTATION_PER_SAMPLE_DEG`, was measured with VQF on simulated walking motion
(``python -m benchmarks.accuracy.sparse_gyro``: sway at 1.8 Hz, exact orientation integrated at 1 kHz,
gyroscope and accelerometer sampled at 2 to 100 Hz). The tilt error's median is about half the
rotation per sample: at 12.9 degrees per sample (90th percentile) it is 5.0 degrees (7.1 at its 95th
percentile), at 19.1 it is 5.6 (9.3), at 32 and beyond 40 degrees and more. The bound lies between.
NumPy only.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..units import ANGULAR_RATE

MAX_ROTATION_PER_SAMPLE_DEG = 15.0
"""The largest 90th percentile of the rotation per sample (degrees) at which a gyroscope is integrated."""

PERCENTILE = 90.0
"""The percentile of the rotation per sample that is judged (the device's faster moments, not its rests)."""


@dataclasses.dataclass(frozen=True)
class GyroSampling:
    """How far the device turns between two gyroscope samples.

    Attributes:
        rate_hz: the sample rate (Hz).
        rotation_median_deg: the median rotation per sample (degrees), ``|omega| / rate``.
        rotation_p90_deg: its 90th percentile (degrees); NaN without a finite reading.
        readings: the finite readings it was measured on.
    """

    rate_hz: float
    rotation_median_deg: float
    rotation_p90_deg: float
    readings: int

    @property
    def too_sparse(self) -> bool:
        """The device turns more than :data:`MAX_ROTATION_PER_SAMPLE_DEG` per sample (90th percentile)."""
        return bool(self.rotation_p90_deg > MAX_ROTATION_PER_SAMPLE_DEG)

    def describe(self) -> str:
        """One line: the rate and the rotation per sample."""
        return (f"the gyroscope at {self.rate_hz:.3g} Hz turns {self.rotation_median_deg:.1f} degrees per sample "
                f"(median; {self.rotation_p90_deg:.1f} at the 90th percentile, the bound to integrate it is "
                f"{MAX_ROTATION_PER_SAMPLE_DEG:g})")


def gyro_sampling(gyro, units: str, rate_hz: float) -> GyroSampling:
    """The rotation per sample of ``gyro`` (``(n, 3)`` readings in ``units``, a unit of
    :data:`sensorframes.units.ANGULAR_RATE`) sampled at ``rate_hz`` (Hz, > 0)."""
    g = np.asarray(gyro, dtype=np.float64)
    if g.ndim != 2 or g.shape[1] != 3:
        raise ValueError(f"gyro must have shape (n, 3), got {g.shape}")
    if not (np.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"rate_hz must be a finite number > 0, got {rate_hz!r}")
    deg_s = np.linalg.norm(g[np.isfinite(g).all(axis=1)], axis=1) * ANGULAR_RATE.factor(units, "deg/s")
    per_sample = deg_s / rate_hz
    if per_sample.size == 0:
        return GyroSampling(float(rate_hz), float("nan"), float("nan"), 0)
    return GyroSampling(float(rate_hz), float(np.median(per_sample)), float(np.percentile(per_sample, PERCENTILE)),
                        int(per_sample.size))
