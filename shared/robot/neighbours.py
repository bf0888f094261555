"""The other robots as this robot last heard of them, kept in this robot's own frame."""

from __future__ import annotations

from dataclasses import dataclass

from shared.geometry import Pose2D


@dataclass
class Neighbour:
    """Another robot's last report, in this robot's frame."""

    xy: tuple[float, float]
    stamp_s: float
    yaw: float = 0.0
    goal_xy: tuple[float, float] | None = None
    waiting_on: str = ""
    waiting_since_s: float | None = None  # when it began to wait on this robot


class NeighbourTable:
    """Last reports of the other robots by name; those older than ``timeout_s`` count as gone."""

    def __init__(self, me: str, initial_pose_fleet: Pose2D, timeout_s: float) -> None:
        self.me = me
        self.initial_pose_fleet = initial_pose_fleet
        self.timeout_s = timeout_s
        self._by_name: dict[str, Neighbour] = {}

    def report(
        self,
        name: str,
        initial_pose_fleet: Pose2D,
        pose_own: Pose2D,
        stamp_s: float,
        goal_own: tuple | None = None,
        waiting_on: str = "",
    ) -> None:
        """Take a robot's report (pose and goal in its own frame) and keep it in this robot's frame."""
        if name == self.me:
            return
        T = self.initial_pose_fleet.inverse().compose(initial_pose_fleet)
        p = T.compose(pose_own)
        goal = None if goal_own is None else T.transform_point(goal_own[0], goal_own[1])
        old = self._by_name.get(name)
        since = None
        if waiting_on == self.me:
            since = stamp_s if old is None or old.waiting_since_s is None else old.waiting_since_s
        self._by_name[name] = Neighbour((p.x, p.y), stamp_s, p.yaw, goal, waiting_on, since)

    def forget(self, name: str) -> None:
        """Drop a robot that left the fleet."""
        self._by_name.pop(name, None)

    def get(self, name: str) -> Neighbour | None:
        """Return robot ``name``'s last report, live or not."""
        return self._by_name.get(name)

    def is_gone(self, n: Neighbour | None, now_s: float) -> bool:
        """Return True when there is no report or it is older than the timeout."""
        return n is None or now_s - n.stamp_s > self.timeout_s

    def live(self, now_s: float) -> list[tuple[str, Neighbour]]:
        """Return (name, report) of the robots heard within the timeout, by name."""
        limit = self.timeout_s
        return [(k, n) for k, n in sorted(self._by_name.items()) if now_s - n.stamp_s <= limit]

    def xy(self, now_s: float) -> list[tuple[float, float]]:
        """Return the positions of the live robots, by name."""
        return [n.xy for _, n in self.live(now_s)]
