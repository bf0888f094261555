"""Exploration strategies, one file each, registered by name.

A strategy decides *where to go next* on a robot; everything else (mapping, planning, control, the client)
is shared, so that strategies differ only in goal selection. Adding a strategy is adding a file here that
subclasses ``ExplorationStrategy`` with a ``name`` and a ``Settings`` dataclass and decorates it with
``@register``: every module here is imported when a strategy is first looked up.
"""

from shared.strategies.base import (
    ExplorationContext,
    ExplorationStrategy,
    available_strategies,
    make_strategy,
    register,
    strategy_class,
)

__all__ = [
    "ExplorationContext",
    "ExplorationStrategy",
    "available_strategies",
    "make_strategy",
    "register",
    "strategy_class",
]
