"""The dashboard's web app: REST routes (issue 7's contract), the live page and its WebSocket.

Coordinates are metres in the root robot's map frame. Reads are open; every write needs
``Authorization: Bearer <token>`` with the token from OCTOFLEET_TOKEN. Status codes: 400 bad input the
schema cannot catch (not JSON, unknown query parameter, invalid robot name, an empty or oversized box),
401 missing or wrong token, 403 writes disabled (no OCTOFLEET_TOKEN), 404 unknown robot, route or empty
map, 422 a body or parameter that fails its schema, 503 the server did not answer.
"""

from __future__ import annotations

import asyncio
import contextlib
import hmac
import io
import json
import logging
import time
from collections.abc import AsyncIterator, Callable
from pathlib import Path
from typing import Annotated

import numpy as np
from fastapi import Depends, FastAPI, HTTPException, Query, Request, WebSocket, WebSocketDisconnect
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, Response
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from fastapi.staticfiles import StaticFiles
from PIL import Image
from pydantic import BaseModel, ConfigDict, Field
from starlette.exceptions import HTTPException as StarletteHTTPException

from services.dashboard.fleet_view import FleetView, Map2D
from services.dashboard.settings import DashboardSettings
from shared.bus.keys import NAME_PATTERN, is_valid_name
from shared.mapping import FREE, OCCUPIED

log = logging.getLogger("octofleet.dashboard")

STATIC = Path(__file__).with_name("static")
COORD_LIMIT_M = 1000.0
MAX_BOX_SIDE_M = 100.0
HISTORY_POINTS = 600
WS_TRAIL = 200
# Map colours (RGB): unknown, free, occupied.
COLOURS = np.array([[52, 58, 66], [226, 232, 240], [15, 17, 20]], dtype=np.uint8)

Coord = Annotated[float, Field(strict=True, ge=-COORD_LIMIT_M, le=COORD_LIMIT_M)]


