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
