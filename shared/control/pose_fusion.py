"""Algorithm 6: position tracking from high-rate odometry corrected by the latest SLAM pose."""

from __future__ import annotations

from shared.geometry import Pose2D, wrap_angle


class PoseFusion:
    """Fused pose = odometry + Δ, with Δ = SLAM − odometry taken whenever a SLAM pose arrives.

    This is the planar form of the thesis's 6-DoF algorithm: for a ground robot z, roll and pitch are
    constant, so their Δ stays 0 and only x, y and yaw are tracked. The arithmetic is componentwise, as in
    the thesis (Δ is not rotated); yaw differences and sums are wrapped to [-pi, pi).
    """

    def __init__(self) -> None:
        self._odom = Pose2D()
        self._delta = Pose2D()

    @property
    def odometry(self) -> Pose2D:
        """Return the latest odometry pose."""
        return self._odom

    @property
    def delta(self) -> Pose2D:
        """Return the current correction Δ (x, y, yaw)."""
        return self._delta

    def on_odometry(self, pose: Pose2D) -> None:
        """Take a new odometry pose."""
        self._odom = pose

    def on_slam(self, pose: Pose2D) -> None:
        """Take a SLAM pose: Δ ← SLAM − latest odometry (Algorithm 6, lines 4-9)."""
        self._delta = Pose2D(
            pose.x - self._odom.x, pose.y - self._odom.y, wrap_angle(pose.yaw - self._odom.yaw)
        )

    def fused(self) -> Pose2D:
        """Return odometry + Δ (Algorithm 6, lines 10-15)."""
        o, d = self._odom, self._delta
        return Pose2D(o.x + d.x, o.y + d.y, wrap_angle(o.yaw + d.yaw))