class StrictModel(BaseModel):
    """A request body: unknown fields, NaN, Inf, and strings for numbers are errors."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class GoalIn(StrictModel):
    """A manual goal in the root frame, metres; ``z`` is optional."""

    x: Coord
    y: Coord
    z: Coord = 0.25


class BoundaryIn(StrictModel):
    """The exploration boundary in the root frame: ``max`` must exceed ``min`` on every axis."""

    min: tuple[Coord, Coord, Coord]
    max: tuple[Coord, Coord, Coord]


class GoalOut(BaseModel):
    """What a goal write published."""

    robot: str
    goal: dict | None
    published: bool = True


class BoundaryOut(BaseModel):
    """What a boundary write published."""

    min: list[float]
    max: list[float]
    published: bool = True


# --- errors ------------------------------------------------------------------------------------------


def _error(status: int, detail: str, headers: dict | None = None, **extra: object) -> JSONResponse:
    """Return the uniform error body ``{"detail": ..., "status": ...}``."""
    return JSONResponse({"detail": detail, "status": status, **extra}, status_code=status, headers=headers)


def _loc(loc: tuple) -> str:
    """Return an error location like ``body.min.1``."""
    return ".".join(str(p) for p in loc)


async def on_validation_error(request: Request, exc: RequestValidationError) -> JSONResponse:
    """400 for a body that is not JSON, 422 (with every failing field) otherwise."""
    errors = exc.errors()
    bad_json = [e for e in errors if e.get("type") == "json_invalid"]
    if bad_json:
        return _error(400, f"request body is not valid JSON: {bad_json[0].get('ctx', {}).get('error', '')}")
    items = [{"loc": _loc(e["loc"]), "msg": e["msg"], "type": e["type"]} for e in errors]
    summary = "; ".join(f"{i['loc']}: {i['msg']}" for i in items)
    return _error(422, f"invalid request: {summary}", errors=items)


async def on_http_error(request: Request, exc: StarletteHTTPException) -> JSONResponse:
    """Every HTTP error as ``{"detail": ...}`` with a clear message for unknown routes and methods."""
    detail = exc.detail
    if exc.status_code == 404 and detail == "Not Found":
        detail = f"no such route: {request.method} {request.url.path}"
    elif exc.status_code == 405 and detail == "Method Not Allowed":
        detail = f"method {request.method} is not allowed on {request.url.path}"
    return _error(exc.status_code, str(detail), getattr(exc, "headers", None))


async def on_unexpected(request: Request, exc: Exception) -> JSONResponse:
    """Log a bug and answer 500 without internals."""
    log.exception("dashboard: %s %s failed", request.method, request.url.path)
    return _error(500, "internal error (logged by the dashboard)")


# --- dependencies ------------------------------------------------------------------------------------

bearer = HTTPBearer(auto_error=False, description="the fleet's OCTOFLEET_TOKEN")


def query_params(*allowed: str) -> Callable[[Request], None]:
    """Return a dependency that answers 400 for a query parameter the route does not take."""

    def check(request: Request) -> None:
        unknown = sorted(set(request.query_params) - set(allowed))
        if unknown:
            took = ", ".join(allowed) if allowed else "none"
            msg = f"unknown query parameter(s): {', '.join(unknown)} (this route takes {took})"
            raise HTTPException(400, msg)

    return check


def require_token(settings: DashboardSettings) -> Callable:
    """Return the write guard: 403 when writes are disabled, 401 for a missing or wrong bearer token."""
    token = settings.write_token()
    challenge = {"WWW-Authenticate": "Bearer"}

    def check(creds: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)]) -> None:
        if token is None:
            raise HTTPException(403, "writes are disabled: start the dashboard with OCTOFLEET_TOKEN set")
        if creds is None or creds.scheme.lower() != "bearer" or not creds.credentials:
            raise HTTPException(401, "missing token: send 'Authorization: Bearer <token>'", challenge)
        if not hmac.compare_digest(creds.credentials.encode(), token.encode()):
            raise HTTPException(401, "invalid token", challenge)

    return check


def _robot_name(name: str) -> str:
    """Return a valid robot name or raise 400."""
    if not is_valid_name(name):
        raise HTTPException(400, f"invalid robot name {name[:40]!r}: must match {NAME_PATTERN}")
    return name


def _not_in_fleet(name: str) -> HTTPException:
    return HTTPException(404, f"robot {name!r} is not in the fleet")


# --- live updates ------------------------------------------------------------------------------------


class Pusher:
    """Pushes the fleet snapshot to every connected WebSocket at ``push_hz``; refreshes server status."""

    def __init__(self, view: FleetView, settings: DashboardSettings) -> None:
        self.view = view
        self.settings = settings
        self.clients: set[WebSocket] = set()
        self._next_status = 0.0

    def snapshot(self) -> dict:
        """Return what the page draws: robots with trails, boundary, explored % history, liveness."""
        v = self.view
        metrics = v.metrics() or {}
        return {
            "type": "snapshot",
            "sim_s": metrics.get("sim_s"),
            "root": v.root_name(),
            "robots": v.robots(trail=WS_TRAIL),
            "boundary": v.boundary(),
            "explored_percent": metrics.get("explored_percent"),
            "history": v.history(max_points=HISTORY_POINTS),
            "alive": v.alive(),
        }

    async def run(self) -> None:
        """Loop until cancelled."""
        period = 1.0 / self.settings.push_hz
        while True:
            started = time.monotonic()
            if started >= self._next_status:
                self._next_status = started + self.settings.status_period_s
                await asyncio.to_thread(self.view.server_status)
            if self.clients:
                await self.broadcast(json.dumps(self.snapshot()))
            await asyncio.sleep(max(0.0, period - (time.monotonic() - started)))

    async def broadcast(self, text: str) -> None:
        """Send ``text`` to every client; drop the ones that fail or stall."""
        clients = list(self.clients)
        results = await asyncio.gather(
            *(asyncio.wait_for(ws.send_text(text), 2.0) for ws in clients), return_exceptions=True
        )
        for ws, res in zip(clients, results, strict=True):
            if isinstance(res, BaseException):
                self.clients.discard(ws)


# --- the app -----------------------------------------------------------------------------------------


def create_app(settings: DashboardSettings, view: FleetView) -> FastAPI:
    """Return the dashboard app over ``view``."""
    pusher = Pusher(view, settings)

    @contextlib.asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        task = asyncio.create_task(pusher.run())
        try:
            yield
        finally:
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task

    app = FastAPI(
        title="OctoFleet dashboard",
        version="1",
        description=__doc__,
        lifespan=lifespan,
        docs_url="/docs",
    )
    app.state.view, app.state.settings, app.state.pusher = view, settings, pusher
    app.add_exception_handler(RequestValidationError, on_validation_error)
    app.add_exception_handler(StarletteHTTPException, on_http_error)
    app.add_exception_handler(Exception, on_unexpected)
    _read_routes(app, view, settings)
    _map_routes(app, view)
    _write_routes(app, view, require_token(settings))
    _page_routes(app, pusher)
    return app


def _read_routes(app: FastAPI, view: FleetView, settings: DashboardSettings) -> None:
    @app.get("/api/status", tags=["read"], dependencies=[Depends(query_params())])
    def status() -> dict:
        """The fleet, server liveness, cycle timings and counts of rejected messages."""
        server = view.server_status()
        metrics = view.metrics() or {}
        return {
            "fleet": settings.fleet,
            "server_reachable": server is not None,
            "alive": view.alive(),
            "root": view.root_name(),
            "robots": view.robot_names(),
            "sim_s": (server or {}).get("sim_s", metrics.get("sim_s")),
            "boundary": (server or {}).get("boundary"),
            "boundary_published": view.boundary(),
            "cycle_timing": (server or {}).get("cycle_timing"),
            "rejected": {
                "server": (server or {}).get("rejected"),
                "evaluator": metrics.get("rejected"),
                "dashboard": view.rejects.snapshot(),
            },
            "server": server,
        }

    @app.get("/api/robots", tags=["read"], dependencies=[Depends(query_params("trail"))])
    def robots(trail: Annotated[int, Query(ge=0, le=10_000)] = 0) -> list[dict]:
        """Every robot: name, pose, goal, state (mode) and its measures so far."""
        return view.robots(trail)

    @app.get("/api/robots/{name}", tags=["read"], dependencies=[Depends(query_params("trail"))])
    def robot(name: str, trail: Annotated[int, Query(ge=0, le=10_000)] = 0) -> dict:
        """One robot: name, pose, goal, state (mode) and its measures so far."""
        out = view.robot(_robot_name(name), trail)
        if out is None:
            raise _not_in_fleet(name)
        return out

    @app.get("/api/metrics", tags=["read"], dependencies=[Depends(query_params("since_s"))])
    def metrics(since_s: Annotated[float, Query(ge=0, allow_inf_nan=False)] = 0.0) -> dict:
        """The evaluator's fleet measures and explored % against sim time ([s, %] pairs)."""
        return {"metrics": view.metrics(), "explored_vs_time": view.history(since_s)}


