"""The robot's phases: what its exploration loop is doing."""

from __future__ import annotations

import enum


class Phase(enum.Enum):
    """What the robot is doing."""

    START = "start"
    SELECT = "select"
    FOLLOW = "follow"
    SCAN = "scan"
    BACKOUT = "backout"
    WAIT = "wait"
    DONE = "done"
    YIELD = "yield"
    TURN = "turn"  # turning in place to the goal's yaw at the end of a path (goals that carry one)
