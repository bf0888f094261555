"""Typed settings of the server service."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from shared.settings import ServiceSettings


class ServerSettings(ServiceSettings):
    """The coordination server. Env: OCTOFLEET_SERVER_<FIELD>."""

    env_prefix: str = "SERVER"
    fleet: str = "default"
    coordinator: str = "voronoi"
    coordinator_settings: dict[str, Any] = Field(default_factory=dict)  # key -> value; unknown keys refused
    root_robot: str | None = None
    area_min: tuple[float, float, float] = (-5.0, -5.0, 0.0)
    area_max: tuple[float, float, float] = (5.0, 5.0, 0.5)
    cycle_hz: float = Field(1.0, gt=0, le=50)
    map_resolution_m: float = Field(0.05, gt=0.005, le=1.0)
    cluster_size_m: float = Field(0.25, gt=0)
    unknown_fraction: float = Field(0.5, gt=0, le=1)
    robot_timeout_s: float = Field(10.0, gt=0)
    input_workers: int = Field(2, ge=0, le=32)
    snapshot_path: str | None = None
    # "unknown": robots that do not know their start are placed by registering their maps (issue 15).
    initial_poses: Literal["known", "unknown"] = "known"
    # The goals the coordinator works from on the merged map; None: the coordinator's own (routing:
    # viewpoints; voronoi, burgard: Algorithm 1's clusters). The runner sets the strategy's choice.
    goal_source: Literal["clusters", "viewpoints"] | None = None
    # The robots' strategy (and its settings, key -> value): the server takes its Algorithm 1 parameters and
    # its viewpoint search from it (services/server/service.py: strategy_server_parts); None: the defaults.
    strategy: str | None = Field(
        None, description="the robots' strategy, whose viewpoint search and Algorithm 1 settings it takes"
    )
    strategy_settings: dict[str, Any] = Field(default_factory=dict)