def _map_routes(app: FastAPI, view: FleetView) -> None:
    no_map = "no map: the server did not answer within {:.1f} s"

    @app.get(
        "/api/map.png",
        tags=["read"],
        response_class=Response,
        responses={200: {"content": {"image/png": {}}}},
        dependencies=[Depends(query_params("scale"))],
    )
    def map_png(scale: Annotated[int, Query(ge=1, le=16)] = 4) -> Response:
        """The top-down occupancy picture (north-up in the root frame); headers place it in metres."""
        m = view.map2d()
        if m is None:
            raise HTTPException(503, no_map.format(view.query_timeout_s))
        if m.cells.size == 0:
            raise HTTPException(404, "the merged map is empty")
        return Response(render_png(m, scale), media_type="image/png", headers=_map_headers(m))

    @app.get(
        "/api/map.bt",
        tags=["read"],
        response_class=Response,
        responses={200: {"content": {"application/octet-stream": {}}}},
        dependencies=[Depends(query_params())],
    )
    def map_bt() -> Response:
        """The merged map as an OctoMap binary file (opens in octovis or RViz)."""
        data = view.map_bt()
        if data is None:
            raise HTTPException(503, no_map.format(view.query_timeout_s))
        name = f"octofleet-{view.keys.fleet}.bt"
        return Response(
            data,
            media_type="application/octet-stream",
            headers={"Content-Disposition": f'attachment; filename="{name}"'},
        )


