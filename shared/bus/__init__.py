"""The message bus seam: one interface, a Zenoh implementation and an in-memory synchronous twin."""

from shared.bus.base import Bus, BusClosedError, Sample

__all__ = ["Bus", "BusClosedError", "Sample"]
