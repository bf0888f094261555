"""What the routers share: the view, settings and pusher of the app, the write-token rule, and checks.

Reads are open; every write needs ``Authorization: Bearer <token>`` with the token from OCTOFLEET_TOKEN:
403 when writes are disabled (no token set), 401 for a missing or wrong token.
"""

from __future__ import annotations

import hmac
from collections.abc import Callable
from typing import Annotated

from fastapi import Depends, HTTPException, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from starlette.requests import HTTPConnection

from services.dashboard.fleet_view import FleetView
from services.dashboard.pusher import Pusher
from services.dashboard.settings import DashboardSettings
from shared.bus.keys import NAME_PATTERN, is_valid_name

BEARER_SCHEME = "bearer"
CHALLENGE = {"WWW-Authenticate": "Bearer"}
WRITES_DISABLED = "writes are disabled: start the dashboard with OCTOFLEET_TOKEN set"
MISSING_TOKEN = "missing token: send 'Authorization: Bearer <token>'"
INVALID_TOKEN = "invalid token"
NAME_SHOWN_CHARS = 40

bearer = HTTPBearer(auto_error=False, description="the fleet's OCTOFLEET_TOKEN")


async def get_view(conn: HTTPConnection) -> FleetView:
    """Return the app's FleetView."""
    return conn.app.state.view


async def get_settings(conn: HTTPConnection) -> DashboardSettings:
    """Return the app's settings."""
    return conn.app.state.settings


async def get_pusher(conn: HTTPConnection) -> Pusher:
    """Return the app's snapshot pusher."""
    return conn.app.state.pusher


ViewDep = Annotated[FleetView, Depends(get_view)]
SettingsDep = Annotated[DashboardSettings, Depends(get_settings)]
PusherDep = Annotated[Pusher, Depends(get_pusher)]
CredentialsDep = Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)]


def require_token(settings: SettingsDep, creds: CredentialsDep) -> None:
    """The write guard: 403 when writes are disabled, 401 for a missing or wrong bearer token."""
    token = settings.write_token()
    if token is None:
        raise HTTPException(403, WRITES_DISABLED)
    if creds is None or creds.scheme.lower() != BEARER_SCHEME or not creds.credentials:
        raise HTTPException(401, MISSING_TOKEN, CHALLENGE)
    if not hmac.compare_digest(creds.credentials.encode(), token.encode()):
        raise HTTPException(401, INVALID_TOKEN, CHALLENGE)


def query_params(*allowed: str) -> Callable[[Request], None]:
    """Return a dependency that answers 400 for a query parameter the route does not take."""

    def check(request: Request) -> None:
        unknown = sorted(set(request.query_params) - set(allowed))
        if unknown:
            took = ", ".join(allowed) if allowed else "none"
            msg = f"unknown query parameter(s): {', '.join(unknown)} (this route takes {took})"
            raise HTTPException(400, msg)

    return check


def robot_name(name: str) -> str:
    """Return a valid robot name or raise 400."""
    if not is_valid_name(name):
        shown = name[:NAME_SHOWN_CHARS]
        raise HTTPException(400, f"invalid robot name {shown!r}: must match {NAME_PATTERN}")
    return name


def not_in_fleet(name: str) -> HTTPException:
    """Return the 404 for a robot the dashboard does not see."""
    return HTTPException(404, f"robot {name!r} is not in the fleet")
