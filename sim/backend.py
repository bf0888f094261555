"""The SimBackend interface: what the sim service, the episode runner and the benchmarks drive.

Frames: a robot's odometry and SLAM poses are in its own *start frame* (origin = its start pose), as a
real robot would report them. ``truth`` is in the world frame and is for scoring only: no robot sees it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from shared.geometry import Pose2D


@dataclass(frozen=True)
class RobotTruth:
    """The true state of one robot, world frame: pose, body-frame speeds (m/s, rad/s), accel (m/s²)."""

    pose: Pose2D
    v_mps: float
    w_radps: float
    a_mps2: float
    collisions: int


@dataclass(frozen=True)
class Odometry:
    """Wheel odometry in the robot's start frame, with drift; speeds are measured wheel speeds."""

    stamp_s: float
    pose: Pose2D
    v_mps: float
    w_radps: float


@dataclass(frozen=True)
class SlamPose:
    """A low-rate, low-noise pose estimate in the robot's start frame."""

    stamp_s: float
    pose: Pose2D


@dataclass(frozen=True)
class DepthFrame:
    """One depth image: ``ranges_m`` is (height_px, width_px) float32 distances along each ray.

    A value >= the sensor's max range means "no return"; 0 means invalid (closer than min range)."""

    stamp_s: float
    ranges_m: np.ndarray


class SimBackend(ABC):
    """A simulator (or, later, a real robot driver) stepping in fixed time steps."""

    @property
    @abstractmethod
    def time_s(self) -> float:
        """Return the simulated time since start, in seconds."""

    @property
    @abstractmethod
    def dt_s(self) -> float:
        """Return the fixed physics step, in seconds."""

    @abstractmethod
    def add_robot(self, name: str, start: Pose2D) -> None:
        """Spawn robot ``name`` at world pose ``start``. Raises ValueError if the name is taken or the
        start pose collides with the world or another robot."""

    @abstractmethod
    def remove_robot(self, name: str) -> None:
        """Remove robot ``name``'s body. Raises KeyError for an unknown robot."""

    @abstractmethod
    def robot_names(self) -> list[str]:
        """Return the names of the robots present, in spawn order."""

    @abstractmethod
    def set_cmd_vel(self, name: str, v_mps: float, w_radps: float) -> None:
        """Command body speeds; they are clipped to the robot's limits and ramped under its accelerations.
        Raises KeyError for an unknown robot and ValueError for a non-finite command."""

    @abstractmethod
    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` fixed steps."""

    @abstractmethod
    def truth(self, name: str) -> RobotTruth:
        """Return robot ``name``'s true state (scoring only). Raises KeyError for an unknown robot."""

    @abstractmethod
    def odometry(self, name: str) -> Odometry:
        """Return the current wheel odometry of robot ``name``."""

    @abstractmethod
    def slam_pose(self, name: str) -> SlamPose:
        """Return a fresh SLAM pose estimate for robot ``name``."""

    @abstractmethod
    def depth_frame(self, name: str) -> DepthFrame:
        """Cast robot ``name``'s depth sensor now and return the frame (other robots are visible)."""

    @abstractmethod
    def close(self) -> None:
        """Release the physics client. Idempotent."""
