"""The live page (served from the package's static files) and the WebSocket that feeds it snapshots."""

from __future__ import annotations

import json
from pathlib import Path

from fastapi import APIRouter, WebSocket, WebSocketDisconnect
from fastapi.responses import FileResponse

from services.dashboard.deps import PusherDep

STATIC = Path(__file__).resolve().parents[1] / "static"
NO_STORE = {"Cache-Control": "no-store"}

router = APIRouter()


@router.get("/", include_in_schema=False)
def index() -> FileResponse:
    """The dashboard page."""
    return FileResponse(STATIC / "index.html", headers=NO_STORE)


@router.websocket("/ws")
async def ws(socket: WebSocket, pusher: PusherDep) -> None:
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
