"""Read routes for the merged map: a top-down PNG placed in metres, the OctoMap binary file, and the occupied
voxels for the 3D view."""

from __future__ import annotations

import hashlib
import math
import threading
from collections import OrderedDict
from typing import Annotated, Literal

import numpy as np
from fastapi import APIRouter, Depends, HTTPException, Query
from fastapi.responses import Response

from services.dashboard.deps import ViewDep, query_params
from services.dashboard.fleet_view import FleetView, Map2D
from services.dashboard.models import VoxelsOut
from services.dashboard.render import map_headers, render_png

MIN_SCALE, MAX_SCALE, DEFAULT_SCALE = 1, 16, 4
PNG = "image/png"
OCTOMAP = "application/octet-stream"
NO_STORE = {"Cache-Control": "no-store"}

MAX_VOXELS = 200_000  # the most voxels /api/map/voxels returns; past it the map is decimated
F32 = "application/octet-stream"
JSON_DIGITS = 6

Scale = Annotated[int, Query(ge=MIN_SCALE, le=MAX_SCALE)]
MaxVoxels = Annotated[int, Query(ge=1, le=MAX_VOXELS, description="the most voxels to return")]
VoxelFormat = Annotated[
    Literal["f32", "json"], Query(description="f32: little-endian float32 x, y, z triples; json: VoxelsOut")
]

router = APIRouter(prefix="/api", tags=["read"])

# Pictures kept, by (map, scale): the server's 2D map changes once per cycle, and pages poll faster.
PNG_CACHE_SIZE = 4
_png_cache: OrderedDict[tuple, bytes] = OrderedDict()
_png_lock = threading.Lock()


def cached_png(m: Map2D, scale: int) -> bytes:
    """Return render_png(m, scale), made once per distinct map and scale (the last PNG_CACHE_SIZE kept)."""
    key = (hashlib.blake2b(m.cells.tobytes(), digest_size=16).digest(), m.cells.shape, m.origin, m.res, scale)
    with _png_lock:
        if key in _png_cache:
            _png_cache.move_to_end(key)
            return _png_cache[key]
    png = render_png(m, scale)
    with _png_lock:
        _png_cache[key] = png
        while len(_png_cache) > PNG_CACHE_SIZE:
            _png_cache.popitem(last=False)
    return png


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
    return Response(cached_png(m, scale), media_type=PNG, headers=map_headers(m))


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


def decimate(index: np.ndarray, max_count: int) -> tuple[np.ndarray, int]:
    """Return at most ``max_count`` blocks (N, 3) int64 holding the voxels and the block edge f in voxels.

    f grows from 1 until the blocks holding a voxel fit (for surfaces, about the least such f). Block
    indices count from the lowest voxel index, per axis."""
    rel = index - index.min(axis=0)
    f, cells = 1, rel
    while len(cells) > max_count:
        # Occupied voxels are mostly surfaces, about f² fewer per step: jump near the factor that fits.
        f = max(f + 1, math.floor(f * math.sqrt(len(cells) / max_count)))
        blocks = rel // f
        span = tuple(int(v) for v in blocks.max(axis=0) + 1)
        codes = np.unique((blocks[:, 0] * span[1] + blocks[:, 1]) * span[2] + blocks[:, 2])
        cells = np.stack(np.unravel_index(codes, span), axis=1)
    return cells, f


def voxel_centres(index: np.ndarray, res: float, max_count: int) -> tuple[np.ndarray, float, int]:
    """Return the centres (N, 3) float64 of at most ``max_count`` voxels, their edge and the decimation."""
    cells, f = decimate(index, max_count)
    base = index.min(axis=0) * res  # the lowest voxel's lower corner, where block [0, 0, 0] starts
    return base + (cells + 0.5) * (f * res), f * res, f


@router.get(
    "/map/voxels",
    response_model=VoxelsOut,
    responses={200: {"content": {F32: {}}, "description": "VoxelsOut (json) or float32 triples (f32)"}},
    dependencies=[Depends(query_params("max_voxels", "format"))],
)
def map_voxels(view: ViewDep, max_voxels: MaxVoxels = MAX_VOXELS, format: VoxelFormat = "f32") -> Response:
    """The merged map's occupied voxel centres (root frame, metres) for the 3D view, at most ``max_voxels``.

    ``f32`` (default): the body is little-endian float32 x, y, z per voxel; ``X-Voxel-Resolution`` (a voxel's
    edge, m), ``X-Voxel-Count``, ``X-Voxel-Total`` (before decimation) and ``X-Voxel-Decimation`` describe it.
    """
    vox = view.map_voxels()
    if vox is None:
        raise _no_map(view)
    if len(vox.index) == 0:
        raise HTTPException(404, "the merged map has no occupied voxels")
    centres, edge, f = voxel_centres(vox.index, vox.res, max_voxels)
    if format == "json":
        flat = np.round(centres, JSON_DIGITS).ravel().tolist()
        total = len(vox.index)
        out = VoxelsOut(resolution_m=edge, count=len(centres), total=total, decimation=f, centres=flat)
        return Response(out.model_dump_json(), media_type="application/json", headers=NO_STORE)
    headers = {
        "X-Voxel-Resolution": f"{edge:.6f}",
        "X-Voxel-Count": str(len(centres)),
        "X-Voxel-Total": str(len(vox.index)),
        "X-Voxel-Decimation": str(f),
        **NO_STORE,
    }
    return Response(centres.astype("<f4").tobytes(), media_type=F32, headers=headers)
