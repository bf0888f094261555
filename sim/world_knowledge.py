"""The ground truth of a world from the simulator's geometry, behind shared.knowledge.WorldKnowledge.

Plans made from it are cached on disk beside the truth cache, keyed by the world's content and the
caller's key, so that every run of a suite reuses one plan.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
from collections.abc import Callable

import numpy as np

from shared.evaluation import ExplorableVolume
from shared.knowledge import Raycaster, WorldKnowledge
from shared.world import World
from sim.raycast import Open3dRaycaster
from sim.truth import TruthSettings, cache_dir, cached_explorable_volume, reachable_floor


class TrueWorldKnowledge(WorldKnowledge):
    """A world's truth as ``sim.truth`` computes it for the scoring."""

    def __init__(
        self, world: World, settings: TruthSettings | None = None, robots: int | None = None
    ) -> None:
        self.world = world
        self.robots = robots  # the fleet takes the world's first ``robots`` starts (None: not known)
        self.settings = settings = settings or TruthSettings()
        self.sensor = settings.sensor
        self.floor_cell_m = settings.floor_cell_m

    def explorable_volume(self) -> ExplorableVolume:
        """Return the cached explorable volume of the world."""
        return cached_explorable_volume(self.world, self.settings)

    def reachable_floor(self, clearance_m: float) -> tuple[np.ndarray, np.ndarray]:
        """Return the floor that a robot centre with ``clearance_m`` reaches from the starts."""
        return reachable_floor(self.world, dataclasses.replace(TruthSettings(), robot_radius_m=clearance_m))

    def fleet_starts(self) -> np.ndarray | None:
        """Return the starts of the fleet's robots (the sim gives robot i the world's start i), yaw in rad."""
        if self.robots is None:
            return None
        return np.array([self.world.start_pose(i).as_tuple() for i in range(self.robots)])

    def raycaster(self) -> Raycaster:
        """Return an Open3D ray caster through the world's meshes."""
        return Open3dRaycaster(self.world)

    def memo(self, key: tuple, compute: Callable[[], np.ndarray]) -> np.ndarray:
        """Return the array cached for (world, key), computing and storing it when absent."""
        world = self.world.__class__(**{**self.world.__dict__, "source": ""})
        digest = hashlib.sha256(repr((world, key)).encode()).hexdigest()[:20]
        path = cache_dir().parent / "plans" / f"{self.world.name}-{digest}.npy"
        if path.exists():
            return np.load(path)
        value = compute()
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp.npy")
        np.save(tmp, value)
        tmp.replace(path)
        return value
