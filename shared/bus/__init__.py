"""The message bus seam: one interface, a Zenoh implementation and an in-memory synchronous twin.

``ZenohBus``, the network transport, lives in ``services.bus.zenoh_bus``: it is I/O, so not in ``shared``.
"""

from shared.bus.base import Bus, BusClosedError, Handle, Sample
from shared.bus.keyexpr import KeyExprError, key_expr_matches, key_exprs_intersect
from shared.bus.keys import Keys, robot_name_from_key
from shared.bus.memory import InMemoryBus, InMemoryNetwork

__all__ = [
    "Bus",
    "BusClosedError",
    "Handle",
    "InMemoryBus",
    "InMemoryNetwork",
    "KeyExprError",
    "Keys",
    "Sample",
    "key_expr_matches",
    "key_exprs_intersect",
    "robot_name_from_key",
]
