"""Live updates: the fleet snapshot the page draws, pushed to every connected WebSocket."""

from __future__ import annotations

import asyncio
import json
import time

from fastapi import WebSocket

from services.dashboard.fleet_view import FleetView
from services.dashboard.settings import DashboardSettings

HISTORY_POINTS = 600
WS_TRAIL = 200
SEND_TIMEOUT_S = 2.0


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
            "fleet_done": metrics.get("fleet_done"),  # the evaluator's: no goals left
            "done_at_s": metrics.get("done_at_s"),  # the first sim time it was done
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
            *(asyncio.wait_for(ws.send_text(text), SEND_TIMEOUT_S) for ws in clients), return_exceptions=True
        )
        for ws, res in zip(clients, results, strict=True):
            if isinstance(res, BaseException):
                self.clients.discard(ws)