def render_png(m: Map2D, scale: int) -> bytes:
    """Return the grid as a PNG: +x to the right, +y up, ``scale`` pixels per cell."""
    index = np.zeros(m.cells.shape, dtype=np.uint8)
    index[m.cells == FREE] = 1
    index[m.cells == OCCUPIED] = 2
    rgb = COLOURS[index.T[::-1]]
    if scale > 1:
        rgb = rgb.repeat(scale, axis=0).repeat(scale, axis=1)
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb), "RGB").save(buf, "PNG", compress_level=1)
    return buf.getvalue()


def _map_headers(m: Map2D) -> dict[str, str]:
    """Return the headers that place the picture: lower-left corner, metres per cell, cells."""
    nx, ny = m.cells.shape
    return {
        "X-Map-Origin": f"{m.origin[0]:.6f},{m.origin[1]:.6f}",
        "X-Map-Resolution": f"{m.res:.6f}",
        "X-Map-Cells": f"{nx},{ny}",
        "Cache-Control": "no-store",
    }


def _write_routes(app: FastAPI, view: FleetView, guard: Callable) -> None:
    writes = {"tags": ["write"], "dependencies": [Depends(guard), Depends(query_params())]}
    auth_errors = {401: {"description": "missing or invalid token"}, 403: {"description": "writes disabled"}}

    @app.post("/api/robots/{name}/goal", responses=auth_errors, **writes)
    def post_goal(name: str, goal: GoalIn) -> GoalOut:
        """Inject a manual goal (root frame); it outranks the server's goals until reached or cleared."""
        xyz = (goal.x, goal.y, goal.z)
        if not view.send_goal(_robot_name(name), xyz):
            raise _not_in_fleet(name)
        return GoalOut(robot=name, goal={"x": xyz[0], "y": xyz[1], "z": xyz[2]})

    @app.delete("/api/robots/{name}/goal", responses=auth_errors, **writes)
    def delete_goal(name: str) -> GoalOut:
        """Clear the robot's manual goal; the server's goals apply again."""
        if not view.send_goal(_robot_name(name), None):
            raise _not_in_fleet(name)
        return GoalOut(robot=name, goal=None)

    @app.post("/api/boundary", responses=auth_errors, **writes)
    def post_boundary(box: BoundaryIn) -> BoundaryOut:
        """Set the exploration boundary (root frame) that the server and the robots use."""
        lo, hi = box.min, box.max
        _check_box(lo, hi)
        view.set_boundary(lo, hi)
        return BoundaryOut(min=list(lo), max=list(hi))


def _check_box(lo: tuple[float, ...], hi: tuple[float, ...]) -> None:
    """Raise 400 unless max > min on every axis and no side exceeds MAX_BOX_SIDE_M."""
    for axis, a, b in zip("xyz", lo, hi, strict=True):
        if b <= a:
            raise HTTPException(400, f"boundary: max must exceed min on every axis ({axis}: {b} <= {a})")
        if b - a > MAX_BOX_SIDE_M:
            raise HTTPException(400, f"boundary: each side at most {MAX_BOX_SIDE_M:g} m ({axis}: {b - a:g})")


def _page_routes(app: FastAPI, pusher: Pusher) -> None:
    app.mount("/static", StaticFiles(directory=STATIC), name="static")

    @app.get("/", include_in_schema=False)
    def index() -> FileResponse:
        return FileResponse(STATIC / "index.html", headers={"Cache-Control": "no-store"})

    @app.websocket("/ws")
    async def ws(socket: WebSocket) -> None:
        """Push fleet snapshots (JSON) at the dashboard's push rate; messages from the page are ignored."""
        await socket.accept()
        await socket.send_text(json.dumps(pusher.snapshot()))
        pusher.clients.add(socket)
        try:
            while True:
                await socket.receive_text()
        except WebSocketDisconnect:
            pass
        finally:
            pusher.clients.discard(socket)
