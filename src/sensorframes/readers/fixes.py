"""A log's own GPS fixes: which of them can say where it was recorded, for every reader.

A fix is usable when its latitude and longitude are finite, it is not the (0, 0) a receiver writes
before its first fix (the "null island" placeholder: a place no recording comes from, whose
declination would be taken for the log's), and it is a possible position: latitude in [-90, 90],
longitude in [-180, 180] degrees. An impossible one is named in a note, never used as the log's place.
"""

from __future__ import annotations

import numpy as np


def usable_fixes(lat, lon, source: str) -> tuple[np.ndarray, tuple[str, ...]]:
    """(the mask of usable fixes, the note naming the impossible ones) of ``lat``, ``lon`` in degrees;
    ``source`` names where they were read (``"Location.csv"``, a GPS topic) in that note."""
    lat, lon = np.asarray(lat, dtype=np.float64), np.asarray(lon, dtype=np.float64)
    ok = np.isfinite(lat) & np.isfinite(lon) & ~((lat == 0) & (lon == 0))
    impossible = ok & ((np.abs(lat) > 90) | (np.abs(lon) > 180))
    if not impossible.any():
        return ok, ()
    k = int(np.argmax(impossible))
    note = (f"{source}: {int(impossible.sum())} fix(es) with an impossible position (the first: latitude "
            f"{lat[k]:g}, longitude {lon[k]:g}; latitude must be in [-90, 90], longitude in [-180, 180]): not used")
    return ok & ~impossible, (note,)
