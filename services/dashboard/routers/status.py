"""Read routes about the whole fleet: its status and the evaluator's measures."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends, Query

from services.dashboard.deps import SettingsDep, ViewDep, query_params

router = APIRouter(prefix="/api", tags=["read"])


@router.get("/status", dependencies=[Depends(query_params())])
def status(view: ViewDep, settings: SettingsDep) -> dict:
    """The fleet, server liveness, cycle timings and counts of rejected messages."""
    server = view.server_status()
    metrics = view.metrics() or {}
    found = server or {}
    return {
        "fleet": settings.fleet,
        "server_reachable": server is not None,
        "alive": view.alive(),
        "root": view.root_name(),
        "robots": view.robot_names(),
        "sim_s": found.get("sim_s", metrics.get("sim_s")),
        "fleet_done": metrics.get("fleet_done"),
        "done_at_s": metrics.get("done_at_s"),
        "boundary": found.get("boundary"),
        "boundary_published": view.boundary(),
        "cycle_timing": found.get("cycle_timing"),
        "rejected": {
            "server": found.get("rejected"),
            "evaluator": metrics.get("rejected"),
            "dashboard": view.rejects.snapshot(),
        },
        "server": server,
    }


@router.get("/metrics", dependencies=[Depends(query_params("since_s"))])
def metrics(view: ViewDep, since_s: Annotated[float, Query(ge=0, allow_inf_nan=False)] = 0.0) -> dict:
    """The evaluator's fleet measures and explored % against sim time ([s, %] pairs)."""
    return {"metrics": view.metrics(), "explored_vs_time": view.history(since_s)}
