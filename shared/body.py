"""The robot's body: one round base (a TurtleBot 2) that the sim, the ground truth, the planner, the robot
and the server all take their geometry from."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields


@dataclass(frozen=True)
class RobotBody:
    """The body's cylinder and the margins by which depth returns count as another robot; metres."""

    radius_m: float = 0.18
    height_m: float = 0.45
    # Returns this close to another robot's reported centre are its body, not an obstacle: the reported
    # pose lags the true one, so the filter reaches past the body's radius and top.
    filter_radius_margin_m: float = 0.12
    filter_height_margin_m: float = 0.1
    # The robot's sticky obstacle memory never forgets, so it keeps a wider berth: a body seen while this
    # robot turns smears by up to ~0.15 m (pose latency), and a remembered phantom could close a doorway.
    memory_radius_margin_m: float = 0.35
    # Where another robot's centre has been, nothing stands within its radius; one 5 cm map cell more covers
    # the returns on its surface (placement error <= 4 cm, issue 15). Forgets an unplaced robot's trail.
    trail_clear_margin_m: float = 0.05

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f"RobotBody.{f.name} must be finite and >= 0, got {value}")

    def filter_radius_m(self) -> float:
        """Return the radius around another robot's centre within which returns are its body."""
        return self.radius_m + self.filter_radius_margin_m

    def filter_height_m(self) -> float:
        """Return the height up to which returns near another robot are its body."""
        return self.height_m + self.filter_height_margin_m

    def memory_filter_radius_m(self) -> float:
        """Return the radius around another robot within which returns never enter the sticky memory."""
        return self.radius_m + self.memory_radius_margin_m

    def trail_clear_radius_m(self) -> float:
        """Return the radius around a point another robot's centre passed within which memory is forgotten."""
        return self.radius_m + self.trail_clear_margin_m


DEFAULT_BODY = RobotBody()  # the one place the configs take their default geometry from
