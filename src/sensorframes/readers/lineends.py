"""Line ends: LF and CRLF files are read as they are; a file whose line ends are lone carriage returns
(old Mac, some iOS loggers) is read through :class:`CarriageReturns`, every CR turned into LF."""

from __future__ import annotations

import io
import zlib

from ..errors import DataError


class CarriageReturns(io.RawIOBase):
    """A byte stream read with every CR turned into LF: one byte for one byte, so offsets and
    ``seek``/``tell`` are those of the file."""

    def __init__(self, inner):
        self._inner = inner

    def readable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return True

    def readinto(self, buffer) -> int:
        data = self._inner.read(len(buffer))
        buffer[: len(data)] = data.replace(b"\r", b"\n")
        return len(data)

    def seek(self, offset: int, whence: int = 0) -> int:
        return self._inner.seek(offset, whence)

    def tell(self) -> int:
        return self._inner.tell()


def line_ends(stream, label: str, window: int):
    """``stream`` as it is for LF and CRLF line ends; read through :class:`CarriageReturns` when its
    first ``window`` bytes hold lone CRs and no LF at all (CR-only line ends). Rewound to its start."""
    try:
        head = stream.read(window + 1)
        stream.seek(0)
    except (OSError, EOFError, zlib.error) as exc:
        raise DataError(f"cannot decompress (truncated or damaged gzip?): {exc}", label, 1) from None
    if b"\n" in head or b"\r" not in head:
        return stream
    return io.BufferedReader(CarriageReturns(stream), buffer_size=1 << 16)
