"""The ground truth that a reference strategy (the oracle) may use, as an interface with no I/O.

The runner fills it from the simulator (``sim/world_knowledge.py``): the true explorable volume, the floor a
robot can reach, a ray caster through the true geometry, and a cache for plans made from them. Strategies
that compete never get one.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Protocol

import numpy as np

from shared.evaluation import ExplorableVolume
from shared.sensor import SensorSpec


class Raycaster(Protocol):
    """Casts rays through the true geometry."""

    def cast(self, origins: np.ndarray, dirs: np.ndarray) -> np.ndarray:
        """Return the distance (m) along each unit ray (N, 3) from its origin (N, 3) to the first hit."""
        ...


class WorldKnowledge(ABC):
    """The true world, seen through what a planner needs of it."""

    sensor: SensorSpec  # the noise-free sensor model the truth was swept with
    floor_cell_m: float  # the edge of a reachable-floor cell

    @abstractmethod
    def explorable_volume(self) -> ExplorableVolume:
        """Return the voxels any reachable pose can observe (the scoring's ground truth)."""

    @abstractmethod
    def reachable_floor(self, clearance_m: float) -> tuple[np.ndarray, np.ndarray]:
        """Return (bool mask of floor cells, lower-left corner xy in metres) that a robot centre with
        ``clearance_m`` to every obstacle reaches from the starts."""

    @abstractmethod
    def raycaster(self) -> Raycaster:
        """Return a ray caster through the true geometry."""

    @abstractmethod
    def memo(self, key: tuple, compute: Callable[[], np.ndarray]) -> np.ndarray:
        """Return ``compute()``, or the array stored for ``key`` and this world by an earlier call."""
