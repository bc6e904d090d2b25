"""Writers of an orientation result in the formats other tools open, chosen by name or by file suffix.

Each writer takes :class:`~sensorframes.writers.rows.ImuRows` blocks (:func:`~sensorframes.writers.rows.imu_rows`)
and writes one output: :class:`~sensorframes.writers.mcap.McapWriter` an MCAP file for Foxglove,
:class:`~sensorframes.writers.ros2bag.Ros2BagWriter` a ROS 2 bag folder. A writer has ``name``,
``suffixes`` (the file suffixes that select it), ``folder`` (it writes a folder rather than a file),
``package`` (the optional dependency it imports when made), ``extra`` (the extra that installs it), and
the methods ``write(rows)``, ``close()``, ``discard()`` and ``layout(frame)`` (one line naming what it
writes). Writers create their output at the path they are given; making it appear whole or not at all is
the caller's (the command line's atomic outputs). The frame conversions they need are
:mod:`sensorframes.conventions.ros`'s. Importing this package imports NumPy only.
"""

from __future__ import annotations

from pathlib import Path

from .mcap import McapWriter
from .ros2bag import Ros2BagWriter
from .rows import ImuRows, imu_rows

WRITERS = {w.name: w for w in (McapWriter, Ros2BagWriter)}
"""Every writer by name."""


def writer_named(name: str) -> type:
    """The writer called ``name``; ValueError listing the names otherwise."""
    try:
        return WRITERS[name]
    except KeyError:
        raise ValueError(f"unknown output format {name!r}; expected one of {', '.join(WRITERS)}") from None


def writer_for_suffix(path: str | Path) -> type | None:
    """The writer whose suffix ends ``path``'s name (case-insensitive), else None."""
    name = str(path).lower()
    for writer in WRITERS.values():
        if name.endswith(writer.suffixes):
            return writer
    return None


__all__ = ["WRITERS", "ImuRows", "McapWriter", "Ros2BagWriter", "imu_rows", "writer_for_suffix", "writer_named"]
