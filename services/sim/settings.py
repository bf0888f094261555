"""Typed settings of the sim service."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from shared.settings import ServiceSettings


class SimServiceSettings(ServiceSettings):
    """The simulation process. Env: OCTOFLEET_SIM_<FIELD>."""

    env_prefix: str = "SIM"
    fleet: str = "default"
    world: str = "thesis-multi"
    seed: int = 0
    depth_hz: float = Field(5.0, gt=0, le=60)
    odom_hz: float = Field(20.0, gt=0, le=240)
    slam_hz: float = Field(2.0, gt=0, le=60)
    truth_hz: float = Field(20.0, gt=0, le=240)
    clock_hz: float = Field(20.0, gt=0, le=240)
    cmd_timeout_s: float = Field(0.5, gt=0)
    rtf: float = Field(
        0.0, ge=0, description="real-time factor to hold in the fleet; 0 = as fast as possible"
    )
    max_robots: int = Field(16, ge=1, le=64)
    # "unknown": only the root robot (root_robot, else the first to join) is told its start pose; the
    # others get their own frame alone, and the evaluator gets every start on sim/truth (issue 15).
    initial_poses: Literal["known", "unknown"] = "known"
    root_robot: str | None = None
