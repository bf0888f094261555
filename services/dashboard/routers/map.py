"""Read routes for the merged map: a top-down PNG placed in metres, and the OctoMap binary file."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends, HTTPException, Query
from fastapi.responses import Response

from services.dashboard.deps import ViewDep, query_params
from services.dashboard.fleet_view import FleetView
from services.dashboard.render import map_headers, render_png

MIN_SCALE, MAX_SCALE, DEFAULT_SCALE = 1, 16, 4
PNG = "image/png"
OCTOMAP = "application/octet-stream"

Scale = Annotated[int, Query(ge=MIN_SCALE, le=MAX_SCALE)]

router = APIRouter(prefix="/api", tags=["read"])


def _no_map(view: FleetView) -> HTTPException:
    """Return the 503 for a server that did not answer the map query."""
    return HTTPException(503, f"no map: the server did not answer within {view.query_timeout_s:.1f} s")


@router.get(
    "/map.png",
    response_class=Response,
    responses={200: {"content": {PNG: {}}}},
    dependencies=[Depends(query_params("scale"))],
)
def map_png(view: ViewDep, scale: Scale = DEFAULT_SCALE) -> Response:
    """The top-down occupancy picture (north-up in the root frame); headers place it in metres."""
    m = view.map2d()
    if m is None:
        raise _no_map(view)
    if m.cells.size == 0:
        raise HTTPException(404, "the merged map is empty")
    return Response(render_png(m, scale), media_type=PNG, headers=map_headers(m))


@router.get(
    "/map.bt",
    response_class=Response,
    responses={200: {"content": {OCTOMAP: {}}}},
    dependencies=[Depends(query_params())],
)
def map_bt(view: ViewDep) -> Response:
    """The merged map as an OctoMap binary file (opens in octovis or RViz)."""
    data = view.map_bt()
    if data is None:
        raise _no_map(view)
    name = f"octofleet-{view.keys.fleet}.bt"
    disposition = {"Content-Disposition": f'attachment; filename="{name}"'}
    return Response(data, media_type=OCTOMAP, headers=disposition)
