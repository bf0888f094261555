"""The Coordinator interface (server side: who explores which goal) and its registry by name.

Adding a coordinator is adding a file to shared/coordination that subclasses ``Coordinator``, gives it a
``Settings`` dataclass and decorates it with ``@register``.

A coordinator implements ``assign(goals, robots)``. One that needs more (travel times on the merged map's
planning grid, the robots' headings, the goals' yaws and gains) sets ``uses_context`` and overrides
``plan(goals, robots, context)``, which may also return a yaw per goal; the server builds the context only
for such coordinators, so ``voronoi`` and ``burgard`` run exactly as before.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, ClassVar, Protocol

import numpy as np

from shared.registry import NoSettings, Registry


class GoalSource(StrEnum):
    """What the server offers its coordinator as goals on the merged map: Algorithm 1's cluster goals, or
    viewpoints (poses with a yaw and a gain, shared/exploration/viewpoints.py)."""

    CLUSTERS = "clusters"
    VIEWPOINTS = "viewpoints"


class TravelTimes(Protocol):
    """Travel times (s) on the merged map's planning grid, root frame: (S, T), inf where no path."""

    def __call__(
        self,
        from_xy: np.ndarray,
        from_yaw_rad: np.ndarray | None,
        to_xy: np.ndarray,
        to_yaw_rad: np.ndarray | None,
    ) -> np.ndarray: ...


@dataclass
class CoordinationContext:
    """What a ``uses_context`` coordinator may look at besides goals and positions (root frame): travel
    times, the robots' headings (rad), and per goal its yaw (rad), gain and cluster when the goals are
    viewpoints (None otherwise)."""

    travel_times: TravelTimes | None = None
    robot_yaw_rad: Mapping[str, float] = field(default_factory=dict)
    goal_yaw_rad: np.ndarray | None = None
    goal_gain: np.ndarray | None = None
    goal_cluster: np.ndarray | None = None
    now_s: float = 0.0


@dataclass
class Assignment:
    """One goal (3,) or None per robot, the yaw (rad, root frame) to face there for robots given one, and
    the goals found unexplorable from up close."""

    goals: dict[str, np.ndarray | None]
    yaw_rad: dict[str, float] = field(default_factory=dict)
    # Goals (3,) a robot reached and saw that stayed unexplorable: the server stops offering them.
    observed: list[np.ndarray] = field(default_factory=list)


class Coordinator(ABC):
    """Assigns candidate goals to robots. Goals and positions are in the root robot's frame, metres."""

    name: ClassVar[str]
    Settings: ClassVar[type] = NoSettings
    # The goals it works from, unless the strategy asks for others (ExplorationStrategy.server_goal_source).
    goal_source: ClassVar[GoalSource] = GoalSource.CLUSTERS
    # The server builds a CoordinationContext (travel times: a grid projection per cycle) and calls plan().
    uses_context: ClassVar[bool] = False
    # The server runs a cycle as soon as a robot joins or drops, not only at its cycle rate.
    replan_on_roster_change: ClassVar[bool] = False

    def __init__(self, settings: Any = None) -> None:
        self.settings = settings if settings is not None else self.Settings()

    @abstractmethod
    def assign(
        self, goals: np.ndarray, robots: dict[str, tuple[float, float]]
    ) -> dict[str, np.ndarray | None]:
        """Return one goal (3,) or None for every robot named in ``robots``."""

    def plan(
        self, goals: np.ndarray, robots: dict[str, tuple[float, float]], context: CoordinationContext
    ) -> Assignment:
        """Return the goals (and goal yaws) for every robot named in ``robots``; by default ``assign``."""
        return Assignment(self.assign(goals, robots))

    def warm_up(self) -> None:
        """Compile (or load from the cache) what the first plan needs, before any robot waits on it; by
        default nothing."""
        return None


# Every module of shared/coordination is imported on first use; each registers its classes.
COORDINATORS: Registry[Coordinator] = Registry("coordinator", "shared.coordination")
register = COORDINATORS.register


def make_coordinator(name: str, overrides: Mapping[str, Any] | None = None) -> Coordinator:
    """Instantiate coordinator ``name`` with its settings and ``overrides``; raise KeyError for a bad name
    or key."""
    return COORDINATORS.make(name, COORDINATORS.settings(name, overrides))
