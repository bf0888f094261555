"""The Coordinator interface (server side: who explores which goal) and its registry by name.

Adding a coordinator is adding a file to shared/coordination that subclasses ``Coordinator``, gives it a
``Settings`` dataclass and decorates it with ``@register``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from shared.registry import NoSettings, Registry


class Coordinator(ABC):
    """Assigns candidate goals to robots. Goals and positions are in the root robot's frame, metres."""

    name: ClassVar[str]
    Settings: ClassVar[type] = NoSettings

    def __init__(self, settings: Any = None) -> None:
        self.settings = settings if settings is not None else self.Settings()

    @abstractmethod
    def assign(
        self, goals: np.ndarray, robots: dict[str, tuple[float, float]]
    ) -> dict[str, np.ndarray | None]:
        """Return one goal (3,) or None for every robot named in ``robots``."""


# Every module of shared/coordination is imported on first use; each registers its classes.
COORDINATORS: Registry[Coordinator] = Registry("coordinator", "shared.coordination")
register = COORDINATORS.register


def make_coordinator(name: str, overrides: Mapping[str, Any] | None = None) -> Coordinator:
    """Instantiate coordinator ``name`` with its settings and ``overrides``; raise KeyError for a bad name
    or key."""
    return COORDINATORS.make(name, COORDINATORS.settings(name, overrides))
