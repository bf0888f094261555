"""The ExplorationStrategy interface and the registry of strategies by name."""

from __future__ import annotations

import importlib
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from shared.exploration.goal_set import GoalSet
from shared.geometry import Pose2D
from shared.mapping.voxel_map import VoxelMap
from shared.boundary import Boundary

# Modules that hold strategies; each registers its classes on import.
STRATEGY_MODULES = [
    "shared.strategies.oens",
    "shared.strategies.random_walk",
    "shared.strategies.explore_lite",
    "shared.strategies.burgard",
    "shared.strategies.oracle",
]

_REGISTRY: dict[str, type[ExplorationStrategy]] = {}


@dataclass
class ExplorationContext:
    """What a strategy may look at when choosing goals: the robot's own map, pose and area."""

    map: VoxelMap
    pose: Pose2D
    boundary: Boundary
    unreachable: GoalSet
    now_s: float
    rng: np.random.Generator


class ExplorationStrategy(ABC):
    """Goal selection on one robot. Goals are (x, y, z) in the robot's own frame, metres."""

    name: ClassVar[str]
    # Server-side coordinator to run when the fleet has more than one robot (None: robots work alone).
    coordinator: ClassVar[str | None] = None
    # Turn a full circle on reaching a goal (the thesis's rotation scan).
    scan_on_arrival: ClassVar[bool] = True
    # Seconds between re-asking the strategy whether the current goal is still worth pursuing.
    reconsider_period_s: ClassVar[float] = 1.0

    @abstractmethod
    def candidates(self, ctx: ExplorationContext) -> np.ndarray:
        """Return candidate goals (K, 3), best first; the planner tries them in order. Empty: explored."""

    def still_useful(self, goal: np.ndarray, ctx: ExplorationContext) -> bool:
        """Return False when the current goal should be dropped (e.g. it got explored on the way)."""
        return True

    def on_unreachable(self, goal: np.ndarray, ctx: ExplorationContext) -> None:
        """Record that no path leads to ``goal`` (default: add it to the unreachable set)."""
        ctx.unreachable.add(goal)

    def on_finished(self, goal: np.ndarray, ctx: ExplorationContext) -> None:
        """Record that the robot reached ``goal`` (and scanned, if it scans); default does nothing."""
        return None


def register(cls: type[ExplorationStrategy]) -> type[ExplorationStrategy]:
    """Class decorator: make ``cls`` available under ``cls.name``."""
    if cls.name in _REGISTRY and _REGISTRY[cls.name] is not cls:
        raise ValueError(f"strategy name {cls.name!r} registered twice")
    _REGISTRY[cls.name] = cls
    return cls


def _load_all() -> None:
    for module in STRATEGY_MODULES:
        try:
            importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name != module:
                raise


def available_strategies() -> list[str]:
    """Return the registered strategy names, sorted."""
    _load_all()
    return sorted(_REGISTRY)


def strategy_class(name: str) -> type[ExplorationStrategy]:
    """Return the class registered as ``name``; raise KeyError naming the known ones."""
    _load_all()
    if name not in _REGISTRY:
        raise KeyError(f"unknown strategy {name!r}; known: {', '.join(sorted(_REGISTRY))}")
    return _REGISTRY[name]


def make_strategy(name: str, **settings: object) -> ExplorationStrategy:
    """Instantiate strategy ``name`` with keyword settings."""
    return strategy_class(name)(**settings)
