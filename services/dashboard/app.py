"""The dashboard's web app: the REST contract, the live page and its WebSocket.

Coordinates are metres in the root robot's map frame. Reads are open; every write needs
``Authorization: Bearer <token>`` with the token from OCTOFLEET_TOKEN. Status codes: 400 bad input the
schema cannot catch (not JSON, unknown query parameter, invalid robot name, an empty or oversized box),
401 missing or wrong token, 403 writes disabled (no OCTOFLEET_TOKEN), 404 unknown robot, route or empty
map, 422 a body or parameter that fails its schema, 503 the server did not answer.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator

from fastapi import FastAPI
from fastapi.staticfiles import StaticFiles

from services.dashboard.errors import add_handlers
from services.dashboard.fleet_view import FleetView
from services.dashboard.pusher import Pusher
from services.dashboard.routers import live, operations, robots, status
from services.dashboard.routers import map as map_routes
from services.dashboard.settings import DashboardSettings

TITLE = "OctoFleet dashboard"
API_VERSION = "1"
ROUTERS = (status.router, robots.router, map_routes.router, operations.router, live.router)


@contextlib.asynccontextmanager
async def lifespan(app: FastAPI) -> AsyncIterator[None]:
    """Run the app's pusher while the app serves."""
    task = asyncio.create_task(app.state.pusher.run())
    try:
        yield
    finally:
        task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await task


def create_app(settings: DashboardSettings, view: FleetView) -> FastAPI:
    """Return the dashboard app over ``view``."""
    app = FastAPI(title=TITLE, version=API_VERSION, description=__doc__, lifespan=lifespan, docs_url="/docs")
    app.state.view, app.state.settings = view, settings
    app.state.pusher = Pusher(view, settings)
    add_handlers(app)
    for router in ROUTERS:
        app.include_router(router)
    app.mount("/static", StaticFiles(directory=live.STATIC), name="static")
    return app
