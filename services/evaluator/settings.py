"""Typed settings of the evaluator service."""

from __future__ import annotations

from pydantic import Field

from shared.settings import ServiceSettings


class EvaluatorSettings(ServiceSettings):
    """The evaluator process. Env: OCTOFLEET_EVALUATOR_<FIELD>."""

    env_prefix: str = "EVALUATOR"
    fleet: str = "default"
    world: str = "thesis-multi"
    metrics_hz: float = Field(1.0, gt=0, le=20)
    stop_at_percent: float | None = Field(None, gt=0, le=100)
