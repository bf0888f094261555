"""A set of exploration goals matched within a planar tolerance (the thesis's *Unreachable Goals*), and
why each was dropped into it (counted for the summary's ``goals_dropped``)."""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from enum import StrEnum

import numpy as np


class DropReason(StrEnum):
    """Why a goal joined the unreachable set; the values are the summary's ``goals_dropped`` keys."""

    UNREACHABLE = "unreachable"  # planning to it failed on the map in use
    OBSERVED_UNEXPLORABLE = "observed_unexplorable"  # the sensor looked at it and it stayed unexplored
    OTHER = "other"  # given up for another cause (held up too long, reached often without being seen)


class ReportReason(StrEnum):
    """Why a robot tells the server to offer a goal no more (the ``unreachable`` message's ``reason``): a
    drop reason, or reached (driven to and looked from: done, not given up, so counted under no reason)."""

    UNREACHABLE = DropReason.UNREACHABLE.value
    OBSERVED_UNEXPLORABLE = DropReason.OBSERVED_UNEXPLORABLE.value
    OTHER = DropReason.OTHER.value
    REACHED = "reached"

    @property
    def drop_reason(self) -> DropReason | None:
        """Return the reason the goal counts under in ``goals_dropped`` (None: reached, not dropped)."""
        return None if self is ReportReason.REACHED else DropReason(self.value)


class GoalSet:
    """Goals (x, y) or (x, y, z) in metres; two goals match when their planar distance is <= tolerance_m."""

    def __init__(self, tolerance_m: float) -> None:
        if tolerance_m < 0.0:
            raise ValueError(f"tolerance_m must be >= 0, got {tolerance_m}")
        self.tolerance_m = float(tolerance_m)
        self._goals: list[tuple[float, ...]] = []
        self._xy = np.empty((0, 2), dtype=np.float64)
        self.dropped: dict[DropReason, int] = dict.fromkeys(DropReason, 0)
        self._default_reason = DropReason.UNREACHABLE

    def __len__(self) -> int:
        return len(self._goals)

    @property
    def default_reason(self) -> DropReason:
        """Return the reason that ``add`` counts a goal under when it is given none."""
        return self._default_reason

    def add(self, goal: Sequence[float], reason: DropReason | None = None) -> bool:
        """Add a goal unless an equal one (within tolerance) is held; return True when it was added, and
        count it under ``reason`` (None: the current default, UNREACHABLE unless ``dropping_as`` says)."""
        if not self._hold(goal):
            return False
        self.dropped[reason or self._default_reason] += 1
        return True

    def retire(self, goal: Sequence[float]) -> bool:
        """Add a goal that is done (reached and looked from) unless an equal one is held: it is offered no
        more, but counts under no drop reason; return True when it was added."""
        return self._hold(goal)

    def _hold(self, goal: Sequence[float]) -> bool:
        """Hold ``goal`` unless an equal one is held; return True when it was added."""
        if self.contains(goal):
            return False
        self._goals.append(tuple(float(v) for v in goal))
        self._xy = np.vstack([self._xy, np.asarray(goal, dtype=np.float64)[:2]])
        return True

    @contextmanager
    def dropping_as(self, reason: DropReason) -> Iterator[None]:
        """Count the goals added without a reason inside the ``with`` block under ``reason``."""
        before, self._default_reason = self._default_reason, reason
        try:
            yield
        finally:
            self._default_reason = before

    def dropped_counts(self) -> dict[str, int]:
        """Return how many goals joined the set, by reason (every reason, zeros included)."""
        return {r.value: self.dropped[r] for r in DropReason}

    def contains(self, goal: Sequence[float]) -> bool:
        """Return True when some held goal lies within tolerance of ``goal``."""
        return bool(self._matched(np.asarray(goal, dtype=np.float64).reshape(1, -1))[0])

    def filter(self, goals: np.ndarray) -> np.ndarray:
        """Return the rows of ``goals`` (K, 2|3) that match no held goal, in their order."""
        goals = np.asarray(goals, dtype=np.float64)
        if len(goals) == 0:
            return goals.copy()
        return goals[~self._matched(goals)]

    def to_list(self) -> list[list[float]]:
        """Return the held goals as plain lists (for messages and snapshots)."""
        return [list(g) for g in self._goals]

    @classmethod
    def from_list(
        cls, goals: Iterable[Sequence[float]], tolerance_m: float, dropped: Mapping[str, int] | None = None
    ) -> GoalSet:
        """Build a set from plain goal lists, with the counts ``dropped`` (``dropped_counts``' form; None:
        every goal counted as unreachable, as before the counts were kept). Raises ValueError for counts
        that are not non-negative integers of known reasons."""
        out = cls(tolerance_m)
        if dropped is None:
            for g in goals:
                out.add(g)
            return out
        for g in goals:
            out.retire(g)
        out.dropped = _checked_counts(dropped)
        return out

    def _matched(self, goals: np.ndarray) -> np.ndarray:
        """Return a bool per row: does it match a held goal."""
        if len(self._goals) == 0:
            return np.zeros(len(goals), dtype=bool)
        d = goals[:, None, :2] - self._xy[None, :, :]
        return np.any(np.einsum("kgi,kgi->kg", d, d) <= self.tolerance_m**2, axis=1)


def _checked_counts(dropped: Mapping[str, int]) -> dict[DropReason, int]:
    """Return ``dropped`` keyed by DropReason (absent reasons 0); raise ValueError for bad counts."""
    if not isinstance(dropped, Mapping):
        raise ValueError(f"dropped counts must be a map, got {type(dropped).__name__}")
    unknown = set(dropped) - {r.value for r in DropReason}
    if unknown:
        raise ValueError(f"unknown drop reasons: {sorted(map(str, unknown))}")
    out = {}
    for r in DropReason:
        v = dropped.get(r.value, 0)
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise ValueError(f"dropped count {r.value!r} must be a non-negative integer, got {v!r}")
        out[r] = v
    return out
