"""The ways readings become orientation, declared once: each engine's capabilities, parameters and words.

:class:`Method` names them (the ``method`` of :meth:`sensorframes.Recording.orient`, of
``sensorframes orient`` and, for the fused ones, of :func:`sensorframes.fuse`); :data:`ENGINES` says
for each what it can do: estimate the gyroscope's bias, detect rest, flag a magnetic disturbance,
run offline (the whole log, forward and backward), whether it needs a gyroscope, and the engine
parameters it takes (:mod:`sensorframes.orient.fusion_params`, each with its unit and range). The
summary of a run and every refusal read their words from here. NumPy-free.
"""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Mapping

from . import fusion_params


class Method(str, enum.Enum):
    """How readings become orientation (a ``str``: ``Method.VQF == "vqf"``)."""

    ECOMPASS = "ecompass"  # the note's per-sample eCompass (accelerometer + magnetometer)
    VQF = "vqf"  # VQF gyro-aided fusion, streaming
    VQF_OFFLINE = "vqf-offline"  # VQF over the whole log, forward and backward
    IMUFUSION = "imufusion"  # x-io Fusion's AHRS, streaming

    @property
    def fused(self) -> bool:
        """True for gyro-aided fusion (every method but the eCompass)."""
        return ENGINES[self].needs_gyroscope

    @property
    def engine(self) -> Engine:
        return ENGINES[self]


@dataclasses.dataclass(frozen=True)
class Engine:
    """One way of orienting: its capabilities, its parameters (name -> :class:`fusion_params.Param`, whose
    ``meaning`` starts with the unit), the fusion engine it runs (``fuse_method`` for
    :func:`sensorframes.fuse`, None for the eCompass) and the words a summary says about it."""

    method: Method
    words: str
    needs_gyroscope: bool
    bias: bool = False
    rest: bool = False
    disturbance_flag: bool = False
    offline: bool = False
    fuse_method: str | None = None
    parameters: Mapping[str, fusion_params.Param] = dataclasses.field(default_factory=dict)
    extra: str | None = None

    @property
    def state(self) -> bool:
        """True when the engine has what ``vqf_state`` reports: a bias estimate and rest detection."""
        return self.bias and self.rest


ENGINES: dict[Method, Engine] = {
    Method.ECOMPASS: Engine(Method.ECOMPASS, "accelerometer + magnetometer per sample; no gyroscope", False),
    Method.VQF: Engine(Method.VQF, "VQF gyro-aided fusion", True, bias=True, rest=True, disturbance_flag=True,
                       fuse_method="vqf", parameters=fusion_params.VQF, extra="fusion"),
    Method.VQF_OFFLINE: Engine(Method.VQF_OFFLINE, "VQF gyro-aided fusion", True, bias=True, rest=True,
                               disturbance_flag=True, offline=True, fuse_method="vqf",
                               parameters=fusion_params.VQF, extra="fusion"),
    Method.IMUFUSION: Engine(Method.IMUFUSION, "x-io Fusion's AHRS gyro-aided fusion", True, fuse_method="imufusion",
                             parameters=fusion_params.IMUFUSION, extra="fusion"),
}
"""Every engine, by :class:`Method`."""

METHODS = tuple(m.value for m in Method)
"""The names of the methods, in :class:`Method`'s order (the refusals list them)."""
