"""Typed settings of the robot service."""

from __future__ import annotations

from typing import Any

from pydantic import Field

from shared.settings import ServiceSettings


class RobotSettings(ServiceSettings):
    """One robot process. Env: OCTOFLEET_ROBOT_<FIELD>."""

    env_prefix: str = "ROBOT"
    fleet: str = "default"
    name: str = Field("r1", pattern=r"^[a-z0-9][a-z0-9_-]{0,31}$")
    strategy: str = "oens"
    strategy_settings: dict[str, Any] = Field(default_factory=dict)  # key -> value; unknown keys refused
    seed: int = 0
    control_hz: float = Field(20.0, gt=0, le=200)
    state_hz: float = Field(5.0, gt=0, le=100)
    server_timeout_s: float = Field(5.0, gt=0)
    replan_period_s: float = Field(1.0, gt=0)
    max_speed_mps: float = Field(0.4, gt=0, le=2.0)
    max_yaw_rate_radps: float = Field(1.2, gt=0, le=6.0)
    input_workers: int = Field(0, ge=0, le=16)
    join_timeout_s: float = Field(60.0, gt=0)
    join_pose: tuple[float, float, float] | None = None  # ask the sim to spawn here (world x, y m, yaw rad)
