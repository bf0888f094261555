"""Typed settings of the dashboard service."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from pydantic import Field, SecretStr

from shared.settings import ServiceSettings

TOKEN_ENV = "OCTOFLEET_TOKEN"


class DashboardSettings(ServiceSettings):
    """The dashboard process. Env: OCTOFLEET_DASHBOARD_<FIELD>; the write token comes from OCTOFLEET_TOKEN."""

    env_prefix: str = "DASHBOARD"
    fleet: str = Field("default", pattern=r"^[a-z0-9][a-z0-9_-]{0,31}$")
    host: str = "127.0.0.1"
    port: int = Field(8000, ge=0, le=65535)
    connect: tuple[str, ...] = ()
    token: SecretStr | None = None  # None (or empty): writes are refused
    push_hz: float = Field(3.0, ge=2.0, le=20.0)
    trail_len: int = Field(300, ge=1, le=10_000)
    query_timeout_s: float = Field(1.0, gt=0, le=30)
    status_period_s: float = Field(2.0, gt=0, le=60)
    zenoh_user: str | None = None  # for a router with usrpwd authentication (docker-compose.yml)
    zenoh_password: SecretStr | None = None  # OCTOFLEET_ZENOH_PASSWORD_<USER>, else OCTOFLEET_ZENOH_PASSWORD

    @classmethod
    def load(
        cls, file: str | Path | None = None, env: dict[str, str] | None = None, **flags: Any
    ) -> DashboardSettings:
        """Like ServiceSettings.load, with ``token`` defaulting to the OCTOFLEET_TOKEN variable."""
        env = dict(os.environ if env is None else env)
        if flags.get("token") is None and env.get(TOKEN_ENV):
            flags["token"] = env[TOKEN_ENV]
        return super().load(file, env, **flags)

    def write_token(self) -> str | None:
        """Return the token writes need, or None when writes are disabled."""
        value = self.token.get_secret_value() if self.token is not None else ""
        return value or None
