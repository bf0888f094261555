"""Algorithm 6: position tracking from high-rate odometry corrected by the latest SLAM pose."""

from __future__ import annotations

import enum
import math

from shared.geometry import Pose2D, wrap_angle

# A sensor frame is placed at the odometry propagated to its stamp by the odometry's own twist, over at most
# this much time (s): a few odometry periods (20 Hz). Beyond it the twist says little about the motion.
MAX_POSE_PROPAGATION_S = 0.25


class FusionMode(enum.Enum):
    """How the correction from the latest SLAM pose is applied to the odometry after it."""

    # fused = C ∘ odometry, C = SLAM ∘ odometry⁻¹ (a rigid transform): the odometry's motion since the fix is
    # turned by the yaw correction. The default: the yaw correction grows with the distance driven (wheel
    # odometry drifts 0.005 rad/m in the sim), and the componentwise sum then moves the robot the wrong way
    # between fixes, 12.5 cm off at 2 Hz SLAM after ~100 m (office, 3 robots, seed 2; registration FINDINGS,
    # session 14), which carved obstacles free and put a robot into a cylinder.
    RIGID = "rigid"
    # fused = odometry + Δ, Δ = SLAM − odometry, componentwise: the thesis's arithmetic as written. It equals
    # RIGID while the yaw correction is 0.
    COMPONENTWISE = "componentwise"


class PoseFusion:
    """Fused pose = odometry corrected by the latest SLAM pose (see FusionMode).

    This is the planar form of the thesis's 6-DoF algorithm: for a ground robot z, roll and pitch are
    constant, so only x, y and yaw are tracked; yaw differences and sums are wrapped to [-pi, pi). At the
    instant of a SLAM fix both modes give the SLAM pose.
    """

    def __init__(self, mode: FusionMode = FusionMode.RIGID) -> None:
        self.mode = mode
        self._odom = Pose2D()
        self._delta = Pose2D()
        self._correction = Pose2D()  # C = SLAM ∘ odometry⁻¹ at the last fix (RIGID)
        self._odom_stamp_s: float | None = None  # None: unstamped odometry, frames use the latest pose
        self._twist = (0.0, 0.0)  # the odometry's measured (v m/s, ω rad/s)
        self.propagation_capped = 0  # frames whose stamp lay further than MAX_POSE_PROPAGATION_S away

    @property
    def odometry(self) -> Pose2D:
        """Return the latest odometry pose."""
        return self._odom

    @property
    def delta(self) -> Pose2D:
        """Return the componentwise difference Δ = SLAM − odometry at the last fix (x, y, yaw)."""
        return self._delta

    def on_odometry(
        self, pose: Pose2D, stamp_s: float | None = None, v_mps: float = 0.0, w_radps: float = 0.0
    ) -> None:
        """Take a new odometry pose, optionally with its stamp and measured twist (for ``fused_at``)."""
        self._odom = pose
        self._odom_stamp_s = stamp_s
        self._twist = (v_mps, w_radps)

    def on_slam(self, pose: Pose2D) -> None:
        """Take a SLAM pose: Δ ← SLAM − latest odometry (Algorithm 6, lines 4-9), C ← SLAM ∘ odometry⁻¹."""
        self._delta = Pose2D(
            pose.x - self._odom.x, pose.y - self._odom.y, wrap_angle(pose.yaw - self._odom.yaw)
        )
        self._correction = pose.compose(self._odom.inverse())

    def fused(self) -> Pose2D:
        """Return the corrected odometry (Algorithm 6, lines 10-15)."""
        return self._corrected(self._odom)

    def fused_at(self, stamp_s: float) -> Pose2D:
        """Return the fused pose at ``stamp_s``: the latest odometry moved by its twist to that stamp.

        A depth frame is taken at its stamp, but the odometry that came before it may be a period older;
        integrating the frame at that older pose puts a robot turning at 1.2 rad/s 3.4° off at 20 Hz
        odometry, which smears obstacles 15 cm at 2.5 m and carves their corners free."""
        if self._odom_stamp_s is None:
            return self.fused()
        dt = stamp_s - self._odom_stamp_s
        if abs(dt) > MAX_POSE_PROPAGATION_S:
            self.propagation_capped += 1
            dt = math.copysign(MAX_POSE_PROPAGATION_S, dt)
        return self._corrected(_propagate(self._odom, *self._twist, dt))

    def _corrected(self, o: Pose2D) -> Pose2D:
        """Return odometry pose ``o`` corrected by the last fix."""
        if self.mode is FusionMode.RIGID:
            return self._correction.compose(o)
        d = self._delta
        return Pose2D(o.x + d.x, o.y + d.y, wrap_angle(o.yaw + d.yaw))


def _propagate(pose: Pose2D, v_mps: float, w_radps: float, dt_s: float) -> Pose2D:
    """Return ``pose`` moved by a constant twist for ``dt_s`` (negative: back): the exact arc's chord."""
    half = w_radps * dt_s / 2.0
    chord_m = v_mps * dt_s * (math.sin(half) / half if abs(half) > 1e-9 else 1.0)
    mid = pose.yaw + half
    return Pose2D(
        pose.x + chord_m * math.cos(mid),
        pose.y + chord_m * math.sin(mid),
        wrap_angle(pose.yaw + w_radps * dt_s),
    )
