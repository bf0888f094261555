"""The Coordinator interface (server side: who explores which goal) and its registry by name.

Adding a coordinator is adding a file that subclasses ``Coordinator``, decorates it with ``@register`` and is
named in ``COORDINATOR_MODULES``.
"""

from __future__ import annotations

import importlib
from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

COORDINATOR_MODULES = [
    "shared.coordination.voronoi_coordinator",
    "shared.coordination.burgard_coordinator",
]

_REGISTRY: dict[str, type[Coordinator]] = {}


class Coordinator(ABC):
    """Assigns candidate goals to robots. Goals and positions are in the root robot's frame, metres."""

    name: ClassVar[str]

    @abstractmethod
    def assign(
        self, goals: np.ndarray, robots: dict[str, tuple[float, float]]
    ) -> dict[str, np.ndarray | None]:
        """Return one goal (3,) or None for every robot named in ``robots``."""


def register(cls: type[Coordinator]) -> type[Coordinator]:
    """Class decorator: make ``cls`` available under ``cls.name``."""
    _REGISTRY[cls.name] = cls
    return cls


def make_coordinator(name: str, **settings: object) -> Coordinator:
    """Instantiate coordinator ``name``; raise KeyError naming the known ones."""
    for module in COORDINATOR_MODULES:
        try:
            importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name != module:
                raise
    if name not in _REGISTRY:
        raise KeyError(f"unknown coordinator {name!r}; known: {', '.join(sorted(_REGISTRY))}")
    return _REGISTRY[name](**settings)
