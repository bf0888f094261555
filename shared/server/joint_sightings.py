"""Several unplaced robots placed from their sightings together (initial poses unknown, issue 15).

Bodies in the depth returns are anonymous. With two robots or more unplaced, a body that the root sees could
be any of them, and a sighting fits "the robot next to it" as rigidly as the right one. Robots in a row
(thesis-multi's starts, 1 m apart) are the rule, not the exception: the far robot sees only the middle one,
and "the far robot stands where the middle one does" fits the far robot's sightings alone.

The placements are searched together instead. A state is a set of robots taken as placed (the truly placed
and tentative ones); the candidates of an unplaced robot are the transforms its sightings with the robots of
that state give and the maps verify, which put it on no robot of the state at one time. Each candidate is a
branch. A leaf (no robot has a candidate) is one interpretation of the sightings; the most complete leaves
explain the most robots. In the row, "the far robot on the middle one's place" leaves the middle robot
nowhere, while the truth places both. A robot is placed when every most complete interpretation places it,
at one transform; where they differ (a row seen from its middle: "ahead" and "behind" both fit), it waits.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from shared.geometry import Pose2D
from shared.registration.planar import pose_distance

# A robot's candidate transforms given the placements of a state (its own frame to the root's).
Candidates = Callable[[str, Mapping[str, Pose2D]], list[Pose2D]]


@dataclass(frozen=True)
class JointSearchSettings:
    """How far the search goes and when two interpretations agree; metres, degrees."""

    max_states: int = 48  # states expanded per search (each asks every unplaced robot for candidates)
    agree_m: float = 0.05  # two interpretations place a robot alike within this ...
    agree_deg: float = 1.0  # ... and this


@dataclass(frozen=True)
class JointResult:
    """What a search found: the robots to place, and whether it ran out of states (then nothing is placed)."""

    placements: dict[str, Pose2D]
    states: int
    exhausted: bool


def agreed_placements(placed: Mapping[str, Pose2D], unplaced: Sequence[str], candidates: Candidates,
                      s: JointSearchSettings = JointSearchSettings()) -> JointResult:
    """Return the placements that every most complete interpretation of the sightings shares."""
    leaves: list[dict[str, Pose2D]] = []
    seen: set[frozenset] = set()
    stack: list[dict[str, Pose2D]] = [{}]
    states = 0
    while stack:
        extra = stack.pop()
        key = frozenset((n, _quantised(T, s)) for n, T in extra.items())
        if key in seen:
            continue
        seen.add(key)
        if states >= s.max_states:
            return JointResult({}, states, True)
        states += 1
        state = {**placed, **extra}
        children = [{**extra, n: T} for n in unplaced if n not in extra for T in candidates(n, state)]
        if children:
            stack.extend(reversed(children))
        else:
            leaves.append(extra)
    return JointResult(_shared(leaves, s), states, False)


def _shared(leaves: list[dict[str, Pose2D]], s: JointSearchSettings) -> dict[str, Pose2D]:
    """Return the placements that all of the largest leaves make alike."""
    most = max((len(leaf) for leaf in leaves), default=0)
    if most == 0:
        return {}
    best = [leaf for leaf in leaves if len(leaf) == most]
    out = {}
    for n, T in best[0].items():
        if all(n in leaf and _alike(leaf[n], T, s) for leaf in best[1:]):
            out[n] = T
    return out


def _alike(a: Pose2D, b: Pose2D, s: JointSearchSettings) -> bool:
    """Return True when two transforms agree within the settings' tolerances."""
    d_m, d_deg = pose_distance(a, b)
    return d_m <= s.agree_m and d_deg <= s.agree_deg


def _quantised(T: Pose2D, s: JointSearchSettings) -> tuple[int, int, int]:
    """Return a transform on the agreement grid (states reached in another order are one state)."""
    return (round(T.x / s.agree_m), round(T.y / s.agree_m), round(math.degrees(T.yaw) / s.agree_deg))
