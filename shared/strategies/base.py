"""The ExplorationStrategy interface and the registry of strategies by name."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from shared.boundary import Boundary
from shared.coordination.coordinator import GoalSource
from shared.exploration.goal_set import GoalSet
from shared.geometry import Pose2D
from shared.mapping.voxel_map import VoxelMap
from shared.registry import NoSettings, Registry


@dataclass
class ExplorationContext:
    """What a strategy may look at when choosing goals: the robot's own map, pose and area."""

    map: VoxelMap
    pose: Pose2D
    boundary: Boundary
    unreachable: GoalSet
    now_s: float
    rng: np.random.Generator
    # The robot planner's grid and its inflated blocked mask over the robot's maps (obstacle memory and
    # swept floor included), built on call, at the planner's narrow margin when called with True; None where
    # no planner is at hand (the strategy projects itself).
    plan_grid: Callable[..., tuple[Any, np.ndarray]] | None = None


class ExplorationStrategy(ABC):
    """Goal selection on one robot. Goals are (x, y, z) in the robot's own frame, metres.

    A strategy is built from its ``Settings`` (a frozen dataclass, set from the command line or a file)
    and, when ``needs_world`` is set, the ground truth (a ``WorldKnowledge``, shared/knowledge.py)."""

    name: ClassVar[str]
    Settings: ClassVar[type] = NoSettings
    # Server-side coordinator to run when the fleet has more than one robot (None: robots work alone).
    coordinator: ClassVar[str | None] = None
    # The goals that coordinator works from on the merged map (None: the coordinator's own).
    server_goal_source: ClassVar[GoalSource | None] = None
    # Turn a full circle on reaching a goal (the thesis's rotation scan).
    scan_on_arrival: ClassVar[bool] = True
    # Seconds between re-asking the strategy whether the current goal is still worth pursuing.
    reconsider_period_s: ClassVar[float] = 1.0
    # The follower turns in place when the next waypoint lies more than this off its heading (rad), and
    # drives an arc below it; None: the robot's own (RobotConfig.heading_tolerance_rad).
    heading_tolerance_rad: ClassVar[float | None] = None
    # Knows the world: the runner hands it the ground truth and the robot's start pose in the world.
    needs_world: ClassVar[bool] = False
    # When the way ahead stays unknown although the robot just backed up to look at it, give the goal up
    # at once (standing still shows nothing new) rather than after the stuck watch's hold (8 s).
    drops_unseen_way_at_once: ClassVar[bool] = False

    def __init__(self, settings: Any = None) -> None:
        self.settings = settings if settings is not None else self.Settings()

    @abstractmethod
    def candidates(self, ctx: ExplorationContext) -> np.ndarray:
        """Return candidate goals (K, 3), best first; the planner tries them in order. Empty: explored."""

    def goal_yaw(self, goal: np.ndarray) -> float | None:
        """Return the yaw (rad, own frame) to turn to on reaching ``goal`` (one of the last candidates),
        None for none: the robot then finishes as ``scan_on_arrival`` says (the default)."""
        return None

    def still_useful(self, goal: np.ndarray, ctx: ExplorationContext) -> bool:
        """Return False when the current goal should be dropped (e.g. it got explored on the way)."""
        return True

    def on_unreachable(self, goal: np.ndarray, ctx: ExplorationContext) -> None:
        """Record that no path leads to ``goal`` (default: add it to the unreachable set)."""
        ctx.unreachable.add(goal)

    def on_finished(self, goal: np.ndarray, ctx: ExplorationContext) -> None:
        """Record that the robot reached ``goal`` (and scanned, if it scans); default does nothing."""
        return None


# Every module of shared/strategies is imported on first use; each registers its classes.
STRATEGIES: Registry[ExplorationStrategy] = Registry("strategy", "shared.strategies")
register = STRATEGIES.register


def available_strategies() -> list[str]:
    """Return the registered strategy names, sorted."""
    return STRATEGIES.names()


def strategy_class(name: str) -> type[ExplorationStrategy]:
    """Return the class registered as ``name``; raise KeyError naming the known ones."""
    return STRATEGIES.get(name)


def strategy_settings(name: str, overrides: Mapping[str, Any] | None = None) -> Any:
    """Return strategy ``name``'s settings with ``overrides``; raise SettingsKeyError for a bad key."""
    return STRATEGIES.settings(name, overrides)


def make_strategy(name: str, settings: Any = None, **runtime: Any) -> ExplorationStrategy:
    """Instantiate strategy ``name`` with its settings (defaults when None) and runtime collaborators."""
    return STRATEGIES.make(name, settings, **runtime)
