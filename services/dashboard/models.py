"""The dashboard's request and response bodies; coordinates are metres in the root robot's map frame."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

COORD_LIMIT_M = 1000.0
DEFAULT_GOAL_Z_M = 0.25

Coord = Annotated[float, Field(strict=True, ge=-COORD_LIMIT_M, le=COORD_LIMIT_M)]


class StrictModel(BaseModel):
    """A request body: unknown fields, NaN, Inf, and strings for numbers are errors."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class GoalIn(StrictModel):
    """A manual goal in the root frame, metres; ``z`` is optional."""

    x: Coord
    y: Coord
    z: Coord = DEFAULT_GOAL_Z_M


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


class VoxelsOut(BaseModel):
    """The merged map's occupied voxels (``GET /api/map/voxels?format=json``), root frame, metres.

    ``centres`` is flat: x0, y0, z0, x1, ... (3 × ``count`` numbers); each voxel is a cube of edge
    ``resolution_m``. Past the requested maximum the map is decimated: ``decimation`` × ``decimation`` ×
    ``decimation`` blocks of map voxels merge into one, so ``resolution_m`` is the map's times ``decimation``.
    """

    resolution_m: float
    count: int
    total: int = Field(description="occupied voxels in the map before decimation")
    decimation: int
    centres: list[float]
