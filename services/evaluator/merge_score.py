"""The evaluator's score of the server's registrations (issue 15): each accepted transform against the truth.

The server publishes where it placed each robot's start (FramesMsg, fleet frame: the root's start is the
true one); the sim publishes the true starts (TruthMsg.starts). The error of a transform T_root_robot is the
distance between the estimated and the true start (the same in the root frame: the root's start is exact).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from shared.geometry import Pose2D, wrap_angle

WRONG_M = 0.3  # an accepted transform off by more than this (or WRONG_DEG) is a wrong merge
WRONG_DEG = 5.0


@dataclass
class RobotMerge:
    """One robot's registration record."""

    joined_s: float
    state: str = "unmerged"
    accepted_at_s: float | None = None
    first_accepted_at_s: float | None = None  # kept through withdrawals: when the robot was first merged
    translation_error_m: float | None = None
    yaw_error_deg: float | None = None
    withdrawn: int = 0
    wrong_since_s: float | None = None  # an accepted wrong transform stands since then
    wrong_longest_s: float = 0.0  # the longest a wrong transform stood before it was withdrawn
    wrong_accepted: int = 0


class MergeScore:
    """Compares the server's placements with the true starts."""

    def __init__(self) -> None:
        self.starts: dict[str, Pose2D] = {}
        self.robots: dict[str, RobotMerge] = {}

    def on_truth(self, now_s: float, starts: dict[str, tuple[float, float, float]]) -> None:
        """Take the true starts; a robot is joined when its start first appears."""
        for n, p in starts.items():
            if n not in self.starts:
                self.starts[n] = Pose2D(*p)
                self.robots.setdefault(n, RobotMerge(joined_s=now_s))

    def on_frames(
        self, now_s: float, states: dict, estimates: dict, accepted_s: dict, withdrawn: dict
    ) -> None:
        """Take one FramesMsg: record acceptances with their errors, and how long wrong ones stand."""
        for n, state in states.items():
            rec = self.robots.get(n)
            truth = self.starts.get(n)
            if rec is None or truth is None:
                continue
            rec.state, rec.withdrawn = state, int(withdrawn.get(n, 0))
            est = estimates.get(n)
            if state == "merged" and est is not None:
                e = Pose2D(*est)
                d_m = math.hypot(e.x - truth.x, e.y - truth.y)
                d_deg = abs(math.degrees(wrap_angle(e.yaw - truth.yaw)))
                if rec.accepted_at_s != accepted_s.get(n):  # a new acceptance
                    rec.accepted_at_s = float(accepted_s.get(n))
                    if rec.first_accepted_at_s is None:
                        rec.first_accepted_at_s = rec.accepted_at_s
                    rec.translation_error_m, rec.yaw_error_deg = d_m, d_deg
                    if d_m > WRONG_M or d_deg > WRONG_DEG:
                        rec.wrong_accepted += 1
                        rec.wrong_since_s = rec.accepted_at_s
            elif state != "merged":
                rec.accepted_at_s = None
                rec.wrong_since_s = None
            if rec.wrong_since_s is not None:
                rec.wrong_longest_s = max(rec.wrong_longest_s, now_s - rec.wrong_since_s)

    def summary(self) -> dict:
        """Return the per-robot record (the summary's ``merge``)."""
        out = {}
        for n, r in sorted(self.robots.items()):
            out[n] = {
                "state": r.state,
                "joined_s": _round(r.joined_s),
                "accepted_at_s": _round(r.accepted_at_s),
                "time_to_merge_s": None if r.accepted_at_s is None else _round(r.accepted_at_s - r.joined_s),
                "translation_error_m": _round(r.translation_error_m),
                "yaw_error_deg": _round(r.yaw_error_deg),
                "withdrawn": r.withdrawn,
                "wrong_accepted": r.wrong_accepted,
                "wrong_longest_s": round(r.wrong_longest_s, 4),
                "first_accepted_at_s": _round(r.first_accepted_at_s),
                "first_time_to_merge_s": None
                if r.first_accepted_at_s is None
                else _round(r.first_accepted_at_s - r.joined_s),
            }
        return out


def _round(v: float | None) -> float | None:
    """Return ``v`` to 4 decimals (None stays None)."""
    return None if v is None else round(v, 4)
