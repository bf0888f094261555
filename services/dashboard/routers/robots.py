"""Read routes about the robots: name, pose, goal, state and measures, in the root frame."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends, Query

from services.dashboard.deps import ViewDep, not_in_fleet, query_params, robot_name

MAX_TRAIL = 10_000

router = APIRouter(prefix="/api", tags=["read"], dependencies=[Depends(query_params("trail"))])

Trail = Annotated[int, Query(ge=0, le=MAX_TRAIL)]


@router.get("/robots")
def robots(view: ViewDep, trail: Trail = 0) -> list[dict]:
    """Every robot: name, pose, goal, state (mode) and its measures so far."""
    return view.robots(trail)


@router.get("/robots/{name}")
def robot(name: str, view: ViewDep, trail: Trail = 0) -> dict:
    """One robot: name, pose, goal, state (mode) and its measures so far."""
    out = view.robot(robot_name(name), trail)
    if out is None:
        raise not_in_fleet(name)
    return out
