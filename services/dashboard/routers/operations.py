"""Write routes: a robot's manual goal and the exploration boundary; each needs the bearer token."""

from __future__ import annotations

from fastapi import APIRouter, Depends, HTTPException

from services.dashboard.deps import ViewDep, not_in_fleet, query_params, require_token, robot_name
from services.dashboard.models import BoundaryIn, BoundaryOut, GoalIn, GoalOut

MAX_BOX_SIDE_M = 100.0
AUTH_ERRORS = {401: {"description": "missing or invalid token"}, 403: {"description": "writes disabled"}}

router = APIRouter(
    prefix="/api",
    tags=["write"],
    dependencies=[Depends(require_token), Depends(query_params())],
    responses=AUTH_ERRORS,
)


@router.post("/robots/{name}/goal")
def post_goal(name: str, goal: GoalIn, view: ViewDep) -> GoalOut:
    """Inject a manual goal (root frame); it outranks the server's goals until reached or cleared."""
    xyz = (goal.x, goal.y, goal.z)
    if not view.send_goal(robot_name(name), xyz):
        raise not_in_fleet(name)
    return GoalOut(robot=name, goal={"x": xyz[0], "y": xyz[1], "z": xyz[2]})


@router.delete("/robots/{name}/goal")
def delete_goal(name: str, view: ViewDep) -> GoalOut:
    """Clear the robot's manual goal; the server's goals apply again."""
    if not view.send_goal(robot_name(name), None):
        raise not_in_fleet(name)
    return GoalOut(robot=name, goal=None)


@router.post("/boundary")
def post_boundary(box: BoundaryIn, view: ViewDep) -> BoundaryOut:
    """Set the exploration boundary (root frame) that the server and the robots use."""
    lo, hi = box.min, box.max
    check_box(lo, hi)
    view.set_boundary(lo, hi)
    return BoundaryOut(min=list(lo), max=list(hi))


def check_box(lo: tuple[float, ...], hi: tuple[float, ...]) -> None:
    """Raise 400 unless max > min on every axis and no side exceeds MAX_BOX_SIDE_M."""
    for axis, a, b in zip("xyz", lo, hi, strict=True):
        if b <= a:
            raise HTTPException(400, f"boundary: max must exceed min on every axis ({axis}: {b} <= {a})")
        if b - a > MAX_BOX_SIDE_M:
            raise HTTPException(400, f"boundary: each side at most {MAX_BOX_SIDE_M:g} m ({axis}: {b - a:g})")
