"""The merged map's exports as the server cycle last made them: the OctoMap file, the 2D map and the occupied
voxels, each kept as the bytes a query gets.

A query is answered at once from these bytes, on the transport's thread, and never reads the map while the
cycle changes it. The cycle refreshes an export once the map has changed since it was made (a new map
object, more scans, another boundary): the cheap 2D map every cycle, the whole-map exports (.bt, voxels)
at most every ``whole_map_period_s`` of sim time while someone reads them, else every ``UNREAD_PERIODS``
periods, so that making them (0.1-0.3 s for a 10 x 10 m map at 5 cm) stays a small share of a headless
server's time (the first reader after a pause gets a copy at most 30 s old, and fresh ones from then on).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

# Sim seconds between two refreshes of the whole-map exports while the map keeps changing.
WHOLE_MAP_PERIOD_S = 3.0
# An export nobody read is made again only after this many of its periods (so a first reader's copy is at
# most 30 s old for the whole-map exports; the 2D map, period 0, is made every cycle as before).
UNREAD_PERIODS = 10


@dataclass
class _Export:
    """One export: how to make it, how often, and what it was last."""

    make: Callable[[], bytes | None]
    period_s: float
    data: bytes | None = None
    version: tuple | None = None
    made_at_s: float = float("-inf")
    make_ms: float = 0.0
    refreshes: int = 0
    read: bool = False  # read since it was last made


class MapExport:
    """Exports by name (``bt``, ``map2d``, ``voxels``), refreshed by ``refresh`` and read by ``get``."""

    def __init__(self, makers: dict[str, tuple[Callable[[], bytes | None], float]]) -> None:
        self._exports = {name: _Export(make, period_s) for name, (make, period_s) in makers.items()}

    def refresh(self, version: tuple, now_s: float) -> None:
        """Make again each export whose map ``version`` changed and that was read since it was last made (or
        never made), once its period has passed since the last."""
        for e in self._exports.values():
            if e.version == version or (e.data is not None and now_s - e.made_at_s < e.period_s):
                continue
            if e.data is not None and not e.read and now_s - e.made_at_s < UNREAD_PERIODS * e.period_s:
                continue  # nobody asked for the last copy: another now would likely be wasted
            t0 = time.perf_counter()
            e.data = e.make()
            e.make_ms = (time.perf_counter() - t0) * 1e3
            e.version, e.made_at_s, e.read = version, now_s, False
            e.refreshes += 1

    def refresh_now(self) -> None:
        """Make every export again now, whatever its version and period (the map as it is)."""
        for e in self._exports.values():
            e.data = e.make()
            e.refreshes += 1

    def get(self, name: str) -> bytes | None:
        """Return the export's bytes as last made (None before the first cycle with a map)."""
        e = self._exports[name]
        e.read = True
        return e.data

    def status(self) -> dict:
        """Return each export's size, sim time made, making time (ms) and refresh count."""
        return {
            name: {
                "bytes": None if e.data is None else len(e.data),
                "made_at_s": None if e.data is None else e.made_at_s,
                "make_ms": round(e.make_ms, 3),
                "refreshes": e.refreshes,
            }
            for name, e in self._exports.items()
        }
