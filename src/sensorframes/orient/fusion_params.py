"""The fusion engines' parameters: each name, what it is and its valid range, checked before an engine runs.

An engine given a parameter outside its domain does not always say so: VQF asserts ``tau > 0`` in C++
(``VQF::filterCoeffs``), which aborts the interpreter for ``tauAcc=0``, and x-io Fusion takes
``gain=nan`` and returns NaN quaternions. So every parameter :func:`sensorframes.fuse` passes on is
checked here first; an unknown name is refused with the known ones listed (a misspelt name would
otherwise leave the default silently, or be the engine's ``TypeError``).

The ranges follow the engines' own definitions: VQF's ``VQFParams`` (vqf 2.1, ``vqf.hpp``) and its
``setup`` (which time constants divide or go through ``filterCoeffs``), and x-io Fusion's settings
table (its README: thresholds in degrees, zero disables a feature; the rejection compares
``(sin(error) / 2)²``, which grows with the angle only up to 90 degrees).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from .. import _arrays


class Param(NamedTuple):
    """One engine parameter: ``"number"`` (with its range) or ``"bool"``, and what it is."""

    kind: str
    meaning: str
    low: float | None = None
    low_open: bool = False
    high: float | None = None


def _positive(meaning: str) -> Param:
    return Param("number", meaning, 0.0, True)


def _non_negative(meaning: str) -> Param:
    return Param("number", meaning, 0.0)


def _any(meaning: str) -> Param:
    return Param("number", meaning)


def _flag(meaning: str) -> Param:
    return Param("bool", meaning)


def _degrees(meaning: str) -> Param:
    return Param("number", meaning, 0.0, False, 90.0)


VQF: dict[str, Param] = {
    "tauAcc": _positive("s, accelerometer low-pass time constant; VQF asserts > 0"),
    "tauMag": _any("s, magnetometer time constant; < 0 disables the heading correction, 0 trusts it fully"),
    "motionBiasEstEnabled": _flag("gyroscope bias estimation during motion"),
    "restBiasEstEnabled": _flag("rest detection and bias estimation at rest"),
    "magDistRejectionEnabled": _flag("magnetic disturbance detection and rejection"),
    "biasSigmaInit": _non_negative("deg/s, initial bias uncertainty"),
    "biasForgettingTime": _positive("s, time for the bias uncertainty to grow by 0.1 deg/s; VQF divides by it"),
    "biasClip": _non_negative("deg/s, largest expected bias"),
    "biasSigmaMotion": _positive("deg/s, converged bias uncertainty in motion"),
    "biasVerticalForgettingFactor": _non_negative("weight of the vertical bias decay"),
    "biasSigmaRest": _positive("deg/s, converged bias uncertainty at rest"),
    "restMinT": _non_negative("s, time near the reference before rest is detected"),
    "restFilterTau": _positive("s, rest-detection low-pass time constant; VQF asserts > 0"),
    "restThGyr": _non_negative("deg/s, rest threshold of the gyroscope"),
    "restThAcc": _non_negative("m/s², rest threshold of the accelerometer"),
    "magCurrentTau": _any("s, current norm/dip low-pass time constant; <= 0 disables that filter"),
    "magRefTau": _any("s, field reference time constant; < 0 disables the adjustment"),
    "magNormTh": _non_negative("relative field-strength threshold"),
    "magDipTh": _non_negative("deg, dip-angle threshold"),
    "magNewTime": _non_negative("s, time before a new field is accepted"),
    "magNewFirstTime": _non_negative("s, time before the first field is accepted"),
    "magNewMinGyr": _non_negative("deg/s, rate below which that time does not count"),
    "magMinUndisturbedTime": _non_negative("s, time within the thresholds before the field counts as undisturbed"),
    "magMaxRejectionTime": _non_negative("s, longest full rejection of a disturbance"),
    "magRejectionFactor": Param("number", "factor slowing the heading correction in long disturbances; VQF divides "
                                          "its gain by it, and below 1 the gain can exceed 1 and diverge", 1.0),
}
"""``vqf.VQF`` keyword arguments (and ``vqf.offlineVQF`` params); ``gyrTs``, ``accTs``, ``magTs`` are set
from ``rate_hz``."""

IMUFUSION: dict[str, Param] = {
    "gain": _non_negative("weight of the accelerometer and magnetometer against the gyroscope; 0: gyroscope only"),
    "gyroscope_range": _non_negative("deg/s, the gyroscope's range; 0 disables the angular-rate recovery"),
    "acceleration_rejection": _degrees("deg, accelerometer rejection threshold; 0 disables it"),
    "magnetic_rejection": _degrees("deg, magnetometer rejection threshold; 0 disables it"),
    "rejection_timeout": _non_negative("s, time before a rejected sensor is used again"),
}
"""``imufusion.AhrsSettings`` fields; ``sample_rate`` and ``convention`` are set by the adapter."""

ENGINES = {"vqf": VQF, "imufusion": IMUFUSION}
RESERVED = {"vqf": ("gyrTs", "accTs", "magTs"), "imufusion": ("sample_rate", "convention")}
_INT32_SAMPLES = 2**31 - 1  # imufusion counts the rejection timeout in samples, as an int32


def check(method: str, params: Mapping[str, Any] | None, rate_hz: float) -> dict[str, Any]:
    """The engine parameters of ``method`` as plain floats and bools, each checked against its range.

    Raises
    ------
    TypeError
        ``params`` is not a mapping; a number that is not a real number (a string, ``True``, NaN is
        a ValueError), a flag that is not a bool.
    ValueError
        An unknown or reserved name (the known ones are listed), a value outside its range (named
        with the range and what the parameter is).
    """
    if params is None:
        return {}
    if not isinstance(params, Mapping):
        raise TypeError(f"params must be a dict of {method} parameters, got {type(params).__name__}")
    table = ENGINES[method]
    reserved = [key for key in RESERVED[method] if key in params]
    if reserved:
        raise ValueError(f"params must not set {', '.join(reserved)}: the sample rate is rate_hz and the "
                         f"earth convention is the adapter's")
    unknown = [key for key in params if key not in table]
    if unknown:
        raise ValueError(f"unknown {method} parameter {_arrays.short(unknown[0])}; the parameters are "
                         f"{', '.join(table)}")
    out: dict[str, Any] = {}
    for key, value in params.items():
        spec = table[key]
        if spec.kind == "bool":
            if not isinstance(value, (bool, np.bool_)):
                raise TypeError(f"params[{key!r}] must be True or False, got {_arrays.short(value)} ({spec.meaning})")
            out[key] = bool(value)
            continue
        try:
            out[key] = _arrays.real_number(value, f"params[{key!r}]", low=spec.low, low_open=spec.low_open,
                                           high=spec.high)
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"{exc} ({spec.meaning})") from None
    if out.get("rejection_timeout", 0.0) * rate_hz > _INT32_SAMPLES:
        raise ValueError(f"params['rejection_timeout'] of {out['rejection_timeout']:g} s is more samples at "
                         f"{rate_hz:g} Hz than imufusion can count ({_INT32_SAMPLES})")
    return out
